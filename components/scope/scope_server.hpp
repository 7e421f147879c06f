#pragma once
// The live scope's web server (civetweb): the page and its chart library, both served from the
// crest binary (no internet needed), and the JSON endpoints the page and scripts read.
//
//   GET  /                     the page
//   GET  /api/info             the deployment: name, mode, rate, components, controller
//   GET  /api/status           every component's status (ScopeStore::Status)
//   GET  /api/signals?last=N&points=M   the last N samples, at most M points (ScopeStore::Signals)
//   GET  /api/frequency        the identified lines and the describing-function prediction
//   GET  /api/tune             what runs now and every change asked for (Tuner::State)
//   POST /api/tune {"gamma": g, "p": p}   certify, then publish (Tuner::Request); needs the header
//                              X-Crest-Token: <this run's token>, which only whoever was shown the
//                              tuning address has (and a page of another site cannot send at all)
//
// It listens on loopback only (anyone who reaches it can tune the loop; another host reaches it
// through an SSH tunnel) and answers only requests whose Host is its own address (a DNS-rebinding
// page cannot read it). civetweb's threads serve; the store and the tuner are thread safe.
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "scope/scope_store.hpp"
#include "scope/tuner.hpp"

struct mg_context;
struct mg_connection;

namespace crest::scope {

struct ScopeInfo {
  nlohmann::json deployment;  // /api/info as is
  nlohmann::json prediction;  // /api/frequency's "prediction" (null: none)
};

class ScopeServer {
 public:
  // listen: "127.0.0.1:PORT" (PORT 0: any free one). tuner may be null (no tuning: the panel says
  // so); with one, every change must carry token (a random one per run, MakeToken) in the header
  // X-Crest-Token: any local process can reach the port, only who was shown the token may tune.
  // Throws InvalidSpec for an address that is not loopback, a port that cannot be had, or a tuner
  // without a token of at least 16 characters.
  ScopeServer(const std::string& listen, const ScopeStore& store, Tuner* tuner, ScopeInfo info,
              std::string token = "");
  ~ScopeServer();
  ScopeServer(const ScopeServer&) = delete;
  ScopeServer& operator=(const ScopeServer&) = delete;

  std::string url() const;  // http://127.0.0.1:PORT/
  // The page's address with the token, for whoever may tune (url() without a tuner).
  std::string tuning_url() const;
  int port() const { return port_; }

 private:
  static int Handle(mg_connection* conn, void* self);
  int Serve(mg_connection* conn);

  const ScopeStore& store_;
  Tuner* tuner_;
  ScopeInfo info_;
  std::string token_;
  std::string host_;
  int port_ = 0;
  mg_context* ctx_ = nullptr;
};

// 32 hexadecimal digits from the system's random source (/dev/urandom): a run's tuning token.
std::string MakeToken();

// "127.0.0.1:8080" into host and port; throws InvalidSpec naming `what` (the option) and the value.
std::pair<std::string, int> ParseListen(const std::string& listen, const std::string& what);

}  // namespace crest::scope
