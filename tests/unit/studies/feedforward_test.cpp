// The second-order feedforward of a fourth-order scan (components::ControllerCore with
// feedforward): with a perfect model of the plant, no delay, no disturbance and an ideal actuator,
// the feedforward alone (feedback off) makes the stage follow the scan to the encoder's resolution;
// and a controller parameter file derives the feedforward from the design plant, delay included.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "common/errors.hpp"
#include "design/controller_design.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"
#include "studies/in_process_loop.hpp"
#include "support/run_command.hpp"

namespace crest::studies {

using namespace components;
using namespace crone;

namespace {

constexpr double kFs = 20000.0;

TEST(Feedforward, AloneWithAPerfectModelTracksTheScanToTheEncoderResolution) {
  const io::DesignConfig config =
      io::LoadDesignConfig(CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml");
  LoopSetup s;
  s.sample_rate_hz = kFs;
  s.emulator.plant = config.plant_model->WithoutDelay();  // 0.5474 / (0.5718 s^2 + 0.95 s + 146.3)
  s.actuator.dac_bits = 0;
  s.actuator.limit = 1e3;
  s.actuator.slew_per_s = 1e12;
  s.controller.controller = design::DesignController(config).file;
  s.controller.feedback = false;
  s.controller.reference.kind = ReferenceKind::kScan;
  s.controller.reference.amplitude_m = 1e-4;  // 100 um
  s.controller.reference.velocity_m_s = 0.01;
  s.controller.reference.acceleration_m_s2 = 1.0;
  s.controller.reference.jerk_m_s3 = 200.0;
  s.controller.reference.snap_m_s4 = 1e5;
  s.controller.reference.cycles = 2;
  s.controller.feedforward = {true, 0.5718, 0.95, 146.3, 0.5474, 0.0};
  const Trajectory scan = Trajectory::TriangularScan(1e-4, 2, {0.01, 1.0, 200.0, 1e5});
  const uint64_t samples = static_cast<uint64_t>(std::ceil(scan.duration() * kFs)) + 200;
  double sum2 = 0.0, worst = 0.0;
  uint64_t n = 0;
  SimulateLoop(s, samples, {}, false, [&](std::span<const LoopSample> block) {
    for (const LoopSample& x : block) {
      sum2 += (x.r - x.y) * (x.r - x.y);
      worst = std::max(worst, std::abs(x.r - x.y));
      ++n;
    }
  });
  const double rms = std::sqrt(sum2 / static_cast<double>(n));
  std::cout << "feedforward alone, 2 scans of 100 um: rms error " << rms * 1e9 << " nm, max "
            << worst * 1e9 << " nm\n";
  EXPECT_LT(rms, 1e-8);  // the 10 nm encoder: counts = floor(y / 10 nm)
  EXPECT_LT(worst, 2e-8);
  // Without the feedforward the same scan is not tracked at all (the check can fail).
  s.controller.feedforward.enabled = false;
  double worst_without = 0.0;
  SimulateLoop(s, samples, {}, false, [&](std::span<const LoopSample> block) {
    for (const LoopSample& x : block) worst_without = std::max(worst_without, std::abs(x.r - x.y));
  });
  EXPECT_GT(worst_without, 5e-5);
}

TEST(Feedforward, FromThePlantTakesItsCoefficientsAndDelay) {
  const std::string dir = test::TempDir("feedforward_params");
  std::ofstream(dir + "/c.yaml")
      << "controller: { design: " CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml }\n"
      << "reference: { kind: scan, amplitude_m: 1.0e-4, velocity_m_s: 0.01, acceleration_m_s2: 1, "
         "jerk_m_s3: 200, snap_m_s4: 1.0e5 }\n"
      << "feedforward: { from: plant }\n";
  const ControllerParams p = LoadControllerParams(dir + "/c.yaml", kFs);
  ASSERT_TRUE(p.feedforward.enabled);
  // gain / (m s^2 + c s + k) normalised to m = 1: the paper's plant divided by 0.5718.
  EXPECT_NEAR(p.feedforward.damping / p.feedforward.mass, 0.95 / 0.5718, 1e-12);
  EXPECT_NEAR(p.feedforward.stiffness / p.feedforward.mass, 146.3 / 0.5718, 1e-9);
  EXPECT_NEAR(p.feedforward.gain / p.feedforward.mass, 0.5474 / 0.5718, 1e-12);
  EXPECT_DOUBLE_EQ(p.feedforward.advance_s, 2.5e-4);
  EXPECT_EQ(p.reference.kind, ReferenceKind::kScan);

  std::ofstream(dir + "/bad.yaml")
      << "controller: { design: " CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml }\n"
      << "feedforward: { from: guess }\n";
  try {
    LoadControllerParams(dir + "/bad.yaml", kFs);
    FAIL() << "feedforward.from: guess was accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("guess"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace crest::studies
