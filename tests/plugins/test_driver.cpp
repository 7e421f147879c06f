// Driver libraries for the tests: a good one (an encoder that reads a strict option, a DAC that
// counts its writes, and a stage on its own sample clock, for trust_test), and, built with
// CREST_TEST_WRONG_ABI, one that says it was built for another driver ABI version.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <thread>

#include "devices/driver_plugin.hpp"
#include "io/strict_yaml.hpp"
#include "plant_emulator/emulator_core.hpp"

namespace {

using namespace crest::components;

class ConstantEncoder : public EncoderDevice {
 public:
  explicit ConstantEncoder(int64_t counts) : counts_(counts) {}
  void Open(crest::runtime::ComponentContext&, const EncoderParams&) override {}
  bool Ready() override { return true; }
  void BindTrigger(std::function<void()>) override {}
  bool Read(EncoderSample& out) noexcept override {
    out.counts = counts_;
    out.flags = crest::messages::EncoderFlag::kValid;
    return true;
  }

 private:
  int64_t counts_;
};

class CountingDac : public ActuatorDevice {
 public:
  void Open(crest::runtime::ComponentContext&, const ActuatorParams&) override {}
  bool Ready() override { return true; }
  bool Write(const DriveSample&) noexcept override { return true; }
};

// A stage whose encoder and DAC share one sample clock, as a DAQ card's do: at each edge s of the
// clock the DAC puts out the value crest chose for tick s, the plant (an EmulatorCore, from the
// stage option's emulator parameters) advances over s -> s + 1 and the encoder latches reading
// s + 1. The clock runs on the wall clock at the run's rate, whether commands come or not.
struct ClockedStage {
  std::mutex mutex;  // the DAC's tick, against its binding and unbinding
  ActuatorDevice::ClockTick tick;
};
ClockedStage& TheClockedStage() {
  static ClockedStage stage;
  return stage;
}

class ClockedEncoder : public EncoderDevice {
 public:
  explicit ClockedEncoder(std::string stage_params) : stage_params_(std::move(stage_params)) {}
  ~ClockedEncoder() override {
    stop_ = true;
    if (clock_.joinable()) clock_.join();
  }
  void Open(crest::runtime::ComponentContext& ctx, const EncoderParams&) override {
    core_ =
        std::make_unique<EmulatorCore>(LoadEmulatorParams(stage_params_), ctx.run().sample_rate_hz);
    samples_ = ctx.run().samples;
    period_ = std::chrono::nanoseconds(std::llround(1e9 / ctx.run().sample_rate_hz));
    threads_ = ctx.realtime_threads();  // kept for Start
  }
  bool Ready() override { return true; }
  void BindTrigger(std::function<void()> step) override { step_ = std::move(step); }
  bool OwnsClock() const override { return true; }
  void Start() override {
    // The stage's clock is part of the loop: through crest, at the deployment's priority and CPUs.
    clock_ = threads_.Start("stage clock", [this] { Run(); });
  }
  bool Read(EncoderSample& out) noexcept override {
    if (!pending_) return false;
    out = reading_;
    pending_ = false;
    return true;
  }

 private:
  void Latch() {
    reading_ = {core_->k(),
                std::chrono::duration_cast<std::chrono::nanoseconds>(
                    std::chrono::steady_clock::now().time_since_epoch())
                    .count(),
                core_->Counts(), crest::messages::EncoderFlag::kValid};
    pending_ = true;
    if (step_) step_();
  }
  void Run() {
    Latch();  // reading 0 at the start
    const auto t0 = std::chrono::steady_clock::now();
    for (uint64_t s = 0; (samples_ == 0 || s + 1 < samples_) && !stop_; ++s) {
      const auto edge = t0 + (s + 1) * period_;
      std::this_thread::sleep_until(edge);
      const int64_t late = (std::chrono::steady_clock::now() - edge).count();
      double u = 0.0;
      {
        ClockedStage& stage = TheClockedStage();
        std::lock_guard<std::mutex> lock(stage.mutex);
        if (stage.tick) u = stage.tick(s, late).command;
      }
      core_->Step(u);
      Latch();
    }
  }

  std::string stage_params_;
  std::unique_ptr<EmulatorCore> core_;
  uint64_t samples_ = 0;
  std::chrono::nanoseconds period_{0};
  crest::runtime::RealtimeThreads threads_;
  std::function<void()> step_;
  std::thread clock_;
  std::atomic<bool> stop_{false};
  EncoderSample reading_{};
  bool pending_ = false;
};

class ClockedDac : public ActuatorDevice {
 public:
  ~ClockedDac() override { BindClock({}); }
  void Open(crest::runtime::ComponentContext&, const ActuatorParams&) override {}
  bool Ready() override { return true; }
  bool Write(const DriveSample&) noexcept override { return true; }  // the stop: the clock holds it
  bool Clocked() const override { return true; }
  void BindClock(ClockTick tick) override {
    ClockedStage& stage = TheClockedStage();
    std::lock_guard<std::mutex> lock(stage.mutex);
    stage.tick = std::move(tick);
  }
};

void Register(DriverRegistrar& r) {
  r.AddEncoder("test_clocked_encoder", [](crest::io::StrictMap& options) {
    return std::make_unique<ClockedEncoder>(
        crest::io::PathRelativeTo(options.source().name, options.String("stage")).string());
  });
  // Its stage file is checked before any process starts (the driver ABI's validation entry).
  r.CheckOptions("test_clocked_encoder", [](crest::io::StrictMap& options) {
    const std::string stage = options.String("stage");
    if (!std::filesystem::exists(crest::io::PathRelativeTo(options.source().name, stage)))
      options.Fail("stage", options.PathOf("stage") + ": " + stage + " does not exist");
  });
  r.AddActuator("test_clocked_dac",
                [](crest::io::StrictMap&) { return std::make_unique<ClockedDac>(); });
  r.AddEncoder("test_plugin_encoder", [](crest::io::StrictMap& options) {
    return std::make_unique<ConstantEncoder>(options.Integer("counts", 7));
  });
  r.AddActuator("test_plugin_dac",
                [](crest::io::StrictMap&) { return std::make_unique<CountingDac>(); });
}

}  // namespace

#ifndef CREST_TEST_WRONG_ABI
CREST_DRIVER_PLUGIN(Register)
#else
extern "C" __attribute__((visibility("default"))) uint32_t crest_driver_abi_version() { return 99; }
extern "C" __attribute__((visibility("default"))) void crest_register_drivers(DriverRegistrar& r) {
  Register(r);
}
#endif
