#include "studies/in_process_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "design/controller_design.hpp"
#include "io/design_config.hpp"
#include "io/strict_yaml.hpp"

namespace crest::studies {

using namespace components;

LiveUpdate ParseLiveUpdate(const std::string& text, const ControllerParams& current,
                           double sample_rate_hz) {
  LiveUpdate u;
  u.gamma = current.controller.controller.gamma;
  u.p = current.controller.controller.p;
  const auto colon = text.find(':');
  auto bad = [&] {
    throw InvalidSpec("--update '" + text +
                      "' must look like K:p=0.25,gamma=0.5, K:r=2e-6 or "
                      "K:reference={kind: step, amplitude_m: 1e-6, at_s: 0.1}");
  };
  if (colon == std::string::npos) bad();
  try {
    size_t used = 0;
    u.apply_k = std::stoull(text.substr(0, colon), &used);
    if (used != colon) bad();
  } catch (const std::exception&) {
    bad();
  }
  const std::string rest = text.substr(colon + 1);
  auto reference = [&](const std::string& yaml) {
    u.kind = messages::ConfigKind::kReference;
    u.reference =
        ReferenceText(ReferenceFromText(yaml, "--update", sample_rate_hz, current.travel_m));
    return u;
  };
  if (rest.rfind("reference=", 0) == 0) return reference(rest.substr(10));
  if (rest.rfind("r=", 0) == 0) {
    double r = 0.0;
    size_t used = 0;
    try {
      r = std::stod(rest.substr(2), &used);
    } catch (const std::exception&) {
      bad();
    }
    if (used != rest.size() - 2) bad();
    return reference("{kind: constant, position_m: " + FormatExact(r) + "}");
  }
  std::stringstream items(rest);
  std::string item;
  while (std::getline(items, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) bad();
    const std::string key = item.substr(0, eq);
    double value = 0.0;
    try {
      value = std::stod(item.substr(eq + 1));
    } catch (const std::exception&) {
      bad();
    }
    if (key == "p")
      u.p = value;
    else if (key == "gamma")
      u.gamma = value;
    else
      bad();
  }
  crone::ValidateResetFractions(u.gamma, u.p, "--update ");
  return u;
}

messages::ControllerConfig ConfigOf(const LiveUpdate& u, uint32_t config_id) {
  messages::ControllerConfig c;
  c.k = u.apply_k;
  c.config_id = config_id;
  c.kind = u.kind;
  if (u.kind == messages::ConfigKind::kReference) {
    c.document = u.reference;
  } else {
    c.gamma = u.gamma;
    c.p = u.p;
  }
  return c;
}

namespace {

const char* KindName(StageInput::Kind kind) {
  switch (kind) {
    case StageInput::Kind::kOnTime:
      return "its command";
    case StageInput::Kind::kBeforeFirst:
      return "before the first command";
    case StageInput::Kind::kMiss:
      return "a deadline miss";
    case StageInput::Kind::kSafe:
      return "the safe drive (tripped)";
    case StageInput::Kind::kStop:
      return "the safe drive (stopping)";
  }
  return "?";
}

// Tick k of a replay: the safe drive latched where the run's was; then what the stage chose must
// be what the run applied.
void ReplayTick(const StageReplay& replay, uint64_t k, StageInput& stage) {
  const StageInput::Kind want = replay.kinds[k];
  if ((want == StageInput::Kind::kSafe || want == StageInput::Kind::kStop) && !stage.latched())
    stage.Latch(want);
}

void CheckReplayed(const StageReplay& replay, uint64_t k, const StageInput::Choice& c) {
  if (c.kind == replay.kinds[k] && c.value == replay.commands[k]) return;
  throw InvalidSpec(replay.source + ": tick " + std::to_string(k) + " applied " +
                    FormatNumber(replay.commands[k]) + " (" + KindName(replay.kinds[k]) +
                    ") in the run, but " + FormatNumber(c.value) + " (" + KindName(c.kind) +
                    ") when replayed: the run was not made with this deployment and parameters");
}

}  // namespace

std::filesystem::path StageRecordIn(const std::filesystem::path& run_dir) {
  const std::filesystem::path emulator = run_dir / "emulator_record.csv",
                              dac = run_dir / "dac_record.csv";
  const bool has_emulator = std::filesystem::exists(emulator),
             has_dac = std::filesystem::exists(dac);
  if (has_emulator != has_dac) return has_emulator ? emulator : dac;
  // A record of a run cut short keeps its .partial name: replayable, but only when asked for.
  std::string partial;
  for (const std::filesystem::path& p : {emulator, dac})
    if (!has_emulator && std::filesystem::exists(p.string() + ".partial"))
      partial = " (" + p.filename().string() +
                ".partial is there: the record of a run that did "
                "not end whole; --stage-record replays it as far as it goes)";
  throw InvalidSpec(run_dir.string() + (has_emulator ? " holds both" : " holds neither") +
                    " emulator_record.csv and dac_record.csv: name the stage's record with " +
                    "--stage-record" + partial);
}

StageReplay LoadStageReplay(const std::filesystem::path& file) {
  StageReplay r;
  r.source = file.string();
  std::istringstream in(ReadTextFile(file, kMaxRecordFileBytes));
  std::string line;
  if (!std::getline(in, line) || line != kStageRecordHeader)
    throw InvalidSpec(r.source + ":1: not a stage record (" + kStageRecordHeader + ")");
  for (size_t i = 1; std::getline(in, line); ++i) {
    std::vector<std::string> row;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) row.push_back(cell);
    const std::string at = r.source + ":" + std::to_string(i + 1) + ": ";
    if (row.size() != 6 || row[0] != std::to_string(i - 1))
      throw InvalidSpec(at + "expected tick " + std::to_string(i - 1) + " with 6 columns");
    char* end = nullptr;
    const double command = std::strtod(row[2].c_str(), &end);
    if (end == row[2].c_str() || *end != '\0' || !std::isfinite(command))
      throw InvalidSpec(at + "command '" + row[2] + "' is not a finite number");
    const long long command_k = std::strtoll(row[3].c_str(), &end, 10);
    StageInput::Kind kind = StageInput::Kind::kOnTime;
    if (end == row[3].c_str() || *end != '\0' ||
        !KindOfRow(row[4].c_str(), row[5].c_str(), command_k, &kind))
      throw InvalidSpec(at + "command_k must be an integer, safe 0, 1 or 2 and miss 0 or 1");
    r.kinds.push_back(kind);
    r.commands.push_back(command);
  }
  return r;
}

