#include "scope/scope_server.hpp"

#include <arpa/inet.h>
#include <civetweb.h>
#include <sched.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <random>
#include <string_view>

#include "common/errors.hpp"
#include "io/json_util.hpp"
#include "scope/assets.hpp"

namespace crest::scope {

namespace {

using nlohmann::json;

constexpr size_t kMaxBody = 4096;
constexpr int kServerThreads = 64;
// {"reference": {"kind": ...}} nests 2 deep; the slack is for a tool of the user's own.
constexpr size_t kMaxTuneDepth = 4;
constexpr const char* kNoTuning =
    "this scope only reads: tune with the scope of crest launch --scope PORT --tune (the "
    "controller takes changes from the launcher's writer alone), or the deployment has no "
    "reset_controller";
constexpr uint64_t kMaxSignalsPoints = 20000;

void Send(mg_connection* conn, int status, std::string_view mime, std::string_view body) {
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: %.*s\r\nContent-Length: %zu\r\n"
            "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n\r\n",
            status, mg_get_response_code_text(conn, status), static_cast<int>(mime.size()),
            mime.data(), body.size());
  // HEAD: the headers GET would send, Content-Length included, and no body.
  const char* method = mg_get_request_info(conn)->request_method;
  if (!method || std::string_view(method) != "HEAD") mg_write(conn, body.data(), body.size());
}

int SendJson(mg_connection* conn, int status, const json& j) {
  Send(conn, status, "application/json", j.dump());
  return status;
}

int SendError(mg_connection* conn, int status, const std::string& why) {
  return SendJson(conn, status, {{"error", why}});
}

// A query parameter as a whole number in [0, max], or fallback when absent.
uint64_t QueryNumber(const mg_request_info* ri, const char* name, uint64_t fallback, uint64_t max,
                     std::string* error) {
  if (!ri->query_string) return fallback;
  char buf[32];
  const int n = mg_get_var(ri->query_string, std::strlen(ri->query_string), name, buf, sizeof buf);
  if (n < 0) return fallback;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(buf, &end, 10);
  if (n == 0 || *end != '\0' || buf[0] == '-' || v > max) {
    *error = std::string(name) + " = '" + buf + "' must be a whole number in [0, " +
             std::to_string(max) + "]";
    return fallback;
  }
  return v;
}

std::mutex g_start_error_mutex;
std::string* g_start_error = nullptr;  // where mg_start's log lines go while it starts

int LogMessage(const mg_connection*, const char* message) {
  std::lock_guard<std::mutex> lock(g_start_error_mutex);
  if (g_start_error) *g_start_error += (g_start_error->empty() ? "" : "; ") + std::string(message);
  return 1;
}

// Every server thread runs at idle priority (SCHED_IDLE): it takes only CPU time nothing else
// wants, so serving and serialising JSON for a browser never delays a component of the loop on
// this host (a SCHED_FIFO rate loop preempts it anyway).
void* IdleThread(const mg_context*, int) {
  sched_param none{};
  sched_setscheduler(0, SCHED_IDLE, &none);  // best effort: without it the server still works
  return nullptr;
}

}  // namespace

std::pair<std::string, int> ParseListen(const std::string& listen, const std::string& what) {
  const size_t colon = listen.rfind(':');
  const std::string host = colon == std::string::npos ? "" : listen.substr(0, colon);
  const std::string port_text = colon == std::string::npos ? "" : listen.substr(colon + 1);
  char* end = nullptr;
  const long port = std::strtol(port_text.c_str(), &end, 10);
  if (host.empty() || port_text.empty() || *end != '\0' || port < 0 || port > 65535) {
    throw InvalidSpec(what + " " + listen +
                      ": give HOST:PORT, such as 127.0.0.1:8080 (PORT 0: any "
                      "free port)");
  }
  in_addr a{};
  const bool loopback = inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
  if (!loopback) {
    throw InvalidSpec(what + " " + listen +
                      ": the scope listens on loopback only (127.x.x.x), because whoever reaches "
                      "it can tune the loop; from another host, tunnel to it (ssh -L " +
                      port_text + ":127.0.0.1:" + port_text + " HOST)");
  }
  return {host, static_cast<int>(port)};
}

