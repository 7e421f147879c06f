// The pieces of crest::experiments the command-line tests do not pin down on their own: the
// figures' thinning, the frequency-response figure's series against the points, the paper's tables
// and the certificate lines of a study report.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crone/design/analysis.hpp"
#include "experiments/experiment.hpp"
#include "experiments/figures.hpp"
#include "experiments/pingpong.hpp"
#include "io/design_config.hpp"
#include "support/run_command.hpp"

namespace {

using namespace crest::experiments;
using crest::crone::Complex;

TEST(Figures, EnvelopeThinsALongSeriesAndKeepsEveryPeak) {
  std::vector<double> x, y;
  for (int i = 0; i < 100000; ++i) {
    x.push_back(i * 1e-4);
    y.push_back(std::sin(i * 1e-3));
  }
  y[12345] = 7.0, y[67890] = -9.0;  // one-sample spikes
  const crest::plot::Series s = Envelope("y", x, y, 3000);
  EXPECT_LE(s.x.size(), 3100u);
  EXPECT_GE(s.x.size(), 2900u);
  EXPECT_EQ(*std::max_element(s.y.begin(), s.y.end()), 7.0);
  EXPECT_EQ(*std::min_element(s.y.begin(), s.y.end()), -9.0);
  EXPECT_TRUE(std::is_sorted(s.x.begin(), s.x.end()));  // still in time order
  // A short series passes unchanged.
  const crest::plot::Series short_series = Envelope("y", {0, 1, 2}, {3, -1, 4}, 3000);
  EXPECT_EQ(short_series.y, (std::vector<double>{3, -1, 4}));
}

TEST(Figures, FrequencyResponseShowsThePointsAndThePredictionOfSAndT) {
  crest::crone::SteppedSinePoint a{}, b{};
  a.frequency_hz = 10.0, a.S = Complex(0.5, 0.0), a.T = Complex(0.0, 1.0), a.L = Complex(2.0, 0.0);
  b.frequency_hz = 100.0, b.S = Complex(0.0, -0.1), b.T = Complex(1.0, 0.0), b.L = Complex(1, 1);
  const PredictedLoopFn l = [](double w) { return Complex(0.0, -100.0 / w); };  // an integrator
  const auto fig = FrequencyResponseFigure("t", {a, b}, l, false, 5.0, 200.0, " m", " p");
  ASSERT_EQ(fig.panels.size(), 2u);
  ASSERT_EQ(fig.panels[0].series.size(), 4u);  // S p, T p, S m, T m: one title in both panels
  EXPECT_EQ(fig.panels[0].series[0].title, "S p");
  EXPECT_EQ(fig.panels[0].series[3].title, "T m");
  EXPECT_EQ(fig.panels[1].series[2].title, "S m");
  EXPECT_NEAR(fig.panels[0].series[2].y[0], 20 * std::log10(0.5), 1e-12);
  EXPECT_NEAR(fig.panels[1].series[2].y[1], -90.0, 1e-12);  // arg S at 100 Hz
  EXPECT_NEAR(fig.panels[1].series[3].y[0], 90.0, 1e-12);   // arg T at 10 Hz
  // The prediction at its first frequency: S = 1 / (1 + L) of the integrator at 5 Hz.
  const Complex l5 = l(2 * M_PI * 5.0);
  EXPECT_NEAR(fig.panels[0].series[0].x.front(), 5.0, 1e-12);
  EXPECT_NEAR(fig.panels[0].series[0].x.back(), 200.0, 1e-9);
  EXPECT_NEAR(fig.panels[0].series[0].y.front(), Db(1.0 / (1.0 + l5)), 1e-12);
  // With L and without a prediction: the three measured responses only.
  const auto measured = FrequencyResponseFigure("t", {a, b}, {}, true, 5.0, 200.0, "", "");
  ASSERT_EQ(measured.panels[0].series.size(), 3u);
  EXPECT_EQ(measured.panels[0].series[2].title, "L");
  EXPECT_NEAR(measured.panels[0].series[2].y[1], 20 * std::log10(std::sqrt(2.0)), 1e-12);
}

// The open-loop Bode plot marks what a control engineer reads off it, each in its design's
// colour: the crossover, the phase margin (an arrow up from -180 deg) and the gain margin (an
// arrow from 0 dB), the numbers those of the design analysis; the linear reference is dashed; one
// legend lists each design once.
TEST(Figures, TheBodePlotMarksCrossoverAndMarginsAndDashesTheLinearLoop) {
  const crest::io::DesignConfig config =
      crest::io::LoadDesignConfig(CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml");
  const crest::crone::CroneResetDesign design =
      crest::crone::DesignCroneReset(config.plant, config.design, config.reset);
  const crest::crone::DesignAnalysis analysis = crest::crone::AnalyzeDesign(design, config.plant);
  const auto fig = OpenLoopBode("Table I", config.plant,
                                {{"linear CRONE", &analysis.linear_reference}, {"reset", &design}},
                                1.0, 10000.0);
  ASSERT_EQ(fig.panels.size(), 2u);
  EXPECT_TRUE(fig.panels[0].series[0].dashed);
  EXPECT_FALSE(fig.panels[0].series[1].dashed);
  EXPECT_TRUE(fig.panels[1].series[0].dashed);
  EXPECT_EQ(fig.panels[0].y_lines, std::vector<double>{0.0});
  EXPECT_EQ(fig.panels[1].y_lines, std::vector<double>{-180.0});
  const crest::crone::Margins& m = analysis.margins;
  const double fc = *m.crossover_rad_s / (2 * M_PI), pm = *m.phase_margin_rad * 180 / M_PI;
  const crest::plot::Mark* crossover = nullptr;
  const crest::plot::Mark* margin = nullptr;
  for (const auto& mark : fig.panels[0].marks)
    if (mark.of == "reset" && !mark.y_from) crossover = &mark;
  for (const auto& mark : fig.panels[1].marks)
    if (mark.of == "reset") margin = &mark;
  ASSERT_TRUE(crossover && margin);
  EXPECT_NEAR(crossover->x, fc, 1e-9 * fc);
  EXPECT_EQ(crossover->label, "f_c " + crest::FormatFixed(fc, 1) + " Hz");
  EXPECT_NEAR(margin->x, fc, 1e-9 * fc);
  EXPECT_EQ(*margin->y_from, -180.0);
  EXPECT_NEAR(*margin->y_to, -180.0 + pm, 1e-9);
  EXPECT_EQ(margin->label, "PM " + crest::FormatFixed(pm, 1) + " deg");
  if (m.gain_margin_db) {
    bool gm = false;
    for (const auto& mark : fig.panels[0].marks)
      gm |= mark.of == "reset" &&
            mark.label == "GM " + crest::FormatFixed(*m.gain_margin_db, 1) + " dB";
    EXPECT_TRUE(gm);
  }
  // Drawn: the marks' labels are there, the linear line is dashed, each design listed once.
  const std::filesystem::path out =
      std::filesystem::path(crest::test::TempDir("bode_marks")) / "bode.svg";
  crest::plot::Render(fig, out);
  std::ifstream in(out);
  const std::string svg{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  EXPECT_NE(svg.find("PM " + crest::FormatFixed(pm, 1) + " deg"), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
  auto count = [&](const std::string& text) {
    size_t n = 0;
    for (size_t at = svg.find(text); at != std::string::npos; at = svg.find(text, at + 1)) ++n;
    return n;
  };
  // A key entry is a plot group with a title; the phase panel's lines have none.
  EXPECT_EQ(count("<title>linear CRONE</title>"), 1u) << "one legend";
  EXPECT_EQ(count("<title>reset</title>"), 1u);
  EXPECT_EQ(count("<g id=\"gnuplot_plot_"), 4u) << "both designs in both panels";
}

TEST(Experiments, ThePapersTablesAtGammaOneHalfOnly) {
  EXPECT_EQ(PaperTrackingRmsNm(1.0, 0.5), 480.1);
  EXPECT_EQ(PaperTrackingRmsNm(0.0, 0.5), 331.5);
  EXPECT_EQ(PaperTrackingRmsNm(0.3, 0.5), std::nullopt);
  EXPECT_EQ(PaperTrackingRmsNm(1.0, 0.6), std::nullopt);
  EXPECT_EQ(PaperNoiseReductionDb(1000.0, 0.5), 3.44);
  EXPECT_EQ(PaperNoiseReductionDb(700.0, 0.5), 0.86);
  EXPECT_EQ(PaperNoiseReductionDb(650.0, 0.5), std::nullopt);
}

TEST(Experiments, CertificateLinesSayWhatRanWithoutACertificate) {
  StudyController c;
  c.p = 0.25, c.certified = true;
  EXPECT_EQ(CertificateLine(c, false), "");
  c.certified = false, c.why_not = "the LMI is infeasible";
  EXPECT_EQ(CertificateLine(c, false),
            "- p = 0.25 was not run: not certified (the LMI is infeasible); --allow-uncertified "
            "runs it\n");
  EXPECT_NE(CertificateLine(c, true).find("ran **without a stability certificate**"),
            std::string::npos);
  EXPECT_THROW(ControllerFor({c}, 0.5), std::logic_error);
  EXPECT_EQ(ControllerFor({c}, 0.25).p, 0.25);
}

TEST(PingPong, BadOptionsAreRefusedNamingTheOption) {
  PingPongOptions o;
  EXPECT_NO_THROW(CheckPingPong(o, PingPongPaths()));
  try {
    CheckPingPong(o, {"udp", "carrier-pigeon"});
    FAIL();
  } catch (const crest::InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("--backends: 'carrier-pigeon'"), std::string::npos);
  }
  o.samples = 99;
  EXPECT_THROW(CheckPingPong(o, {"udp"}), crest::InvalidSpec);
  o.samples = 100, o.payload = "huge";
  EXPECT_THROW(CheckPingPong(o, {"udp"}), crest::InvalidSpec);
  o.payload = "loop_signals", o.qos = "fast";
  EXPECT_THROW(CheckPingPong(o, {"udp"}), crest::InvalidSpec);
  // The echo's arguments carry every option it needs (the udp port only for udp).
  EchoOptions e{"cyclonedds", "loop_signals", 181, 0, false, "lockstep", "", "", "", ""};
  EXPECT_EQ(EchoArguments(e),
            (std::vector<std::string>{"--backend", "cyclonedds", "--payload", "loop_signals",
                                      "--domain", "181", "--qos", "lockstep", "--no-shm"}));
  e.backend = "udp", e.udp_port = 40000;
  EXPECT_EQ(EchoArguments(e).back(), "40000");
  // A secured echo is told its folder and protection; a secured path needs a folder (--secure).
  e.backend = "cyclonedds", e.security_dir = "/sec", e.protection = "sign";
  const std::vector<std::string> args = EchoArguments(e);
  EXPECT_EQ(std::vector<std::string>(args.end() - 4, args.end()),
            (std::vector<std::string>{"--security", "/sec", "--protection", "sign"}));
  o.qos = "realtime";
  EXPECT_NO_THROW(CheckPingPong(o, {"cyclonedds+sign", "fastdds+encrypt"}));
  EXPECT_THROW(CheckPingPong(o, {"cyclonedds+none"}), crest::InvalidSpec);
  EXPECT_THROW(MeasurePath(o, "cyclonedds+sign", 182), crest::InvalidSpec);
}

// ddsperf's ping output (Cyclone 0.10): the first second left out, the others weighted by count.
TEST(PingPong, DdsperfsOutputIsReadAsItPrintsIt) {
  const std::string out =
      "[1] 1.000  vm:2 size 28 mean 90us min 10us 50% 80us 90% 95us 99% 99us max 5ms cnt 100\n"
      "[1] 1.000  rss:7.6MB vcsw:32182 ivcsw:1344 ddsperf:1%+0% recvUC:17%+39%\n"
      "[1] 2.000  vm:2 size 28 mean 15us min 10us 50% 14us 90% 15us 99% 26us max 1.5ms cnt 3000\n"
      "[1] 2.000  discarded 0 rexmit 0 Trexmit 0 Tthrottle 0 Nthrottle 0\n"
      "[1] 3.000  vm:2 size 28 mean 15us min 10us 50% 18us 90% 15us 99% 30us max 900us cnt 1000\n";
  const DdsperfStats s = ParseDdsperfPing(out);
  EXPECT_EQ(s.seconds, 2);
  EXPECT_EQ(s.round_trips, 4000u);
  EXPECT_DOUBLE_EQ(s.p50_us, (14.0 * 3000 + 18.0 * 1000) / 4000);
  EXPECT_DOUBLE_EQ(s.p99_us, (26.0 * 3000 + 30.0 * 1000) / 4000);
  EXPECT_DOUBLE_EQ(s.max_us, 1500.0);  // the first second's 5 ms is warm-up
  EXPECT_EQ(ParseDdsperfPing("ddsperf: no peers\n").round_trips, 0u);
  // ddsperf already prints half the round trip: its figures are one hop as they stand. (Halving
  // them again made ddsperf look faster than a raw UDP ping-pong, 7.5 against 12.7 us here.)
  const LatencyStats hop = DdsperfOneHop(s);
  EXPECT_DOUBLE_EQ(hop.median_us, s.p50_us);
  EXPECT_DOUBLE_EQ(hop.p99_us, s.p99_us);
  EXPECT_DOUBLE_EQ(hop.max_us, 1500.0);
  EXPECT_TRUE(std::isnan(hop.p999_us));
  EXPECT_EQ(hop.lost, -1);
  EXPECT_EQ(hop.samples, 4000);
}

TEST(PingPong, TheMemoryPathMeasuresInThisProcess) {
  PingPongOptions o;
  o.samples = 200, o.warmup = 10;
  const LatencyStats s = MeasurePath(o, "memory", 0);
  EXPECT_EQ(s.lost, 0);
  EXPECT_GT(s.median_us, 0.0);
  EXPECT_LE(s.median_us, s.p99_us);
  EXPECT_LE(s.p99_us, s.p999_us);
  EXPECT_LE(s.p999_us, s.max_us);
}

}  // namespace
