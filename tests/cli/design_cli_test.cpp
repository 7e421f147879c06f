// The crest executable end to end: JSON contracts, exit codes, and no partial output on errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "support/run_command.hpp"

namespace {

namespace fs = std::filesystem;
using crest::test::CommandResult;
using crest::test::Crest;

fs::path TempDir(const std::string& name) { return crest::test::TempDir("cli-" + name); }

const std::string kPaper = std::string(CREST_SOURCE_DIR) + "/deploy/designs/paper_table1.yaml";

TEST(Crest, VersionNamesTheReleaseAndTheDriverAbi) {
  const CommandResult r = Crest("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, std::string("crest ") + CREST_VERSION + " (driver ABI version 3)\n");
}

TEST(CrestDesign, JsonHasTheIssueFields) {
  const CommandResult r = Crest("design " + kPaper + " --json --eval-hz 10,100,1000");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"nu", "c0", "phase_lead_deg", "nonreset", "reset", "open_loop"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* part : {"nonreset", "reset"})
    for (const char* key : {"gain", "zeros_rad_s", "poles_rad_s"})
      EXPECT_TRUE(j[part].contains(key)) << part << key;
  for (const char* key : {"crossover_hz", "phase_margin_deg", "gain_margin_db"})
    EXPECT_TRUE(j["open_loop"][key].is_number()) << key;
  ASSERT_EQ(j["eval"].size(), 3u);
  for (const auto& e : j["eval"])
    for (const char* key : {"hz", "nonreset", "reset_df", "open_loop"})
      EXPECT_TRUE(e.contains(key)) << key;
  // The certificate status travels with the design.
  EXPECT_TRUE(j["certificate"]["certified"].get<bool>());
  EXPECT_NEAR(j["nu"].get<double>(), 0.71087, 1e-5);
  EXPECT_NEAR(j["phase_lead_deg"].get<double>(), 10.5257, 1e-4);
  // The open loop at the crossover has unit gain: C0 was chosen for it.
  const auto& at100 = j["eval"][1]["open_loop"];
  EXPECT_NEAR(std::hypot(at100[0].get<double>(), at100[1].get<double>()), 1.0, 1e-9);
  // The nonreset gain is k in k prod(s - z)/prod(s - p): 2.387e10/0.0285 in the paper.
  EXPECT_NEAR(j["nonreset"]["gain"].get<double>() / (2.387e10 / 0.0285), 1.0, 0.005);
}

TEST(CrestDesign, OutWritesTheReportFiles) {
  const fs::path dir = TempDir("out");
  const CommandResult r = Crest("design " + kPaper + " --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (const char* f : {"design.json", "controller.json", "report.md", "bode.svg"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  std::ifstream in(dir / "controller.json");
  const auto controller = nlohmann::json::parse(in);
  EXPECT_EQ(controller["format"], "crest-controller");
  EXPECT_TRUE(controller["certificate"]["certified"].get<bool>());
  EXPECT_EQ(controller["certificate"]["delay"], "ignore");
  EXPECT_EQ(controller["sample_rate_hz"], 20000.0);
  // The certificate says what it covers, and the report says it in words.
  const auto& scope = controller["certificate"]["scope"];
  EXPECT_EQ(scope["delay"], "ignore");
  EXPECT_EQ(scope["plant"], "model");
  EXPECT_DOUBLE_EQ(scope["loop_delay_s"].get<double>(), 2.5e-4);
  EXPECT_EQ(scope["words"], "the loop's 250 us delay ignored (the paper's choice)");
  std::ifstream report(dir / "report.md");
  const std::string md((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(
      md.find("**Stability:** certified by the H_beta LMI (CSDP) test, with the loop's 250 us "
              "delay ignored (the paper's choice)."),
      std::string::npos)
      << md;
  EXPECT_NE(md.find("![Nyquist](nyquist.svg)"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CrestDesign, TheNyquistFigureMarksWhereTheExactDelayCertificateBinds) {
  // Table I at p = 0.75 certified with the delay exactly (the default once the paper's
  // stability: { delay: ignore } is gone): its bounds on beta come from 448 Hz and 901 Hz.
  const fs::path dir = TempDir("nyquist");
  std::ifstream in(kPaper);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("p: 0.5"), 6, "p: 0.75");
  text.replace(text.find("stability: { delay: ignore }"), 28, "");
  std::ofstream(dir / "exact.yaml") << text;
  const CommandResult r =
      Crest("design " + (dir / "exact.yaml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("certificate covers  the loop's 250 us delay exactly"), std::string::npos)
      << r.out;
  std::ifstream svg(dir / "out" / "nyquist.svg");
  const std::string figure((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
  EXPECT_GT(figure.size(), 10000u);
  for (const char* label : {"Re L", "Im L", "|L| = 1", "beta bound from below at 901.0 Hz",
                            "beta bound from above at 448.1 Hz", "reset (DF)"})
    EXPECT_NE(figure.find(label), std::string::npos) << label;
  fs::remove_all(dir);
}

TEST(CrestDesign, BadInputExitsTwoAndLeavesNothing) {
  const fs::path dir = TempDir("bad");
  const fs::path config = dir / "bad.yaml";
  std::ifstream in(kPaper);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("gamma: 0.5"), 10, "gamma: 7");
  std::ofstream(config) << text;
  const fs::path out = dir / "out";
  const CommandResult r = Crest("design " + config.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("bad.yaml:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("reset.gamma = 7 outside [0, 1]"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  const CommandResult missing = Crest("design " + (dir / "nope.yaml").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.out.find("nope.yaml: does not exist"), std::string::npos) << missing.out;
  EXPECT_EQ(Crest("design " + kPaper + " --eval-hz 10,-3").exit_code, 2);
  fs::remove_all(dir);
}

TEST(CrestDf, CleggElementJson) {
  const fs::path dir = TempDir("df");
  std::ofstream(dir / "clegg.yaml") << "A: [[0]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\ngamma: 0\n";
  const CommandResult r =
      Crest("df " + (dir / "clegg.yaml").string() + " --eval-hz 1,10 --harmonics 5 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["points"].size(), 2u);
  const auto& p = j["points"][0];
  EXPECT_NEAR(p["phase_lead_deg"].get<double>(), 51.854, 1e-3);
  ASSERT_EQ(p["harmonics"].size(), 3u);
  EXPECT_EQ(p["harmonics"][2]["n"], 5);
  for (const char* key : {"hz", "df", "linear", "phase_lead_deg", "harmonics"})
    EXPECT_TRUE(p.contains(key));
  std::ofstream(dir / "bad.yaml") << "A: [[0]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\ngamma: 0\nlabel: x\n";
  const CommandResult bad = Crest("df " + (dir / "bad.yaml").string() + " --eval-hz 1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.out.find("unknown key label"), std::string::npos) << bad.out;
  fs::remove_all(dir);
}

TEST(CrestBode, WritesSvgAndPng) {
  const fs::path dir = TempDir("bode");
  ASSERT_EQ(
      Crest("bode " + kPaper + " --out " + (dir / "b.svg").string() + " --p 1,0.5,0").exit_code, 0);
  ASSERT_EQ(Crest("bode " + kPaper + " --out " + (dir / "b.png").string()).exit_code, 0);
  EXPECT_GT(fs::file_size(dir / "b.svg"), 1000u);
  EXPECT_GT(fs::file_size(dir / "b.png"), 1000u);
  EXPECT_EQ(Crest("bode " + kPaper + " --out " + (dir / "b.pdf").string()).exit_code, 2);
  fs::remove_all(dir);
}

}  // namespace

namespace {

// The paper's config with its text edited (from -> to, each once).
std::string PaperEdited(const std::string& name,
                        const std::vector<std::pair<std::string, std::string>>& edits) {
  std::ifstream in(kPaper);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [from, to] : edits) {
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  const fs::path file = TempDir(name) / "design.yaml";
  std::ofstream(file) << text;
  return file.string();
}

// The design report says when the phase margin misses the spec, and why: the paper's Table I asks
// 55 deg and has 43.97 with its 250 us delay, which takes w_cg * 250 us = 9.00 deg at 100 Hz and
// which eq. (alpha) leaves out; with the delay designed for, the 4-cell Oustaloup approximation's
// ripple is what is left (52.34 deg); with 12 cells as well the margin is within half a degree and
// nothing is said.
// C0 from the linear gain on a reset design: the describing function's gain at w_cg moves the
// crossover, and the warning says by how much the reset part adds there. The shift is the one that
// gain gives on the loop's slope: 0.35 dB at about -23 dB/decade is 3.5 % (103.12 Hz).
TEST(CrestDesign, WarnsWhenTheCrossoverMissesTheSpecAndSaysWhy) {
  const auto j = nlohmann::json::parse(
      Crest("design " +
            PaperEdited("crossover", {{"c0_gain: describing_function", "c0_gain: linear"}}) +
            " --json")
          .out);
  const double fc = j["open_loop_continuous"]["crossover_hz"].get<double>();
  EXPECT_NEAR(fc, 103.12, 0.005);
  std::string warning;
  for (const auto& w : j["warnings"])
    if (w.get<std::string>().rfind("the crossover", 0) == 0) warning = w;
  EXPECT_NE(warning.find("the crossover is at 103.12 Hz, the spec asks 100 Hz: C0 makes the "
                         "linear loop's gain 1 there (design.c0_gain: linear), and the reset "
                         "part's describing function adds 0.35 dB"),
            std::string::npos)
      << j["warnings"].dump();
  // And the paper's own C0 (describing_function) crosses where it is asked: no such warning.
  const auto paper = nlohmann::json::parse(Crest("design " + kPaper + " --json").out);
  for (const auto& w : paper["warnings"])
    EXPECT_EQ(w.get<std::string>().find("crossover is at"), std::string::npos) << w;
}

TEST(CrestDesign, WarnsWhenThePhaseMarginMissesTheSpecAndSaysWhy) {
  const fs::path out = TempDir("pm-warning") / "out";
  const CommandResult paper = Crest("design " + kPaper + " --out " + out.string());
  ASSERT_EQ(paper.exit_code, 0) << paper.out;
  EXPECT_NE(paper.out.find("warning             the phase margin is 43.97 deg, the spec asks 55 "
                           "deg: the plant's 250 us delay takes 9.00 deg at the crossover"),
            std::string::npos)
      << paper.out;
  std::ifstream md(out / "report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("**Warning:** the phase margin is 43.97 deg, the spec asks 55 deg"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("| phase margin asked | 55.00 deg |"), std::string::npos) << report;

  const auto with_delay = nlohmann::json::parse(
      Crest("design " +
            PaperEdited("pm-delay",
                        {{"include_delay_in_design: false", "include_delay_in_design: true"}}) +
            " --json")
          .out);
  // The continuous warning (the Oustaloup ripple), then the loop as run's (the hold).
  ASSERT_EQ(with_delay["warnings"].size(), 2u) << with_delay["warnings"];
  const std::string w = with_delay["warnings"][0];
  EXPECT_EQ(w.find("delay"), std::string::npos) << w;
  EXPECT_NE(w.find("the 4-cell Oustaloup approximation"), std::string::npos) << w;
  EXPECT_EQ(with_delay["warnings"][1].get<std::string>().rfind("as it runs at 20000 Hz", 0), 0u)
      << with_delay["warnings"][1];
  EXPECT_NEAR(with_delay["open_loop_continuous"]["phase_margin_deg"].get<double>(), 52.34, 0.005);

  const auto fine = nlohmann::json::parse(
      Crest("design " +
            PaperEdited("pm-fine",
                        {{"include_delay_in_design: false", "include_delay_in_design: true"},
                         {"oustaloup_cells: 4", "oustaloup_cells: 12"}}) +
            " --json")
          .out);
  // Continuous, the spec is met; as run at 20 kHz the hold takes w_c T / 2 = 0.90 deg at 100 Hz,
  // and that is the one warning.
  ASSERT_EQ(fine["warnings"].size(), 1u) << fine["warnings"];
  EXPECT_NE(fine["warnings"][0].get<std::string>().find("the zero-order hold takes 0.90 deg there"),
            std::string::npos)
      << fine["warnings"][0];
  EXPECT_NEAR(fine["open_loop_continuous"]["phase_margin_deg"].get<double>(), 55.0, 0.5);
  EXPECT_NEAR(fine["open_loop"]["phase_margin_deg"].get<double>(),
              fine["open_loop_continuous"]["phase_margin_deg"].get<double>() - 0.90, 0.3);
  EXPECT_NEAR(fine["loop_as_run"]["at_crossover_deg"]["hold"].get<double>(), 0.90, 0.01);
  EXPECT_EQ(fine["spec"]["phase_margin_deg"], 55.0);
}

}  // namespace

namespace {

// crest simulate of a design config runs the loop with no reference: it says so, and what its
// rms r - y is then; a deployment with a reference says nothing of the kind.
TEST(CrestSimulate, SaysWhenThereIsNoReference) {
  const CommandResult design = Crest("simulate " + kPaper + " --duration-s 0.05");
  ASSERT_EQ(design.exit_code, 0) << design.out;
  EXPECT_NE(design.out.find("no reference (the controller's reference.kind is none): r = 0"),
            std::string::npos)
      << design.out;
  EXPECT_FALSE(nlohmann::json::parse(
      Crest("simulate " + kPaper + " --duration-s 0.05 --json").out)["reference"]);
  const CommandResult deployed =
      Crest("simulate " + std::string(CREST_SOURCE_DIR) + "/deploy/local.yaml --duration-s 0.05");
  ASSERT_EQ(deployed.exit_code, 0) << deployed.out;
  EXPECT_EQ(deployed.out.find("no reference"), std::string::npos) << deployed.out;
}

}  // namespace

namespace {

// The example element files: the Clegg integrator's describing function is its closed form,
// (1 + j 4/pi) / (j w), and Table I's lag element leads by what crest design reports at 100 Hz.
TEST(CrestDf, TheExampleElementFilesGiveTheirClosedFormAndTheDesignsLead) {
  const std::string dir = std::string(CREST_SOURCE_DIR) + "/deploy/elements/";
  const auto clegg =
      nlohmann::json::parse(Crest("df " + dir + "clegg.yaml --eval-hz 1,10 --json").out);
  for (const auto& p : clegg["points"]) {
    const double w = 2.0 * M_PI * p["hz"].get<double>();
    EXPECT_NEAR(p["df"][0].get<double>(), 4.0 / M_PI / w, 1e-12 / w);
    EXPECT_NEAR(p["df"][1].get<double>(), -1.0 / w, 1e-12 / w);
  }
  const auto lag =
      nlohmann::json::parse(Crest("df " + dir + "table1_lag.yaml --eval-hz 100 --json").out);
  const auto design = nlohmann::json::parse(Crest("design " + kPaper + " --json").out);
  EXPECT_NEAR(lag["points"][0]["phase_lead_deg"].get<double>(),
              design["phase_lead_deg"].get<double>(), 1e-3);
}

// The issue's stage (2.5 kg, 8 Hz, damping 0.02, 150 us delay, crossover 150 Hz) at 4 kHz with one
// sample of latency budget: the design prints what the hold and the budget take (6.76 and 13.52 deg
// at the crossover), and its loop identified in process (the emulator's 10 nm encoder and 16-bit
// DAC) has the phase margin the design predicts for the loop as run, within 0.5 deg (34.70 against
// 34.74 deg; before the loop of a design config ran without its budget and measured 47.76). The
// continuous margin, which the old summary printed, is 6.8 deg off.
TEST(CrestDesign, TheLoopAsRunIsTheOneIdentifiedWithItsHoldAndBudget) {
  const fs::path dir = TempDir("as-run");
  const fs::path config = dir / "stage.yaml";
  std::ofstream(config)
      << "plant: { numerator: [1.0], denominator: [2.5, 2.5132741, 6316.5467], delay_s: 1.5e-4 }\n"
         "design: { phase_margin_deg: 45, crossover_hz: 150, lead_corner_hz: 10, lag_corner_hz: "
         "1500,\n          integrator_corner_hz: 15, lowpass_corner_hz: 1800, "
         "include_delay_in_design: true }\n"
         "reset: { strategy: lag, gamma: 0.5, p: 1 }\nsample_rate_hz: 4000\n"
         "latency_budget_samples: 1\n";
  const CommandResult d = Crest("design " + config.string() + " --json");
  ASSERT_EQ(d.exit_code, 0) << d.out;
  const auto j = nlohmann::json::parse(d.out);
  const double as_run = j["open_loop"]["phase_margin_deg"].get<double>();
  const double continuous = j["open_loop_continuous"]["phase_margin_deg"].get<double>();
  EXPECT_NEAR(j["loop_as_run"]["at_crossover_deg"]["hold"].get<double>(), 6.76, 0.01);
  EXPECT_NEAR(j["loop_as_run"]["at_crossover_deg"]["latency_budget"].get<double>(), 13.52, 0.01);
  EXPECT_NEAR(j["analysis_band_hz"]["to"].get<double>(), 2000.0, 1e-3);
  bool warned = false;
  for (const auto& w : j["warnings"])
    warned |=
        w.get<std::string>().find("the latency budget of 1 sample 13.52 deg") != std::string::npos;
  EXPECT_TRUE(warned) << j["warnings"];

  const CommandResult id =
      Crest("identify " + config.string() + " --f-min-hz 100 --f-max-hz 250 --points 48 --out " +
            (dir / "id").string() + " --json");
  ASSERT_EQ(id.exit_code, 0) << id.out;
  const auto m = nlohmann::json::parse(id.out);
  const double measured = m["phase_margin_deg"].get<double>();
  EXPECT_NEAR(m["predicted"]["phase_margin_deg"].get<double>(), as_run, 1e-6);
  EXPECT_EQ(m["predicted"]["form"], "loop as run, linear (exact)");
  EXPECT_NEAR(measured, as_run, 0.5);
  EXPECT_GT(continuous - measured, 5.0);

  // Certified by the frequency-domain test (the delay exactly): its verification is that test's
  // verdict, not the zeros of an LMI that was never solved (before: "passed": false, csdp -1).
  const auto& c = j["certificate"];
  EXPECT_TRUE(c["certified"].get<bool>()) << c;
  EXPECT_TRUE(c["verification"]["passed"].get<bool>()) << c;
  EXPECT_TRUE(c["csdp"].is_null()) << c;
  EXPECT_NE(c["verification"]["by"].get<std::string>().find("no LMI solution was made"),
            std::string::npos);
  const CommandResult s = Crest("stability " + config.string());
  EXPECT_EQ(s.exit_code, 0) << s.out;
  EXPECT_EQ(s.out.find("margin t*"), std::string::npos) << s.out;
}

}  // namespace
