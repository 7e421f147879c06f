// crest simulate CONFIG.yaml|DEPLOY.yaml [--duration-s T] [--record FILE.csv] [--update K:p=..]
// [--replay RUN_DIR [--stage-record FILE]] [--json]
//
// The closed loop in one process without any bus: the same controller, plant, encoder, actuator
// and excitation cores as the components, as fast as the CPU allows. The reference every
// distributed run is compared against: same CSV columns, same formatting. With --replay, a
// realtime run of the deployment again: its deadline misses and safe-drive latch where the run's
// stage recorded them (RUN_DIR/emulator_record.csv, or --stage-record), which reproduces its
// loop record byte for byte.
#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "crest/cli.hpp"
#include "io/record.hpp"
#include "io/strict_yaml.hpp"
#include "registry/registry.hpp"
#include "runtime/deploy.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::cli {
namespace {

struct SimulateOptions {
  std::string file;
  double duration_s = 0.0;
  std::string record;
  bool force = false;
  std::vector<std::string> updates;
  bool allow_uncertified = false;
  std::string replay;        // a realtime run's folder
  std::string stage_record;  // its emulator record, when not in that folder
  bool json = false;
};

int RunSimulate(const SimulateOptions& o) {
  const YAML::Node root = io::LoadYamlFile(o.file, io::Source{o.file});
  studies::LoopSetup setup;
  double duration = 1.0;
  if (root["hosts"]) {
    const runtime::DeploySpec spec = runtime::LoadDeploy(o.file, components::CrestCatalog());
    // The checks crest launch makes before any process starts (every parameter file, the stage's
    // agreement with the actuator, the certificate against this loop, a measured plant against the
    // emulator's): the same refusal, message and exit code.
    components::CheckDeployment(spec, o.allow_uncertified);
    setup = studies::SetupFromDeploy(spec);
    duration = spec.duration_s;
  } else {
    setup = studies::SetupFromDesign(o.file);
  }
  if (o.duration_s > 0.0) duration = o.duration_s;
  uint64_t samples = static_cast<uint64_t>(std::llround(duration * setup.sample_rate_hz));
  std::optional<studies::StageReplay> replay;
  if (!o.replay.empty() || !o.stage_record.empty()) {
    if (!root["hosts"]) throw InvalidSpec(o.file + ": --replay needs the run's deploy file");
    replay =
        studies::LoadStageReplay(o.stage_record.empty() ? studies::StageRecordIn(o.replay)
                                                        : std::filesystem::path(o.stage_record));
    samples = std::min<uint64_t>(samples, replay->kinds.size() + 1);
  }
  std::vector<studies::LiveUpdate> updates;
  for (const std::string& u : o.updates)
    updates.push_back(studies::ParseLiveUpdate(u, setup.controller, setup.sample_rate_hz));
  std::unique_ptr<io::RecordWriter> record;
  if (!o.record.empty())
    record = std::make_unique<io::RecordWriter>(o.record, setup.sample_rate_hz, o.force);
  double sum_e2 = 0.0, max_u = 0.0;
  uint64_t resets = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const auto outcomes = studies::SimulateLoop(
      setup, samples, updates, o.allow_uncertified,
      [&](std::span<const crone::LoopSample> block) {
        for (const crone::LoopSample& s : block) {
          if (record) record->Write(s);
          sum_e2 += (s.r - s.y) * (s.r - s.y);
          max_u = std::max(max_u, std::abs(s.u));
          resets += s.reset ? 1 : 0;
        }
      },
      replay ? &*replay : nullptr);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (record) record->Commit();
  nlohmann::json j = {
      {"source", o.file},
      {"samples", samples},
      {"wall_s", wall},
      {"samples_per_s", static_cast<double>(samples) / wall},
      {"realtime_factor", static_cast<double>(samples) / setup.sample_rate_hz / wall},
      {"rms_tracking_error_m", std::sqrt(sum_e2 / static_cast<double>(samples))},
      {"max_abs_u", max_u},
      {"resets", resets},
      {"reference", setup.controller.reference.kind != components::ReferenceKind::kNone},
      {"record", o.record}};
  j["updates"] = nlohmann::json::array();
  for (const studies::UpdateOutcome& u : outcomes)
    j["updates"].push_back(
        {{"accepted", u.accepted}, {"applied_at_k", u.applied_at_k}, {"reason", u.reason}});
  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "crest simulate " << o.file << ": " << samples << " samples in " << wall << " s ("
              << j["realtime_factor"].get<double>() << "x real time), rms r - y "
              << j["rms_tracking_error_m"].get<double>() * 1e9 << " nm, max |u| " << max_u << ", "
              << resets << " resets\n";
    if (setup.controller.reference.kind == components::ReferenceKind::kNone)
      std::cout << "  no reference (the controller's reference.kind is none): r = 0, so rms r - y "
                   "is what the excitation, noise and resets leave, not a tracking error\n";
    for (size_t i = 0; i < outcomes.size(); ++i) {
      const studies::UpdateOutcome& u = outcomes[i];
      std::cout << "  update " << o.updates[i] << ": "
                << (!u.accepted          ? "refused: " + u.reason
                    : u.applied_at_k > 0 ? "applied at sample " + std::to_string(u.applied_at_k)
                                         : std::string("not applied within the run"))
                << "\n";
    }
  }
  return kOk;
}

}  // namespace

void AddSimulateCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "The closed loop in one process, no bus (the reference for distributed runs)");
  cmd->add_option("file", o->file, "design config or deploy file")->required();
  cmd->add_option("--duration-s", o->duration_s, "run length (default: the deploy file's, or 1 s)")
      ->check(Positive(kMaxRunS));
  cmd->add_option("--record", o->record, "write the loop signals to this CSV");
  cmd->add_flag("--force", o->force, "overwrite an existing record");
  cmd->add_option("--update", o->updates,
                  "a live update applied at sample K: K:p=..,gamma=.., K:r=METRES or "
                  "K:reference={YAML map}; several apply in order, each once the one before has")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_flag("--allow-uncertified", o->allow_uncertified,
                "run uncertified controllers and updates");
  cmd->add_option("--replay", o->replay,
                  "a realtime run's folder: replay its deadline misses and safe-drive latch (with "
                  "the run's --duration-s)");
  cmd->add_option("--stage-record", o->stage_record,
                  "the run's stage record (emulator_record.csv, dac_record.csv) when it is not "
                  "the one in the --replay folder");
  cmd->add_flag("--json", o->json, "print a JSON summary");
  cmd->callback(
      [o, exit_code] { *exit_code = Guard("simulate", [&] { return RunSimulate(*o); }); });
}

}  // namespace crest::cli
