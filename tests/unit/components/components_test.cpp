// The component classes themselves, composed in one process over the memory bus, stepped by hand:
// every Step is allocation-free once configured, the loop they close is crest simulate's to the
// bit, and a hardware driver plugs into encoder_acquisition and actuator_output by name.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "devices/actuator_device.hpp"
#include "devices/encoder_device.hpp"
#include "devices/stage_output.hpp"
#include "io/record.hpp"
#include "registry/registry.hpp"
#include "runtime/deploy.hpp"
#include "studies/in_process_loop.hpp"
#include "support/alloc_counter.hpp"
#include "support/run_command.hpp"

namespace crest::components {
namespace {

namespace fs = std::filesystem;

const std::string kParams = CREST_SOURCE_DIR "/deploy/params/";

// One process "all" on the memory bus with the given components.
std::string ComposedDeploy(const std::string& name, const std::vector<std::string>& kinds,
                           const std::map<std::string, std::string>& params_override = {}) {
  const std::string dir = test::TempDir("components_" + name);
  std::string list, params;
  for (const std::string& k : kinds) {
    list += (list.empty() ? "" : ", ") + k;
    params += "  " + k + ": " +
              (params_override.count(k) ? params_override.at(k) : kParams + k + ".yaml") + "\n";
  }
  std::ofstream(dir + "/deploy.yaml")
      << "name: " << name << "\nmode: lockstep\nsample_rate_hz: 20000\nduration_s: 1\n"
      << "qos_dir: " CREST_SOURCE_DIR "/deploy/qos\n"
      << "hosts:\n  h:\n    processes:\n      all: { bus: memory, components: [" << list
      << "] }\ncomponents:\n"
      << params;
  return dir + "/deploy.yaml";
}

// The components of a composed deployment, configured as crest's runtime configures them.
struct Composed {
  runtime::DeploySpec deploy;
  std::unique_ptr<transport::Bus> bus;
  std::map<std::string, std::unique_ptr<runtime::Component>> parts;

