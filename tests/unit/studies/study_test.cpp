// The studies of crest experiment as data (studies/study.hpp): the study config and its errors, the
// run files it writes read back by the controller's own loader (the design redone per p, nu* as
// the paper's Table I), the emulator's model mismatch against the closed form, and the figures of
// merit on records whose answer is known.
#include "studies/study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "common/errors.hpp"
#include "crone/core/types.hpp"
#include "io/design_config.hpp"
#include "studies/in_process_loop.hpp"
#include "support/run_command.hpp"

namespace crest::studies {

using namespace components;
using namespace crone;

namespace {

namespace fs = std::filesystem;
const std::string kDeploy = CREST_SOURCE_DIR "/deploy";
constexpr double kFs = 20000.0;

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir + "/" + name) << text;
  return dir + "/" + name;
}

std::string Study(const std::string& extra_tracking = "", const std::string& extra_noise = "",
                  const std::string& extra = "") {
  return "stage: " + kDeploy + "/local.yaml\ndesign: " + kDeploy + "/designs/paper_table1.yaml\n" +
         extra +
         "gamma: 0.5\ntracking:\n  p: [1, 0.5]\n  scan: { amplitude_m: 1.0e-4, velocity_m_s: 0.01, "
         "acceleration_m_s2: 1, jerk_m_s3: 200, "
         "snap_m_s4: 1.0e5 }\n" +
         extra_tracking + "noise:\n  p: [1, 0.25]\n  freq_hz: [300, 1000]\n" + extra_noise;
}

// "file:line: ..." naming the key, for a study that must be refused.
void ExpectRefused(const std::string& text, const std::string& key, int line) {
  const std::string dir = test::TempDir("study_bad");
  const std::string file = Write(dir, "s.yaml", text);
  try {
    LoadStudyConfig(file);
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const InvalidSpec& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file + ":" + std::to_string(line)), std::string::npos) << what;
    EXPECT_NE(what.find(key), std::string::npos) << what;
  }
}

TEST(Study, ThePaperStudyLoadsAsWritten) {
  const StudyConfig s = LoadStudyConfig(kDeploy + "/studies/paper.yaml");
  EXPECT_EQ(s.tracking.p, (std::vector<double>{1, 0.75, 0.5, 0.25, 0}));
  EXPECT_EQ(s.noise.p, (std::vector<double>{1, 0}));
  EXPECT_EQ(s.noise.freq_hz, (std::vector<double>{300, 400, 500, 600, 700, 800, 900, 1000}));
  EXPECT_DOUBLE_EQ(s.noise.amplitude_m, 2e-6);
  EXPECT_DOUBLE_EQ(s.noise.duration_s, 5.0);
  EXPECT_DOUBLE_EQ(s.gamma, 0.5);
  EXPECT_EQ(s.tracking.scan.kind, ReferenceKind::kScan);
  EXPECT_EQ(s.tracking.scan.cycles, 2);
  EXPECT_TRUE(s.tracking.feedforward && s.tracking.feedforward_from_plant);
  ASSERT_TRUE(s.emulator);
  EXPECT_TRUE(fs::exists(*s.emulator));
  EXPECT_DOUBLE_EQ(s.sample_rate_hz, kFs);
  const StudyConfig d = LoadStudyConfig(kDeploy + "/studies/paper_disturbed.yaml");
  ASSERT_TRUE(d.emulator);
  EXPECT_DOUBLE_EQ(LoadEmulatorParams(*d.emulator).disturbance.amplitude, 0.05);
  EXPECT_DOUBLE_EQ(LoadEmulatorParams(*s.emulator).mass_scale, 1.05);
}

TEST(Study, BadStudiesAreRefusedNamingFileLineAndKey) {
  ExpectRefused(Study() + "colour: blue\n", "colour", 10);
  ExpectRefused(Study("  p_typo: 1\n"), "p_typo", 7);
  ExpectRefused("stage: nowhere.yaml\n", "stage", 1);
  // p outside [0, 1], a frequency off the 10 Hz grid, a scan limit that is not positive.
  ExpectRefused("stage: " + kDeploy + "/local.yaml\ndesign: " + kDeploy +
                    "/designs/paper_table1.yaml\ntracking:\n  p: [1, 1.5]\n  scan: "
                    "{ amplitude_m: 1.0e-4, velocity_m_s: 0.01, acceleration_m_s2: 1, jerk_m_s3: "
                    "200, snap_m_s4: 1.0e5 }\n",
                "1.5", 4);
  ExpectRefused(Study("", "  grid_hz: 10\n")
                    .replace(Study("", "  grid_hz: 10\n").find("[300, 1000]"), 11, "[305, 1000]"),
                "305", 9);
  ExpectRefused(Study().replace(Study().find("jerk_m_s3: 200"), 14, "jerk_m_s3: -2"), "jerk_m_s3",
                6);
  ExpectRefused(Study("", "  amplitude_m: -1\n"), "amplitude_m", 10);
}

