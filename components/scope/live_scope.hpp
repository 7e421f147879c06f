#pragma once
// A live scope on a deployment: the store, the tuner (when the deployment has a controller) and
// the web server together. crest launch --scope feeds it through the launcher's events; crest scope
// feeds it from its own reader of the run (Attach).
//
//   LiveScope live(spec, "127.0.0.1:8080", /*tuning=*/true);
//   runtime::RunLaunch(spec, options, live.Feed(events));
//   LiveScope reader(spec, "127.0.0.1:8081", /*tuning=*/false);  reader.Attach(bus, stop, 0);
#include <atomic>
#include <memory>
#include <string>

#include "runtime/deploy.hpp"
#include "runtime/launcher.hpp"
#include "runtime/status_seal.hpp"
#include "scope/scope_server.hpp"
#include "scope/scope_store.hpp"
#include "scope/tuner.hpp"
#include "transport/bus.hpp"

namespace crest::scope {

class LiveScope {
 public:
  // Loads the controller's parameter file (as the controller does) for the prediction and, with
  // tuning, the tuner, and starts serving. Only the launcher can tune: the controller hears the
  // configuration writers it matched before the start and no other (runtime's writer gate), so a
  // scope that attaches to a running deployment reads only. Throws InvalidSpec for a bad address
  // or parameter file.
  // run_samples: the run's length, when known (0: not).
  LiveScope(const runtime::DeploySpec& spec, const std::string& listen, bool tuning,
            uint64_t run_samples = 0);
  ~LiveScope();

  // events with the scope's feed added: every telemetry message into the store, and the tuner's
  // certified updates out through the launcher.
  runtime::LaunchEvents Feed(runtime::LaunchEvents events);

  // Reads the run's telemetry from bus (a reader only: it creates no writer) until stop is set or,
  // with duration_s > 0, that long.
  void Attach(transport::Bus& bus, const std::atomic<bool>& stop, double duration_s);

  std::string url() const { return server_->url(); }
  // With tuning, the address that carries this run's token (the only way to tune); else url().
  std::string tuning_url() const { return server_->tuning_url(); }
  const ScopeStore& store() const { return *store_; }

 private:
  std::unique_ptr<ScopeStore> store_;
  runtime::StatusSeal seal_;  // Attach: the run's statuses only (a launcher's feed is checked)
  std::unique_ptr<Tuner> tuner_;
  std::unique_ptr<ScopeServer> server_;
};

}  // namespace crest::scope