  explicit Composed(const std::string& file, uint64_t samples)
      : deploy(runtime::LoadDeploy(file, components::CrestCatalog())) {
    transport::BusOptions o;
    o.backend = "memory";
    o.partition = "process:all";
    o.mode = transport::Mode::kLockstep;
    bus = transport::Bus::Create(o);
    runtime::RunSettings run;
    run.sample_rate_hz = deploy.sample_rate_hz;
    run.samples = samples;
    run.run_dir = file.substr(0, file.rfind('/'));
    const runtime::ProcessSpec& process = deploy.hosts[0].processes[0];
    for (const std::string& kind : process.components) {
      auto c = CreateComponent(kind);
      runtime::ComponentContext ctx(kind, deploy.params.at(kind), run, deploy, process, bus.get(),
                                    bus.get());
      c->Configure(ctx);
      parts[kind] = std::move(c);
    }
    for (int i = 0; i < 10; ++i)
      for (auto& [k, c] : parts) c->Poll();
    for (auto& [k, c] : parts) EXPECT_TRUE(c->Ready()) << k;
  }
  runtime::Component& operator[](const std::string& kind) { return *parts.at(kind); }
};

TEST(Components, EveryStepIsAllocationFreeAndTheLoopIsCrestSimulates) {
  const std::string file = ComposedDeploy("alloc", components::CrestCatalog().Kinds());
  constexpr uint64_t kSamples = 8000;  // into the identification (from sample 6000)
  Composed c(file, kSamples);
  c["plant_emulator"].Start();
  auto round = [&] {
    for (const char* k :
         {"encoder_acquisition", "reset_controller", "actuator_output", "plant_emulator"})
      c[k].Step();
  };
  for (int i = 0; i < 100; ++i) round();  // warm-up
  const std::array<std::string, 4> order{"encoder_acquisition", "reset_controller",
                                         "actuator_output", "plant_emulator"};
  std::array<runtime::Component*, 4> chain{};
  for (size_t i = 0; i < order.size(); ++i) chain[i] = &c[order[i]];
  std::array<size_t, 4> allocations{};
  for (int i = 0; i < 7000; ++i) {
    for (size_t j = 0; j < chain.size(); ++j) {
      test::AllocationScope scope;
      chain[j]->Step();
      allocations[j] += scope.allocations();
    }
  }
  for (size_t j = 0; j < chain.size(); ++j)
    EXPECT_EQ(allocations[j], 0u) << order[j] << " allocated in Step";
  // Poll (off the real-time path) publishes the loop-signal blocks; the identifier records them.
  for (int i = 0; i < 5; ++i) round();
  c["reset_controller"].Poll();
  c["frequency_identifier"].Poll();
  for (auto& [k, p] : c.parts) EXPECT_EQ(p->counters().sequence_gaps, 0u) << k;
  EXPECT_TRUE(c["plant_emulator"].Finished());
  EXPECT_TRUE(c["reset_controller"].Finished());

  // The identifier's raw record is crest simulate's, row for row.
  const studies::LoopSetup setup = studies::SetupFromDeploy(c.deploy);
  std::vector<crone::LoopSample> want;
  studies::SimulateLoop(setup, kSamples, {}, false, [&](std::span<const crone::LoopSample> b) {
    want.insert(want.end(), b.begin(), b.end());
  });
  std::ifstream raw(file.substr(0, file.rfind('/')) + "/identifier_raw.csv");
  std::string line;
  std::getline(raw, line);  // header
  size_t rows = 0;
  while (std::getline(raw, line)) {
    const uint64_t k = std::stoull(line.substr(0, line.find(',')));
    std::string expected = io::RecordRow(want.at(k), 20000.0);
    if (!expected.empty() && expected.back() == '\n') expected.pop_back();
    ASSERT_EQ(line, expected);
    ++rows;
  }
  EXPECT_EQ(rows, kSamples - 6000);
}

// A stand-in for hardware: an encoder that counts a ramp, and a DAC that keeps what it is sent.
struct Bench {
  static inline std::array<DriveSample, 4096> sent{};
  static inline size_t sent_count = 0;
  static inline uint64_t next_k = 0;
};

class RampEncoder : public EncoderDevice {
 public:
  void Open(runtime::ComponentContext&, const components::EncoderParams&) override {
    Bench::next_k = 0;
  }
  bool Ready() override { return true; }
  void BindTrigger(std::function<void()>) override {}
  bool Read(EncoderSample& out) noexcept override {
    if (Bench::next_k >= 1000) return false;
    out = {Bench::next_k, 0, static_cast<int64_t>(3 * Bench::next_k),
           messages::EncoderFlag::kValid};
    ++Bench::next_k;
    return true;
  }
};

class CapturingDac : public ActuatorDevice {
 public:
  void Open(runtime::ComponentContext&, const components::ActuatorParams&) override {
    Bench::sent_count = 0;
  }
  bool Ready() override { return true; }
  bool Write(const DriveSample& d) noexcept override {
    if (Bench::sent_count == Bench::sent.size()) return false;
    Bench::sent[Bench::sent_count++] = d;
    return true;
  }
};

// Counts 3 k, valid up to k = 499 and without the valid flag from 500 (a diverged stage).
class FailingEncoder : public RampEncoder {
 public:
  bool Read(EncoderSample& out) noexcept override {
    if (!RampEncoder::Read(out)) return false;
    if (out.k >= 500) out.flags = {};
    return true;
  }
};

TEST(Components, AnInvalidPositionStopsTheLoopAndNoCommandIsComputedFromIt) {
  RegisterEncoderDevice("test_failing",
                        [](io::StrictMap&) { return std::make_unique<FailingEncoder>(); });
  RegisterActuatorDevice("test_dac",
                         [](io::StrictMap&) { return std::make_unique<CapturingDac>(); });
  const std::string dir = test::TempDir("components_invalid_position");
  std::ofstream(dir + "/encoder.yaml") << "device: test_failing\nresolution_m: 1.0e-8\n";
  std::ofstream(dir + "/actuator.yaml") << "device: test_dac\nlimit: 10\n";
  const std::string file =
      ComposedDeploy("invalid", {"encoder_acquisition", "reset_controller", "actuator_output"},
                     {{"encoder_acquisition", dir + "/encoder.yaml"},
                      {"actuator_output", dir + "/actuator.yaml"}});
  Composed c(file, 1000);
  runtime::StepStatus controller = runtime::StepStatus::kOk;
  for (int i = 0; i < 1000; ++i) {
    c["encoder_acquisition"].Step();
    const runtime::StepStatus s = c["reset_controller"].Step();
    if (s == runtime::StepStatus::kFailed) controller = s;
    c["actuator_output"].Step();
  }
  EXPECT_EQ(controller, runtime::StepStatus::kFailed);
  // Commands for samples 0..499 only; before, sample 500's garbage position was controlled too.
  ASSERT_EQ(Bench::sent_count, 500u);
  EXPECT_EQ(Bench::sent[499].k, 499u);
  EXPECT_EQ(c["reset_controller"].last_error(),
            "the position of sample 500 is not valid (the encoder's flag): no command computed "
            "from it or after it");
}

TEST(Components, AHardwareDriverPlugsInByName) {
  RegisterEncoderDevice("test_ramp",
                        [](io::StrictMap&) { return std::make_unique<RampEncoder>(); });
  RegisterActuatorDevice("test_dac",
                         [](io::StrictMap&) { return std::make_unique<CapturingDac>(); });
  const std::string dir = test::TempDir("components_device_params");
  std::ofstream(dir + "/encoder.yaml") << "device: test_ramp\nresolution_m: 1.0e-8\n";
  std::ofstream(dir + "/actuator.yaml") << "device: test_dac\nlimit: 10\ndac_bits: 0\n";
  const std::string file =
      ComposedDeploy("devices", {"encoder_acquisition", "reset_controller", "actuator_output"},
                     {{"encoder_acquisition", dir + "/encoder.yaml"},
                      {"actuator_output", dir + "/actuator.yaml"}});
  Composed c(file, 1000);
  for (int i = 0; i < 1000; ++i)
    for (const char* k : {"encoder_acquisition", "reset_controller", "actuator_output"})
      c[k].Step();
  c["actuator_output"].SafeStop();
  ASSERT_EQ(Bench::sent_count, 1001u);
  // The commands are the controller's answer to the ramp, computed here without any component.
  components::ControllerCore controller(
      components::LoadControllerParams(kParams + "reset_controller.yaml", 20000.0), 20000.0);
  components::ActuatorCore dac(components::LoadActuatorParams(dir + "/actuator.yaml"), 20000.0);
  const components::EncoderCore encoder(components::LoadEncoderParams(dir + "/encoder.yaml"));
  for (uint64_t k = 0; k < 1000; ++k) {
    messages::Flags<messages::DriveFlag> flags;
    const double want =
        dac.Command(controller.Step(k, encoder.Position(static_cast<int64_t>(3 * k))).u, &flags);
    ASSERT_EQ(Bench::sent[k].k, k);
    ASSERT_EQ(Bench::sent[k].command, want) << "k = " << k;
  }
  EXPECT_TRUE(Bench::sent[1000].flags.has(messages::DriveFlag::kWatchdogSafe));
  EXPECT_EQ(Bench::sent[1000].command, 0.0);

  // An unknown device is refused before anything starts, naming the file and the known devices.
  std::ofstream(dir + "/encoder.yaml") << "device: renishaw_spi\n";
  try {
    CheckDeployment(runtime::LoadDeploy(file, components::CrestCatalog()), false);
    FAIL() << "unknown device accepted";
  } catch (const InvalidSpec& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("encoder.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("renishaw_spi"), std::string::npos) << m;
    EXPECT_NE(m.find("sim"), std::string::npos) << m;
  }
}

TEST(StageOutput, TicksPlaceCommandsByIndexRecordEveryTickAndAllocateNothing) {
  const std::string dir = test::TempDir("components_stage_output");
  runtime::RunSettings run;
  run.sample_rate_hz = 1000.0;
  run.latency_budget_samples = 1;
  run.deadline_periods = 2;
  StageOutput stage(run, -0.25, 10.0, dir + "/record.csv");
  std::vector<StageInput::Kind> kinds;
  kinds.reserve(4);
  {
    const test::AllocationScope scope;
    stage.Arrive(0, 0.5);
    stage.Arrive(0, 0.75);  // a second command for sample 0: not applied
    stage.Arrive(7, 1.0);   // beyond the stage clock at tick 0
    for (uint64_t s = 0; s < 2; ++s) kinds.push_back(stage.Tick(s, 1500).kind);
    stage.Arrive(1, 11.0);  // beyond the drive range: tick 2 misses, holds 0.5
    kinds.push_back(stage.Tick(2, 0).kind);
    stage.ArriveSafe(false);  // the actuator's watchdog
    kinds.push_back(stage.Tick(3, 0).kind);
    stage.Stop(4);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  using Kind = StageInput::Kind;
  EXPECT_EQ(kinds,
            (std::vector<Kind>{Kind::kBeforeFirst, Kind::kOnTime, Kind::kMiss, Kind::kSafe}));
  stage.Flush();
  std::ifstream in(dir + "/record.csv.partial");  // the name only once whole (below)
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text,
            "k,late_us,command,command_k,safe,miss\n0,1.500,0,-1,0,0\n1,1.500,0.5,0,0,0\n"
            "2,0.000,0.5,0,0,1\n3,0.000,-0.25,-1,1,0\n4,0.000,-0.25,-1,1,0\n");
  runtime::Counters c;
  stage.AddTo(c);
  EXPECT_EQ(c.late, 1u);
  EXPECT_EQ(c.window_dropped, 1u);
  EXPECT_EQ(c.bounds_dropped, 1u);
  EXPECT_EQ(c.invalid_dropped, 1u);
  EXPECT_EQ(c.trips, 1u);
  EXPECT_EQ(stage.last_error("DAC"),
            "the actuator sent its safe value at tick 3: the DAC's safe drive -0.25 is latched "
            "until the run ends");
  EXPECT_EQ(stage.Commit(), "");
  EXPECT_FALSE(fs::exists(dir + "/record.csv.partial"));
  std::ifstream renamed(dir + "/record.csv");
  EXPECT_EQ(
      std::string((std::istreambuf_iterator<char>(renamed)), std::istreambuf_iterator<char>()),
      text)
      << "renamed, as it was";
}

// A clocked DAC's record (issue 35, item 3): its clock may tick on past its component's stop, so it
// takes its name once the run's ticks are written; a run stopped before them leaves it .partial,
// still written as the clock goes; a full disk (/dev/full) is a failure naming the file.
TEST(StageOutput, AClockedDacsRecordTakesItsNameOnlyWithTheRunsTicksWritten) {
  const std::string dir = crest::test::TempDir("stage_output_commit_run");
  const auto lines = [](const std::string& file) {
    std::ifstream in(file);
    std::vector<std::string> out;
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
  };
  runtime::RunSettings run;
  run.latency_budget_samples = 1;
  run.deadline_periods = 100;
  run.sample_rate_hz = 1000.0;
  {
    StageOutput whole(run, 0.0, 10.0, dir + "/whole.csv");
    for (uint64_t s = 0; s < 5; ++s) whole.Tick(s, 0);
    EXPECT_EQ(whole.CommitRun(4), "") << "5 ticks written of a run of 4: whole";
    whole.Tick(5, 0);  // the clock ticks on after the commit: nothing torn, nothing written
    whole.Flush();
  }
  EXPECT_EQ(lines(dir + "/whole.csv").size(), 6u) << "the header and the 5 ticks before the commit";
  EXPECT_FALSE(fs::exists(dir + "/whole.csv.partial"));
  {
    StageOutput cut(run, 0.0, 10.0, dir + "/cut.csv");
    for (uint64_t s = 0; s < 3; ++s) cut.Tick(s, 0);
    EXPECT_EQ(cut.CommitRun(4), "") << "stopped early: no fault of the record's";
    cut.Tick(3, 0);
    cut.Flush();
    EXPECT_EQ(cut.commit_error(), "");
  }
  EXPECT_FALSE(fs::exists(dir + "/cut.csv"));
  const auto cut = lines(dir + "/cut.csv.partial");
  ASSERT_EQ(cut.size(), 5u);
  EXPECT_EQ(cut.back().substr(0, 2), "3,") << "the tick after the stop is in the .partial file";
  fs::create_symlink("/dev/full", dir + "/full.csv.partial");
  StageOutput full(run, 0.0, 10.0, dir + "/full.csv");
  for (uint64_t s = 0; s < 5; ++s) full.Tick(s, 0);
  EXPECT_EQ(full.CommitRun(4),
            dir +
                "/full.csv.partial: the stage record could not be written (No space left on "
                "device): it is kept as it is, not whole");
  EXPECT_FALSE(fs::exists(dir + "/full.csv"));
}

}  // namespace
}  // namespace crest::components