TEST(Study, EachRunsControllerFileIsTheDesignRedoneForItsP) {
  const std::string dir = test::TempDir("study_runs");
  StudyConfig s = LoadStudyConfig(Write(dir, "s.yaml", Study()));
  // p = 1 is the linear CRONE design (Table I's nu = 0.84982); p = 0.5 is Table I itself (nu* =
  // 0.71087).
  const ControllerParams linear =
      LoadControllerParams(Write(dir, "c1.yaml", TrackingControllerYaml(s, 1.0)), kFs);
  const ControllerParams half =
      LoadControllerParams(Write(dir, "c05.yaml", TrackingControllerYaml(s, 0.5)), kFs);
  EXPECT_NEAR(linear.controller.design["nu"].get<double>(), 0.84982, 5e-6);
  EXPECT_NEAR(half.controller.design["nu"].get<double>(), 0.71087, 5e-6);
  EXPECT_DOUBLE_EQ(half.controller.controller.p, 0.5);
  EXPECT_DOUBLE_EQ(half.controller.controller.gamma, 0.5);
  // The same controller, to the bit, as the design file that says p = 0.5 itself.
  const ControllerParams direct = LoadControllerParams(
      Write(dir, "direct.yaml",
            "controller: { design: " + kDeploy + "/designs/paper_table1.yaml }\n"),
      kFs);
  EXPECT_EQ(io::ControllerToJson(half.controller)["nonreset"],
            io::ControllerToJson(direct.controller)["nonreset"]);
  EXPECT_EQ(io::ControllerToJson(half.controller)["reset"],
            io::ControllerToJson(direct.controller)["reset"]);
  // The scan and the feedforward as the study says; no excitation for tracking.
  EXPECT_EQ(half.reference.kind, ReferenceKind::kScan);
  EXPECT_DOUBLE_EQ(half.reference.amplitude_m, 1e-4);
  EXPECT_DOUBLE_EQ(half.reference.snap_m_s4, 1e5);
  EXPECT_TRUE(half.feedforward.enabled);
  EXPECT_DOUBLE_EQ(half.feedforward.advance_s, 2.5e-4);
  EXPECT_FALSE(half.excitation_from_identifier);
  // Noise: no reference, the identifier's sine, which sits exactly on its frequency.
  const ControllerParams noise =
      LoadControllerParams(Write(dir, "n.yaml", NoiseControllerYaml(s, 0.25)), kFs);
  EXPECT_EQ(noise.reference.kind, ReferenceKind::kNone);
  EXPECT_TRUE(noise.excitation_from_identifier);
  EXPECT_DOUBLE_EQ(noise.controller.controller.p, 0.25);
  const IdentifierParams ident =
      LoadIdentifierParams(Write(dir, "i.yaml", IdentifierParamsYaml(NoiseIdentifier(s, 300.0))));
  const messages::ExcitationPlan plan = ExcitationPlanFor(ident, kFs, 1);
  EXPECT_DOUBLE_EQ(plan.frequency_hz[0], 300.0);  // 20000 / 67 would be 298.5 Hz without the grid
  const Excitation e(plan, kFs);
  EXPECT_EQ(e.measure_samples(0), static_cast<uint64_t>(s.noise.duration_s * kFs));
  EXPECT_EQ(e.measure_start(0), static_cast<uint64_t>(s.noise.settle_s * kFs));
}

