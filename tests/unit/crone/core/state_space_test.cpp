#include "crone/core/state_space.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

TEST(StateSpace, RealizedCascadeHasTheSameResponse) {
  const Zpk h(2.5e3, {Complex(-30.0, 0.0), Complex(-100.0, 900.0), Complex(-100.0, -900.0)},
              {Complex(0.0, 0.0), Complex(-5.0, 0.0), Complex(-300.0, 400.0),
               Complex(-300.0, -400.0), Complex(-8000.0, 0.0)});
  const StateSpace ss = Realize(ToCascade(h));
  EXPECT_EQ(ss.order(), 5);
  for (double w : {0.1, 10.0, 500.0, 9e4}) {
    EXPECT_NEAR(std::abs(ss.Evaluate(w) / h.Evaluate(w) - 1.0), 0.0, 1e-10) << "w = " << w;
  }
  // The realisation's poles are the transfer function's poles.
  Eigen::VectorXcd eig = ss.A.eigenvalues();
  for (const Complex& p : h.poles()) {
    double nearest = 1e300;
    for (int i = 0; i < eig.size(); ++i) nearest = std::min(nearest, std::abs(eig(i) - p));
    EXPECT_LT(nearest, 1e-8 * std::max(1.0, std::abs(p)));
  }
}

TEST(StateSpace, SeriesMultipliesResponses) {
  const StateSpace a = Realize(ToCascade(Zpk(3.0, {Complex(-2.0, 0.0)}, {Complex(-7.0, 0.0)})));
  const StateSpace b = Realize(ToCascade(Zpk(11.0, {}, {Complex(-1.0, 2.0), Complex(-1.0, -2.0)})));
  const StateSpace ab = Series(a, b);
  for (double w : {0.2, 2.0, 20.0})
    EXPECT_NEAR(std::abs(ab.Evaluate(w) - a.Evaluate(w) * b.Evaluate(w)), 0.0, 1e-12);
}

TEST(StateSpace, ValidateNamesTheBadMatrix) {
  StateSpace bad{Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(3, 1),
                 Eigen::MatrixXd::Zero(1, 2), Eigen::MatrixXd::Zero(1, 1)};
  try {
    bad.Validate("plant");
    FAIL() << "no error";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("plant: B is 3x1, expected 2x1"), std::string::npos)
        << e.what();
  }
  bad.B = Eigen::MatrixXd::Zero(2, 1);
  bad.A(0, 1) = NAN;
  EXPECT_THROW(bad.Validate("plant"), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
