#include "crone/core/frequency_data.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "crone/core/zpk.hpp"

namespace crest::crone {
namespace {

TEST(FrequencyData, InterpolatesAndUnwrapsASampledModel) {
  const Zpk model = Zpk::FromPolynomials({0.5474}, {0.5718, 0.95, 146.3}, 2.5e-4);
  std::vector<double> w;
  std::vector<Complex> v;
  for (int i = 0; i <= 2000; ++i) {
    w.push_back(1.0 * std::pow(1e5, i / 2000.0));
    v.push_back(model.Evaluate(w.back()));
  }
  const FrequencyData data(w, v);
  // Linear interpolation in log(omega) errs by about (d ln w)^2/8 times the curvature: 2e-4 away
  // from the resonance, (0.0058^2/8)/zeta^2 = 1.7e-3 at its peak (zeta = 0.05).
  for (double x : {3.0, 628.3, 5000.0, 60000.0}) {
    EXPECT_NEAR(data.PhaseRad(x), model.PhaseRad(x), 2e-4) << x;
    EXPECT_NEAR(data.Magnitude(x) / model.Magnitude(x), 1.0, 2e-4) << x;
  }
  EXPECT_NEAR(data.PhaseRad(16.0), model.PhaseRad(16.0), 2e-3);
  EXPECT_NEAR(data.Magnitude(16.0) / model.Magnitude(16.0), 1.0, 2e-3);
  EXPECT_THROW(data.Evaluate(0.5), InvalidSpec);
}

TEST(FrequencyData, RejectsBadGrids) {
  EXPECT_THROW(FrequencyData({1.0, 1.0}, {Complex(1, 0), Complex(1, 0)}), InvalidSpec);
  EXPECT_THROW(FrequencyData({1.0, 2.0}, {Complex(1, 0), Complex(NAN, 0)}), InvalidSpec);
  EXPECT_THROW(FrequencyData({1.0}, {Complex(1, 0)}), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
