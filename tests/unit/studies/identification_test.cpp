// Stepped-sine estimation (crone/identification/estimators) on records whose answer is known in
// closed form: y = -T n on the fundamental plus a chosen third harmonic, so T, S = 1 - T, L = T / S
// and the harmonic ratio are exact; and the plan file's errors name the file and the key.
#include "studies/identification.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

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
  expect_error(dir + "/missing.json", "cannot be read");
  expect_error(write("broken.json", "{\"lines\": ["), "not JSON");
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
