// stage_io: the encoder and the DAC of one stage, as a driver library (devices/driver_plugin.hpp).
//
//   encoder_acquisition: driver: { library: libstage_io.so, name: stage_encoder,
//                                  options: { stage: plant_emulator.yaml } }
//   actuator_output:     driver: { library: libstage_io.so, name: stage_dac }
//
// The encoder owns the run's clock: once the run starts it latches reading k, hands it to the loop
// (the bound step), waits for the DAC's command for sample k, applies it over one sample and goes
// on with k + 1: the order of crest simulate, so the record is the same to the bit. A real driver
// would latch on its hardware's sample clock instead of waiting for the command.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include "devices/driver_plugin.hpp"
#include "plant_emulator/emulator_core.hpp"

namespace {

using namespace crest::components;
using crest::messages::DriveFlag;

// The stage both devices talk to (one per process, as one stage is wired to one host).
struct Stage {
  std::mutex mutex;
  std::condition_variable command_arrived;
  std::unique_ptr<EmulatorCore> core;
  int64_t command_k = -1;  // the last command's sample
  double command = 0.0;
};
Stage& TheStage() {
  static Stage stage;
  return stage;
}

class StageEncoder : public EncoderDevice {
 public:
  explicit StageEncoder(std::string stage_params) : stage_params_(std::move(stage_params)) {}
  ~StageEncoder() override {
    stop_ = true;
    TheStage().command_arrived.notify_all();
    if (clock_.joinable()) clock_.join();
  }
  void Open(crest::runtime::ComponentContext& ctx, const EncoderParams&) override {
    Stage& s = TheStage();
    std::lock_guard<std::mutex> lock(s.mutex);
    s.core =
        std::make_unique<EmulatorCore>(LoadEmulatorParams(stage_params_), ctx.run().sample_rate_hz);
    samples_ = ctx.run().samples;
    sample_rate_hz_ = ctx.run().sample_rate_hz;
    threads_ = ctx.realtime_threads();  // its clock thread runs as the deployment's rate loop
  }
  bool Ready() override { return true; }
  void BindTrigger(std::function<void()> step) override { step_ = std::move(step); }
  bool OwnsClock() const override { return true; }
  void Start() override {
    clock_ = threads_.Start("stage clock", [this] { Run(); });
  }
  bool Read(EncoderSample& out) noexcept override {
    if (!pending_) return false;
    out = reading_;
    pending_ = false;
    return true;
  }

 private:
  void Run() {
    Stage& s = TheStage();
    for (uint64_t k = 0; k < samples_ && !stop_; ++k) {
      {
        std::lock_guard<std::mutex> lock(s.mutex);
        // Lockstep time: k sample periods, in ns.
        reading_ = {k, static_cast<int64_t>(static_cast<double>(k) * 1e9 / sample_rate_hz_),
                    s.core->Counts(), crest::messages::EncoderFlag::kValid};
        pending_ = true;
      }
      if (step_) step_();
      std::unique_lock<std::mutex> lock(s.mutex);
      if (!s.command_arrived.wait_for(lock, std::chrono::seconds(10), [&] {
            return stop_ || s.command_k >= static_cast<int64_t>(k);
          }))
        return;  // no command for 10 s: the loop is gone
      if (stop_) return;
      s.core->Step(s.command);
    }
  }

  std::string stage_params_;
  uint64_t samples_ = 0;
  double sample_rate_hz_ = 0.0;
  crest::runtime::RealtimeThreads threads_;
  std::function<void()> step_;
  std::thread clock_;
  std::atomic<bool> stop_{false};
  EncoderSample reading_{};
  bool pending_ = false;
};

class StageDac : public ActuatorDevice {
 public:
  void Open(crest::runtime::ComponentContext&, const ActuatorParams&) override {}
  bool Ready() override { return true; }
  bool Write(const DriveSample& d) noexcept override {
    // The safe value at the end: nothing to advance.
    if (d.flags.has(DriveFlag::kWatchdogSafe)) return true;
    Stage& s = TheStage();
    {
      std::lock_guard<std::mutex> lock(s.mutex);
      s.command = d.command;
      s.command_k = static_cast<int64_t>(d.k);
    }
    s.command_arrived.notify_all();
    return true;
  }
};

void Register(DriverRegistrar& r) {
  r.AddEncoder("stage_encoder", [](crest::io::StrictMap& options) {
    return std::make_unique<StageEncoder>(
        crest::io::PathRelativeTo(options.source().name, options.String("stage")).string());
  });
  r.AddActuator("stage_dac", [](crest::io::StrictMap&) { return std::make_unique<StageDac>(); });
}

}  // namespace

CREST_DRIVER_PLUGIN(Register)
