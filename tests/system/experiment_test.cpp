// crest experiment tracking and noise end to end on a short study: through the five processes of
// deploy/local.yaml in lockstep and in one process, the same records and figures to the bit; the
// predicted margins and the describing function's noise prediction; uncertified controllers not
// run. Domains 72 and 73.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/run_command.hpp"

namespace {

using crest::test::Crest;
namespace fs = std::filesystem;

const std::string kDeploy = CREST_SOURCE_DIR "/deploy";

// The paper's study, short: one 100 um scan; one 500 Hz sine, 0.1 s settled and 0.1 s measured.
std::string ShortStudy() {
  const std::string dir = crest::test::TempDir("experiment_study");
  std::ofstream(dir + "/short.yaml")
      << "stage: " << kDeploy << "/local.yaml\ndesign: " << kDeploy
      << "/designs/paper_table1.yaml\n"
      << "emulator: " << kDeploy << "/params/studies/plant_emulator.yaml\ngamma: 0.5\n"
      << "tracking:\n  p: [1, 0.5]\n  scan: { amplitude_m: 1.0e-4, velocity_m_s: 0.01, "
         "acceleration_m_s2: 1, "
         "jerk_m_s3: 200, snap_m_s4: 1.0e5, cycles: 1 }\n  feedforward: { from: plant }\n  tail_s: "
         "0.02\n"
      << "noise:\n  p: [1, 0.5]\n  freq_hz: [500]\n  amplitude_m: 2.0e-6\n  settle_s: 0.05\n  "
         "duration_s: 0.1\n";
  return dir + "/short.yaml";
}

nlohmann::json Load(const std::string& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

std::string Bytes(const std::string& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The figures of both runs, without the fields that name where they were written.
nlohmann::json Figures(nlohmann::json j) {
  j.erase("distributed");
  for (auto& run : j["runs"]) run.erase("record");
  for (auto& f : j["frequencies"])
    for (auto& run : f["runs"]) run.erase("record");
  return j;
}

// One study through the five processes of local.yaml (into a) and in this process (into b).
void RunBoth(const std::string& kind, const std::string& study, int domain, const std::string& a,
             const std::string& b) {
  const auto d = Crest("experiment " + kind + " " + study + " --deploy " + kDeploy +
                       "/local.yaml --domain " + std::to_string(domain) + " --out " + a);
  ASSERT_EQ(d.exit_code, 0) << d.out;
  const auto p = Crest("experiment " + kind + " " + study + " --out " + b);
  ASSERT_EQ(p.exit_code, 0) << p.out;
}

TEST(Experiment, TrackingDistributedAndInProcessGiveTheSameRecordsToTheBit) {
  const std::string study = ShortStudy();
  const std::string a = crest::test::TempDir("experiment_t_distributed"),
                    b = crest::test::TempDir("experiment_t_in_process");
  ASSERT_NO_FATAL_FAILURE(RunBoth("tracking", study, 72, a, b));
  const auto ja = Load(a + "/tracking.json"), jb = Load(b + "/tracking.json");
  EXPECT_TRUE(ja["distributed"].get<bool>());
  EXPECT_FALSE(jb["distributed"].get<bool>());
  EXPECT_EQ(Figures(ja), Figures(jb));
  ASSERT_EQ(ja["runs"].size(), 2u);
  for (const char* run : {"/p=1/loop.csv", "/p=0.5/loop.csv"}) {
    const std::string ra = Bytes(a + run);
    EXPECT_GT(ra.size(), 1000u) << run;
    EXPECT_EQ(ra, Bytes(b + run)) << run;
  }
  for (const auto& run : ja["runs"]) {
    EXPECT_TRUE(run["certified"].get<bool>());
    EXPECT_GT(run["rms_error_nm"].get<double>(), 0.0);
    // The scan is tracked, not lost.
    EXPECT_LT(run["rms_error_nm"].get<double>(), 1000.0) << run.dump();
    // The delay costs w_c tau = 360 deg * 100 Hz * 250 us = 9 deg at the 100 Hz crossover.
    EXPECT_NEAR(
        run["phase_margin_no_delay_deg"].get<double>() - run["phase_margin_deg"].get<double>(), 9.0,
        0.05)
        << run.dump();
  }
  EXPECT_NEAR(ja["runs"][0]["nu"].get<double>(), 0.84982,
              5e-6);  // Table I: nu, and nu* for p = 0.5
  EXPECT_NEAR(ja["runs"][1]["nu"].get<double>(), 0.71087, 5e-6);
  EXPECT_GT(ja["runs"][1]["resets"].get<uint64_t>(), 0u);
  const std::string report = Bytes(a + "/report.md");
  EXPECT_NE(report.find("480.1"), std::string::npos);  // the paper's Table II beside ours
  EXPECT_NE(report.find("385.6"), std::string::npos);
  for (const char* f :
       {"/tracking.svg", "/bode.svg", "/p=0.5/reset_controller.yaml", "/p=0.5/launch.json"})
    EXPECT_TRUE(fs::exists(a + f)) << f;
}

TEST(Experiment, NoiseDistributedAndInProcessAgreeAndFollowTheDescribingFunction) {
  const std::string study = ShortStudy();
  const std::string a = crest::test::TempDir("experiment_n_distributed"),
                    b = crest::test::TempDir("experiment_n_in_process");
  ASSERT_NO_FATAL_FAILURE(RunBoth("noise", study, 73, a, b));
  const auto ja = Load(a + "/noise.json"), jb = Load(b + "/noise.json");
  EXPECT_EQ(Figures(ja), Figures(jb));
  for (const char* run : {"/f=500/p=1/loop.csv", "/f=500/p=0.5/loop.csv"})
    EXPECT_EQ(Bytes(a + run), Bytes(b + run)) << run;
  ASSERT_EQ(ja["frequencies"].size(), 1u);
  const auto& f = ja["frequencies"][0];
  EXPECT_DOUBLE_EQ(f["frequency_hz"].get<double>(), 500.0);
  const auto& reset = f["runs"][1];
  // The sine's own transmission against the describing function's |T(p=1)| / |T(p=0.5)|.
  EXPECT_NEAR(reset["reduction_at_f_db"].get<double>(),
              reset["predicted_reduction_at_f_db"].get<double>(), 0.3)
      << f.dump(2);
  EXPECT_GT(reset["predicted_reduction_at_f_db"].get<double>(),
            0.3);  // reset attenuates: the check can fail
  for (const char* file : {"/report.md", "/noise.svg", "/noise_reduction.svg", "/bode.svg"})
    EXPECT_TRUE(fs::exists(a + file)) << file;
}

// On a loop that is not the paper's (here its design at 80 Hz instead of 100 Hz), the reports set
// no paper numbers beside their own: no column, no comparison, null in the summary.
TEST(Experiment, ThePapersNumbersAppearOnThePapersLoopOnly) {
  const std::string dir = crest::test::TempDir("experiment_other_loop");
  std::ifstream in(kDeploy + "/designs/paper_table1.yaml");
  std::stringstream design;
  design << in.rdbuf();
  std::string text = design.str();
  text.replace(text.find("crossover_hz: 100"), 17, "crossover_hz: 80");
  std::ofstream(dir + "/design.yaml") << text;
  std::string study = Bytes(ShortStudy());
  study.replace(study.find(kDeploy + "/designs/paper_table1.yaml"),
                (kDeploy + "/designs/paper_table1.yaml").size(), dir + "/design.yaml");
  std::ofstream(dir + "/study.yaml") << study;
  const auto t = Crest("experiment tracking " + dir + "/study.yaml --out " + dir + "/t");
  ASSERT_EQ(t.exit_code, 0) << t.out;
  const std::string tracking = Bytes(dir + "/t/report.md");
  EXPECT_EQ(tracking.find("paper (nm)"), std::string::npos) << tracking;
  EXPECT_EQ(tracking.find("Against the paper"), std::string::npos);
  EXPECT_NE(tracking.find("not the paper's, so not compared"), std::string::npos);
  EXPECT_EQ(tracking.find("480.1"), std::string::npos);
  for (const auto& run : Load(dir + "/t/tracking.json")["runs"])
    EXPECT_TRUE(run["paper_rms_error_nm"].is_null()) << run.dump();
  const auto n = Crest("experiment noise " + dir + "/study.yaml --out " + dir + "/n");
  ASSERT_EQ(n.exit_code, 0) << n.out;
  const std::string noise = Bytes(dir + "/n/report.md");
  EXPECT_EQ(noise.find("paper (dB)"), std::string::npos) << noise;
  EXPECT_EQ(noise.find("Against the paper"), std::string::npos);
  // Every table row has as many cells as its header.
  const std::string header = noise.substr(noise.find("| f (Hz) |"));
  const auto cells = [](const std::string& line) {
    return std::count(line.begin(), line.end(), '|');
  };
  std::stringstream rows(header);
  std::string first, line;
  std::getline(rows, first);
  for (int i = 0; i < 2 && std::getline(rows, line); ++i)
    EXPECT_EQ(cells(line), cells(first)) << line;
}

TEST(Experiment, UncertifiedControllersAreNotRun) {
  const std::string study = ShortStudy();
  const std::string out = crest::test::TempDir("experiment_uncertified");
  // gamma = 0.5, p = 0: the H_beta condition has no solution (crest stability says why).
  const auto t = Crest("experiment tracking " + study + " --p 1,0 --out " + out);
  EXPECT_EQ(t.exit_code, 3) << t.out;
  EXPECT_NE(t.out.find("p = 0: not certified"), std::string::npos) << t.out;
  EXPECT_TRUE(fs::exists(out + "/p=1/loop.csv"));
  EXPECT_FALSE(fs::exists(out + "/p=0/loop.csv"));
  EXPECT_NE(Bytes(out + "/report.md").find("not run"), std::string::npos);
  const auto n = Crest("experiment noise " + study + " --p 0,1 --out " + out + "/noise");
  EXPECT_EQ(n.exit_code, 3) << n.out;
  EXPECT_NE(n.out.find("the reference p = 0 is not certified"), std::string::npos) << n.out;
  // Values from the command line are checked as the file's are.
  const auto bad = Crest("experiment noise " + study + " --freq-hz 505 --out " + out + "/bad");
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("505"), std::string::npos) << bad.out;
}

}  // namespace