std::vector<UpdateOutcome> SimulateLoop(const LoopSetup& setup, uint64_t samples,
                                        const std::vector<LiveUpdate>& updates,
                                        bool allow_uncertified, const SampleSink& sink,
                                        const StageReplay* replay) {
  if (!io::IsCertified(setup.controller.controller) &&
      !(allow_uncertified || setup.controller.allow_uncertified)) {
    throw NotCertified(setup.controller.controller_source + ": the controller is not certified (" +
                       io::UncertifiedReason(setup.controller.controller) +
                       "); refusing to run it (allow uncertified controllers to run it anyway)");
  }
  const double fs = setup.sample_rate_hz;
  EmulatorCore emulator(setup.emulator, fs);
  const EncoderCore encoder(setup.encoder);
  ControllerCore controller(setup.controller, fs);
  ActuatorCore actuator(setup.actuator, fs);
  const uint64_t budget = static_cast<uint64_t>(setup.latency_budget_samples);
  StageInput stage(setup.latency_budget_samples, setup.deadline_periods, setup.emulator.safe_drive,
                   setup.emulator.drive_range);
  if (replay) samples = std::min<uint64_t>(samples, replay->kinds.size() + 1);
  if (setup.identifier) controller.SetExcitation(ExcitationPlanFor(*setup.identifier, fs, 1));

  // The updates in order, each scheduled once the one before has taken effect (or was refused),
  // and decided as the controller decides it then.
  std::vector<UpdateOutcome> outcomes;
  size_t next_update = 0;
  bool pending = false;
  auto schedule_next = [&] {
    while (!pending && next_update < updates.size()) {
      const LiveUpdate& u = updates[next_update++];
      if (u.kind == messages::ConfigKind::kReference) {
        // Refused as the controller process refuses it (reset_controller.cpp, HandleConfig).
        const ReferenceParams r =
            ReferenceFromText(u.reference, "--update", fs, setup.controller.travel_m);
        try {
          CheckReferenceDrive(r, setup.controller.controller, setup.actuator.limit, "--update");
        } catch (const InvalidSpec& e) {
          outcomes.push_back({false, 0, e.what()});
          continue;
        }
        outcomes.push_back({true, 0, ""});
        controller.ScheduleReference(r, u.apply_k);
      } else {
        const UpdateDecision d =
            DecideFractionsUpdate(setup.controller.controller, controller.current(), u.gamma, u.p,
                                  allow_uncertified || setup.controller.allow_uncertified);
        outcomes.push_back({d.accepted, 0, d.reason});
        if (d.accepted) controller.Schedule(d.next, u.apply_k);
      }
      pending = outcomes.back().accepted;
    }
  };
  schedule_next();
  std::vector<LoopSample> block(kSimulateBlock);
  size_t filled = 0;
  for (uint64_t k = 0; k < samples; ++k) {
    const double y = encoder.Position(emulator.Counts());
    const LoopSample s = controller.Step(k, y);
    if (pending) {
      if (const auto applied = controller.TakeApplied()) {
        outcomes.back().applied_at_k = *applied;
        pending = false;
        schedule_next();
      }
    }
    messages::Flags<messages::DriveFlag> flags;
    const double drive = actuator.Command(s.u, &flags);
    // Command k drives tick k + D, unless the replayed run's tick k + D missed it.
    const bool missed = replay && k + budget < replay->kinds.size() &&
                        replay->kinds[k + budget] == StageInput::Kind::kMiss;
    if (!missed) stage.Offer(k, drive, k);
    const bool replayed = replay && k < replay->kinds.size();
    if (replayed) ReplayTick(*replay, k, stage);
    const StageInput::Choice c = stage.Select(k);
    if (replayed) CheckReplayed(*replay, k, c);
    emulator.Step(c.value);
    block[filled++] = s;
    if (filled == block.size() || k + 1 == samples) {
      sink(std::span<const LoopSample>(block.data(), filled));
      filled = 0;
    }
  }
  return outcomes;
}

