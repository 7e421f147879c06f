// Stepped-sine estimation (crone/identification/estimators) on records whose answer is known in
// closed form: y = -T n on the fundamental plus a chosen third harmonic, so T, S = 1 - T, L = T / S
// and the harmonic ratio are exact; and the plan file's errors name the file and the key.
#include "studies/identification.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>

#include "common/errors.hpp"
#include "support/run_command.hpp"

namespace crest::studies {

using namespace components;
using namespace crone;

namespace {

using crone::Complex;
constexpr double kPi = std::numbers::pi;

// n = a sin(theta), y = |T| a sin(theta + arg T + pi) + h3 |T| a sin(3 theta + 0.3), theta = 2 pi k
// / period.
std::vector<LoopSample> Record(uint64_t first, size_t samples, int64_t period, double a, Complex t,
                               double h3) {
  std::vector<LoopSample> r(samples);
  for (size_t i = 0; i < samples; ++i) {
    const uint64_t k = first + i;
    const double theta = 2.0 * kPi * static_cast<double>(k % static_cast<uint64_t>(period)) /
                         static_cast<double>(period);
    r[i].k = k;
    r[i].n = a * std::sin(theta);
    r[i].y = std::abs(t) * a * std::sin(theta + std::arg(t) + kPi) +
             h3 * std::abs(t) * a * std::sin(3.0 * theta + 0.3);
  }
  return r;
}

TEST(SteppedSine, RecoversTSLAndTheHarmonicExactly) {
  const Complex t = std::polar(0.5, crone::DegToRad(-60.0));
  // Two measurements of a 500 Hz line (period 40): 6 and 10 whole periods.
  const auto record = Record(1000, 4000, 40, 1e-7, t, 0.1);
  const std::vector<PlanLine> lines{{500.0, 40, 1200, 240}, {500.0, 40, 2000, 400}};
  const auto points = EstimateSteppedSine(record, lines);
  ASSERT_EQ(points.size(), 2u);
  for (const auto& p : points) {
    EXPECT_NEAR(std::abs(p.T - t), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(p.S - (1.0 - t)), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(p.L - t / (1.0 - t)), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(p.n), 1e-7, 1e-19);
    EXPECT_NEAR(p.y_harmonics[0], 0.1, 1e-12);
    EXPECT_NEAR(p.y_harmonics[1], 0.0, 1e-12);
    EXPECT_NEAR(p.y_harmonics[2], 0.0, 1e-12);
  }
}

TEST(SteppedSine, HarmonicsAtOrAboveNyquistAreNotEstimated) {
  // Period 10: the 5th harmonic sits at Nyquist and the 7th beyond; only the 3rd has a bin.
  const auto record = Record(0, 200, 10, 1.0, Complex(0.2, 0.1), 0.25);
  const auto points = EstimateSteppedSine(record, {{2000.0, 10, 50, 100}});
  ASSERT_EQ(points.size(), 1u);
  EXPECT_NEAR(points[0].y_harmonics[0], 0.25, 1e-12);
  EXPECT_EQ(points[0].y_harmonics[1], 0.0);
  EXPECT_EQ(points[0].y_harmonics[2], 0.0);
}

TEST(SteppedSine, LinesOutsideTheRecordAreLeftOutAndGapsAreErrors) {
  const auto record = Record(100, 400, 40, 1.0, Complex(0.5, 0.0), 0.0);
  // Starts before the record, ends after it: neither is measured.
  EXPECT_TRUE(EstimateSteppedSine(record, {{500.0, 40, 60, 80}, {500.0, 40, 420, 120}}).empty());
  auto gapped = record;
  gapped.erase(gapped.begin() + 150);
  try {
    EstimateSteppedSine(gapped, {{500.0, 40, 200, 80}});
    FAIL() << "a record with a gap was accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("gap at sample"), std::string::npos) << e.what();
  }
}

// The quality figures of a line against closed forms: y = 0.5 a sin(theta) + 0.15 (0.5 a)
// sin(2 theta) + white noise of sigma, u = 3 a sin(theta); 32 periods of 200 samples. The 2f
// distortion is 0.15 (-16.5 dB); a noise bin's expected power is 4 sigma^2 / N in the sine
// convention, so SNR = |Y|^2 N / (4 sigma^2) (the mean of 16 bins: within 1.5 dB); the counts are
// the fundamentals over the steps. AssessLine names each threshold missed.
TEST(LineQuality, FiguresMatchTheirClosedFormsAndEveryMissIsNamed) {
  const int64_t period = 200;
  const size_t samples = 32 * period;
  const double a = 1e-6, sigma = 2e-8;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<LoopSample> r(samples);
  for (size_t i = 0; i < samples; ++i) {
    const double theta = 2.0 * kPi * static_cast<double>(i % period) / period;
    r[i].k = i;
    r[i].n = a * std::sin(theta);
    r[i].y = 0.5 * a * std::sin(theta) + 0.15 * 0.5 * a * std::sin(2.0 * theta) + noise(rng);
    r[i].u = 3.0 * a * std::sin(theta);
  }
  const PlanLine line{100.0, period, 0, samples, 1, false};
  const auto points = crone::EstimateSteppedSine(r, {line});
  ASSERT_EQ(points.size(), 1u);
  const SteppedSinePoint& p = points[0];
  EXPECT_NEAR(p.distortion[0], 0.15, 0.01);
  EXPECT_LT(p.distortion[1], 0.01);
  const double snr = 10.0 * std::log10(std::norm(0.5 * a) * samples / (4.0 * sigma * sigma));
  EXPECT_NEAR(p.snr_db, snr, 1.5);
  EXPECT_NEAR(std::abs(p.u), 3.0 * a, 1e-15);

  // Steps that make y 5 counts and the drive 0.3: the drive and the distortion are named, the
  // counts of y are not; the SNR (about 42 dB) passes.
  const crone::LineQuality q = crone::AssessLine(p, 0.1 * a, 10.0 * a);
  EXPECT_NEAR(q.y_counts, 5.0, 0.01);
  EXPECT_NEAR(q.u_steps, 0.3, 1e-9);
  EXPECT_FALSE(q.good());
  EXPECT_EQ(q.reason,
            "the drive spans 0.30 DAC steps (at least 3); distortion at 2f -16.5 dB (at most -20)");
  // No DAC quantisation, a lenient distortion limit: good.
  crone::LineQualityLimits lenient;
  lenient.max_distortion_db = -10.0;
  EXPECT_TRUE(crone::AssessLine(p, 0.1 * a, 0.0, lenient).good());
  // Noise that swamps it: named by its SNR.
  lenient.min_snr_db = snr + 10.0;
  EXPECT_NE(crone::AssessLine(p, 0.1 * a, 0.0, lenient).reason.find("signal-to-noise"),
            std::string::npos);
}

// The plant from the stage's record: y = |P| |U| sin(theta + arg U + arg P) against the applied
// drive U sin(theta + arg U) gives P exactly, whatever the controller's u (here nonsense: the
// stage record is what counts); a window beyond the stage record is NaN, and a line outside the
// loop record is left out as EstimateSteppedSine leaves it out.
TEST(PlantFromStage, IsTheOutputOverTheAppliedDriveOnEachLine) {
  const int64_t period = 80;
  const Complex plant = std::polar(2.5e-4, -2.2);
  std::vector<LoopSample> r(4000);
  std::vector<double> applied(4000);
  for (size_t i = 0; i < r.size(); ++i) {
    const double theta = 2.0 * kPi * static_cast<double>(i % period) / period;
    r[i].k = i;
    applied[i] = 0.7 * std::sin(theta + 0.4);
    r[i].y = std::abs(plant) * 0.7 * std::sin(theta + 0.4 + std::arg(plant));
    r[i].u = 123.0 * std::cos(3.0 * theta);
  }
  const std::vector<PlanLine> lines = {{250.0, period, 800, 1600, 1, false},
                                       {250.0, period, 2400, 1600, 1, false},
                                       {250.0, period, 3600, 1600, 1, false}};
  applied.resize(3000);  // the second line's window ends at 4000: beyond the stage record
  const std::vector<Complex> p = crone::EstimatePlantFromStage(r, applied, lines);
  ASSERT_EQ(p.size(), 2u);  // the third is beyond the loop record
  EXPECT_LT(std::abs(p[0] / plant - 1.0), 1e-12);
  EXPECT_TRUE(std::isnan(p[1].real()));
}

TEST(ReadPlan, ReadsTheLinesAndNamesFileAndKeyOnErrors) {
  const std::string dir = test::TempDir("read_plan");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  };
  const auto good =
      ReadPlan(write("good.json", R"({"lines": [{"frequency_hz": 100, "period_samples": 200,
      "measure_start_k": 800, "measure_samples": 1200}]})"));
  ASSERT_EQ(good.size(), 1u);
  EXPECT_EQ(good[0].frequency_hz, 100.0);
  EXPECT_EQ(good[0].period_samples, 200);
  EXPECT_EQ(good[0].measure_start_k, 800u);
  EXPECT_EQ(good[0].measure_samples, 1200u);

  auto expect_error = [&](const std::string& file, const std::string& fragment) {
    try {
      ReadPlan(file);
      ADD_FAILURE() << file << " was accepted";
    } catch (const InvalidSpec& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file), std::string::npos) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  };
  expect_error(dir + "/missing.json", "does not exist");
  expect_error(write("broken.json", "{\"lines\": ["), "not valid JSON");
  expect_error(write("deep.json", std::string(100, '[')), "nested more than 64 deep");
  expect_error(write("nolines.json", "{}"), "lines: missing");
  expect_error(
      write("nokey.json",
            R"({"lines": [{"frequency_hz": 100, "measure_start_k": 0, "measure_samples": 10}]})"),
      "lines[0].period_samples");
  expect_error(write("partial.json", R"({"lines": [{"frequency_hz": 100, "period_samples": 200,
      "measure_start_k": 0, "measure_samples": 300}]})"),
               "whole periods");
}

}  // namespace
}  // namespace crest::studies