std::string MakeToken() {
  std::random_device random;  // /dev/urandom on Linux
  char hex[33];
  for (int i = 0; i < 4; ++i) std::snprintf(hex + 8 * i, 9, "%08x", random());
  return std::string(hex, 32);
}

ScopeServer::ScopeServer(const std::string& listen, const ScopeStore& store, Tuner* tuner,
                         ScopeInfo info, std::string token)
    : store_(store), tuner_(tuner), info_(std::move(info)), token_(std::move(token)) {
  if (tuner_ && token_.size() < 16)
    throw InvalidSpec("the scope's tuning needs a token of 16 characters or more");
  const auto [host, port] = ParseListen(listen, "--scope");
  host_ = host;
  mg_init_library(0);
  const std::string ports = host + ":" + std::to_string(port);
  // Connections that open and send nothing (or a byte a second) each hold a worker until the
  // request timeout: with 4 workers and 10 s, 10 such connections kept the page waiting 20 s and 50
  // had it reset (issue 35, finding 12). Many idle-priority workers, a short timeout for a request
  // to arrive (a browser on loopback sends its own at once) and a deep accept queue keep the page
  // answered (figures: deploy/README.md, "The live scope in a browser").
  const std::string threads = std::to_string(kServerThreads);
  const char* options[] = {"listening_ports",
                           ports.c_str(),
                           "num_threads",
                           threads.c_str(),
                           "request_timeout_ms",
                           "1000",
                           "keep_alive_timeout_ms",
                           "1000",
                           "connection_queue",
                           "1024",
                           "enable_keep_alive",
                           "yes",
                           nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = LogMessage;
  callbacks.init_thread = IdleThread;
  std::string error;
  {
    std::lock_guard<std::mutex> lock(g_start_error_mutex);
    g_start_error = &error;
  }
  ctx_ = mg_start(&callbacks, this, options);
  {
    std::lock_guard<std::mutex> lock(g_start_error_mutex);
    g_start_error = nullptr;
  }
  if (!ctx_) {
    mg_exit_library();
    throw InvalidSpec("--scope " + listen + ": cannot serve there" +
                      (error.empty() ? std::string() : " (" + error + ")"));
  }
  mg_server_port bound[4];
  const int n = mg_get_server_ports(ctx_, 4, bound);
  port_ = n > 0 ? bound[0].port : port;
  mg_set_request_handler(ctx_, "/", &ScopeServer::Handle, this);
}

ScopeServer::~ScopeServer() {
  mg_stop(ctx_);
  mg_exit_library();
}

std::string ScopeServer::url() const {
  return "http://" + host_ + ":" + std::to_string(port_) + "/";
}

std::string ScopeServer::tuning_url() const { return tuner_ ? url() + "?token=" + token_ : url(); }

int ScopeServer::Handle(mg_connection* conn, void* self) {
  try {
    return static_cast<ScopeServer*>(self)->Serve(conn);
  } catch (const std::exception& e) {
    return SendError(conn, 500, e.what());
  }
}

int ScopeServer::Serve(mg_connection* conn) {
  const mg_request_info* ri = mg_get_request_info(conn);
  const std::string method = ri->request_method ? ri->request_method : "";
  const std::string path = ri->local_uri ? ri->local_uri : "/";
  // A page of another site that resolves its name to 127.0.0.1 (DNS rebinding) sends its own
  // name as Host: refused, so that it cannot read the run or tune it.
  const char* host_header = mg_get_header(conn, "Host");
  const std::string port = ":" + std::to_string(port_);
  const std::string h = host_header ? host_header : "";
  if (h != host_ + port && h != "localhost" + port) {
    return SendError(conn, 403,
                     "Host '" + h + "' is not this scope's address (" + host_ + port +
                         " or localhost" + port + ")");
  }
  if (method == "GET" || method == "HEAD") {
    if (const Asset* a = FindAsset(path)) {
      Send(conn, 200, a->mime, a->body);
      return 200;
    }
    std::string error;
    if (path == "/api/info") return SendJson(conn, 200, info_.deployment);
    if (path == "/api/status") return SendJson(conn, 200, store_.Status());
    if (path == "/api/signals") {
      const uint64_t last = QueryNumber(ri, "last", 4000, uint64_t{1} << 32, &error);
      const uint64_t points = QueryNumber(ri, "points", 2000, kMaxSignalsPoints, &error);
      if (!error.empty()) return SendError(conn, 400, "/api/signals: " + error);
      return SendJson(conn, 200, store_.Signals(last, points));
    }
    if (path == "/api/frequency") {
      json j = store_.Frequency();
      j["prediction"] = info_.prediction;
      return SendJson(conn, 200, j);
    }
    if (path == "/api/tune") {
      if (!tuner_) return SendJson(conn, 200, {{"tuning", false}, {"why", kNoTuning}});
      json j = tuner_->State();
      j["tuning"] = true;
      return SendJson(conn, 200, j);
    }
    return SendError(conn, 404, path + ": no such page or endpoint");
  }
  if (method == "POST" && path == "/api/tune") {
    if (!tuner_) return SendError(conn, 409, kNoTuning);
    // Compared in time independent of where it differs: the token is the only secret here.
    const char* given = mg_get_header(conn, "X-Crest-Token");
    const std::string_view g = given ? given : "";
    unsigned char differs = g.size() == token_.size() ? 0 : 1;
    for (size_t i = 0; i < token_.size(); ++i)
      differs |= static_cast<unsigned char>(token_[i] ^ (i < g.size() ? g[i] : 0));
    if (differs)
      return SendError(conn, 403,
                       "/api/tune: a change needs this run's token in the header X-Crest-Token "
                       "(crest launch --scope ... --tune prints the address that carries it)");
    std::string body;
    char buf[1024];
    for (int n; (n = mg_read(conn, buf, sizeof buf)) > 0;) {
      body.append(buf, static_cast<size_t>(n));
      if (body.size() > kMaxBody)
        return SendError(conn, 413,
                         "/api/tune: the body is over " + std::to_string(kMaxBody) + " bytes");
    }
    // A request nests 2 deep (a reference map in the body): refused before anything parses,
    // prints or converts it, each of which recurses once a level on this worker's small stack
    // (2000 levels killed crest launch with SIGSEGV).
    if (const size_t depth = io::JsonNestingDepth(body, kMaxTuneDepth); depth > kMaxTuneDepth)
      return SendError(conn, 400,
                       "/api/tune: the body nests arrays and objects more than " +
                           std::to_string(kMaxTuneDepth) + " deep");
    const json request = json::parse(body, nullptr, false);
    if (request.is_discarded() || !request.is_object())
      return SendError(conn, 400,
                       "/api/tune: the body is not a JSON object: " + body.substr(0, 80));
    for (const auto& [key, value] : request.items())
      if (key != "gamma" && key != "p" && key != "reference")
        return SendError(conn, 400, "/api/tune: unknown key '" + key + "' (gamma, p, reference)");
    TuneResult r;
    if (request.contains("reference")) {
      const json& map = request["reference"];
      if (request.size() != 1)
        return SendError(conn, 400,
                         "/api/tune: a reference change comes alone, without gamma or p");
      if (!map.is_object())
        return SendError(conn, 400,
                         "/api/tune: reference = " + map.dump().substr(0, 80) +
                             " is not a map like {\"kind\": \"constant\", \"position_m\": 2e-6}");
      r = tuner_->RequestReference(map.dump());  // JSON is YAML
    } else {
      const Tuner::Now now = tuner_->Running();
      double values[2] = {now.gamma, now.p};
      const char* names[2] = {"gamma", "p"};
      for (int i = 0; i < 2; ++i) {
        if (!request.contains(names[i])) continue;
        if (!request[names[i]].is_number())
          return SendError(conn, 400,
                           std::string("/api/tune: ") + names[i] + " = " +
                               request[names[i]].dump() + " is not a number");
        values[i] = request[names[i]].get<double>();
      }
      r = tuner_->Request(values[0], values[1]);
    }
    return SendJson(conn, r.published ? 200 : 409,
                    {{"published", r.published},
                     {"config_id", r.config_id},
                     {"apply_k", r.apply_k},
                     {"gamma", r.gamma},
                     {"p", r.p},
                     {"reference", r.reference},
                     {"reason", r.reason},
                     {"certify_s", r.certify_s}});
  }
  return SendError(conn, 405, method + " " + path + ": not served");
}

}  // namespace crest::scope
