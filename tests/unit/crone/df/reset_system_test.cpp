#include "crone/df/reset_system.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

TEST(ConvexReset, BuildsSigmaStarR) {
  const StateSpace base{Eigen::MatrixXd{{-2.0}}, Eigen::MatrixXd{{3.0}}, Eigen::MatrixXd{{5.0}},
                        Eigen::MatrixXd{{0.1}}};
  const ResetSystem r = ConvexReset(base, 0.25, 0.6);
  EXPECT_EQ(r.base.A, (Eigen::MatrixXd{{-2.0, 0.0}, {0.0, -2.0}}));
  EXPECT_EQ(r.base.B, (Eigen::MatrixXd{{3.0}, {3.0}}));
  EXPECT_NEAR((r.base.C - Eigen::MatrixXd{{0.4 * 5.0, 0.6 * 5.0}}).norm(), 0.0, 1e-15);
  EXPECT_EQ(r.base.D, (Eigen::MatrixXd{{0.1}}));
  EXPECT_EQ(r.reset_matrix, (Eigen::MatrixXd{{0.25, 0.0}, {0.0, 1.0}}));
  // Its linear response is the base's: the two copies sum to one base.
  for (double w : {0.5, 5.0})
    EXPECT_NEAR(std::abs(r.base.Evaluate(w) - base.Evaluate(w)), 0.0, 1e-14);
}

TEST(ConvexReset, RejectsFractionsOutsideTheUnitInterval) {
  const StateSpace base{Eigen::MatrixXd{{0.0}}, Eigen::MatrixXd{{1.0}}, Eigen::MatrixXd{{1.0}},
                        Eigen::MatrixXd{{0.0}}};
  EXPECT_THROW(ConvexReset(base, -0.2, 0.5), InvalidSpec);
  EXPECT_THROW(ConvexReset(base, 0.2, 1.5), InvalidSpec);
  EXPECT_THROW(ConvexReset(base, NAN, 0.5), InvalidSpec);
  try {
    ConvexReset(base, 1.2, 0.5);
  } catch (const InvalidSpec& e) {
    EXPECT_STREQ(e.what(), "gamma = 1.2 outside [0, 1]");
  }
}

}  // namespace
}  // namespace crest::crone