TEST(Study, GammaAndPOverridesAreCheckedWhereTheyAreWritten) {
  const std::string dir = test::TempDir("study_overrides");
  for (const auto& [text, key] : std::vector<std::pair<std::string, std::string>>{
           {"controller: { design: " + kDeploy + "/designs/paper_table1.yaml, p: 1.5 }\n",
            "controller.p"},
           {"controller: { design: " + kDeploy + "/designs/paper_table1.yaml, gamma: -0.1 }\n",
            "controller.gamma"},
           {"controller: { file: x.json, p: 0.5 }\n", "controller"}}) {
    const std::string file = Write(dir, "c.yaml", text);
    try {
      LoadControllerParams(file, kFs);
      ADD_FAILURE() << text;
    } catch (const InvalidSpec& e) {
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(Study, TheEmulatorsMassMismatchIsTheHeavierStageInClosedForm) {
  const io::DesignConfig config = io::LoadDesignConfig(kDeploy + "/designs/paper_table1.yaml");
  EmulatorParams p;
  p.plant = *config.plant_model;
  p.mass_scale = 1.05;
  p.gain_scale = 0.9;
  const crone::Zpk emulated = EmulatedPlant(p);
  // 0.9 * 0.5474 / (1.05 * 0.5718 s^2 + 0.95 s + 146.3): the roots by the quadratic formula.
  const double a = 1.05 * 0.5718, b = 0.95, c = 146.3;
  const crone::Complex root = (-b + std::sqrt(crone::Complex(b * b - 4 * a * c))) / (2 * a);
  ASSERT_EQ(emulated.poles().size(), 2u);
  const double miss =
      std::min(std::abs(emulated.poles()[0] - root), std::abs(emulated.poles()[1] - root));
  EXPECT_LT(miss, 1e-12 * std::abs(root));
  for (double w : {0.0, 10.0, 628.3, 6.3e4}) {
    const crone::Complex s(0.0, w);
    const crone::Complex expected = 0.9 * 0.5474 / (a * s * s + b * s + c) * std::exp(-s * 2.5e-4);
    EXPECT_LT(std::abs(emulated.Evaluate(w) - expected), 1e-12 * std::abs(expected)) << w;
  }
  EXPECT_DOUBLE_EQ(emulated.delay_s(), 2.5e-4);
  // A mass needs the plant gain / (m s^2 + c s + k): another form is refused naming the key.
  const std::string dir = test::TempDir("study_mismatch");
  const std::string file = Write(dir, "e.yaml",
                                 "plant: { numerator: [1, 1], denominator: [1, 2, 3] "
                                 "}\nmodel_mismatch: { mass_scale: 1.1 }\n");
  try {
    LoadEmulatorParams(file);
    ADD_FAILURE();
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("model_mismatch.mass_scale"), std::string::npos)
        << e.what();
  }
  Write(dir, "g.yaml",
        "plant: { numerator: [1], denominator: [1, 2, 3] }\nmodel_mismatch: { gain_scale: 0 }\n");
  EXPECT_THROW(LoadEmulatorParams(dir + "/g.yaml"), InvalidSpec);
}

TEST(Study, FiguresOfMeritOnRecordsWithAKnownAnswer) {
  std::vector<LoopSample> record;
  // e = r - y alternating +3 nm, -4 nm: rms sqrt((9 + 16) / 2) nm, max 4 nm; u up to -2.5; 2
  // resets.
  for (uint64_t k = 0; k < 10; ++k) {
    LoopSample s;
    s.k = k;
    s.r = 1e-6;
    s.y = 1e-6 - (k % 2 ? -4e-9 : 3e-9);
    s.u = k == 7 ? -2.5 : 0.1;
    s.reset = k == 2 || k == 5;
    record.push_back(s);
  }
  const TrackingFigures f = TrackingFiguresOf(record);
  EXPECT_NEAR(f.rms_error_m, std::sqrt(12.5) * 1e-9, 1e-21);
  EXPECT_NEAR(f.max_error_m, 4e-9, 1e-21);
  EXPECT_DOUBLE_EQ(f.max_abs_u, 2.5);
  EXPECT_EQ(f.resets, 2u);
  EXPECT_EQ(f.samples, 10u);
  // Power of y over samples 2..5: four samples near 1 um.
  double expected = 0.0;
  for (uint64_t k = 2; k < 6; ++k) expected += record[k].y * record[k].y / 4.0;
  EXPECT_DOUBLE_EQ(OutputPower(record, 2, 4), expected);
  EXPECT_THROW(OutputPower(record, 8, 4), InvalidSpec);  // samples 10 and 11 are not in the record
  EXPECT_NEAR(PowerReductionDb(2.0, 1.0), 3.0102999566398, 1e-12);
  EXPECT_LT(PowerReductionDb(1.0, 2.0), 0.0);
}

}  // namespace
}  // namespace crest::studies