LoopSetup SetupFromDeploy(const runtime::DeploySpec& spec) {
  for (const char* kind :
       {"plant_emulator", "encoder_acquisition", "reset_controller", "actuator_output"}) {
    if (!spec.params.count(kind)) {
      throw InvalidSpec(spec.file.string() + ": crest simulate needs a " + kind +
                        " in the deployment");
    }
  }
  LoopSetup s;
  s.sample_rate_hz = spec.sample_rate_hz;
  s.latency_budget_samples = spec.latency_budget_samples;
  s.deadline_periods = spec.deadline_periods;
  s.emulator = LoadEmulatorParams(spec.params.at("plant_emulator"));
  s.encoder = LoadEncoderParams(spec.params.at("encoder_acquisition"));
  s.controller = LoadControllerParams(spec.params.at("reset_controller"), spec.sample_rate_hz,
                                      spec.latency_budget_samples);
  s.actuator = LoadActuatorParams(spec.params.at("actuator_output"));
  if (spec.params.count("frequency_identifier") && s.controller.excitation_from_identifier) {
    s.identifier = LoadIdentifierParams(spec.params.at("frequency_identifier"));
  }
  return s;
}

LoopSetup SetupOfStage(const runtime::DeploySpec& spec, std::string* plant_from) {
  if (spec.params.count("plant_emulator")) {
    *plant_from = "the plant emulator's model (" + spec.params.at("plant_emulator").string() + ")";
    return SetupFromDeploy(spec);
  }
  for (const char* kind : {"encoder_acquisition", "reset_controller", "actuator_output"}) {
    if (!spec.params.count(kind))
      throw InvalidSpec(spec.file.string() + ": the loop needs a " + kind + " in the deployment");
  }
  LoopSetup s;
  s.sample_rate_hz = spec.sample_rate_hz;
  s.latency_budget_samples = spec.latency_budget_samples;
  s.deadline_periods = spec.deadline_periods;
  s.encoder = LoadEncoderParams(spec.params.at("encoder_acquisition"));
  s.controller = LoadControllerParams(spec.params.at("reset_controller"), spec.sample_rate_hz,
                                      spec.latency_budget_samples);
  s.actuator = LoadActuatorParams(spec.params.at("actuator_output"));
  if (spec.params.count("frequency_identifier") && s.controller.excitation_from_identifier)
    s.identifier = LoadIdentifierParams(spec.params.at("frequency_identifier"));
  // The stage is the hardware's: the model its controller was designed on stands for it.
  const std::string design = s.controller.controller_source;
  const std::string why = spec.file.string() +
                          ": the deployment has no plant_emulator, and its controller's design " +
                          (design.empty() ? std::string("(none)") : design);
  std::optional<io::DesignConfig> config;
  try {
    config = io::LoadDesignConfig(design);
  } catch (const InvalidSpec&) {
    throw InvalidSpec(why +
                      " is not a design config: a model of the stage is needed to check the "
                      "excitation before it is injected (controller: { design: FILE } with a "
                      "plant model)");
  }
  if (!config->plant_model)
    throw InvalidSpec(why +
                      " has no plant model (numerator, denominator): one is needed to check the "
                      "excitation before it is injected");
  s.emulator.plant = *config->plant_model;
  s.emulator.encoder_resolution_m = s.encoder.resolution_m;
  *plant_from = "the model of the controller's design (" + design +
                "): the stage itself is not known before it is measured";
  return s;
}

LoopSetup SetupFromDesign(const std::filesystem::path& file) {
  const io::DesignConfig config = io::LoadDesignConfig(file);
  if (!config.plant_model)
    throw InvalidSpec(file.string() + ": the loop needs a plant model (numerator, denominator)");
  LoopSetup s;
  s.sample_rate_hz = config.sample_rate_hz;
  // The loop the config describes: its controller is designed for this budget.
  s.latency_budget_samples = config.latency_budget_samples;
  s.emulator.plant = *config.plant_model;
  crone::CertifyOptions certify;
  certify.frequency_domain = false;
  s.controller.controller = design::DesignController(config, certify).file;
  s.controller.controller_source = file.string();
  return s;
}

}  // namespace crest::studies
