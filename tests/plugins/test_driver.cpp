// Driver libraries for driver_plugin_test: a good one (an encoder that reads a strict option and a
// DAC that counts its writes), and, built with CREST_TEST_WRONG_ABI, one that says it was built for
// another driver ABI version.
#include "devices/driver_plugin.hpp"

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

void Register(DriverRegistrar& r) {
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
