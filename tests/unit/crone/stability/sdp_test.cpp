#include "crone/stability/sdp.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

TEST(SolveLmi, SmallestYMakingAMatrixPositive) {
  // minimise y subject to [[y, 1], [1, y]] >= 0: y* = 1.
  LmiBlock b{Eigen::MatrixXd{{0.0, 1.0}, {1.0, 0.0}}, {Eigen::MatrixXd::Identity(2, 2)}};
  const SdpSolution s = SolveLmi({b}, Eigen::VectorXd::Ones(1));
  EXPECT_EQ(s.csdp_code, 0) << s.csdp_status;
  EXPECT_NEAR(s.y(0), 1.0, 1e-7);
}

TEST(SolveLmi, TwoBlocksAndTwoVariables) {
  // minimise y1 + y2 subject to y1 >= 2 (1x1 block) and [[y2, 3], [3, y1]] >= 0: y2 = 9/y1, so
  // y1 + 9/y1 is smallest at y1 = 3 (>= 2): optimum 6.
  LmiBlock b1{Eigen::MatrixXd{{-2.0}}, {Eigen::MatrixXd{{1.0}}, Eigen::MatrixXd{{0.0}}}};
  LmiBlock b2{Eigen::MatrixXd{{0.0, 3.0}, {3.0, 0.0}},
              {Eigen::MatrixXd{{0.0, 0.0}, {0.0, 1.0}}, Eigen::MatrixXd{{1.0, 0.0}, {0.0, 0.0}}}};
  const SdpSolution s = SolveLmi({b1, b2}, Eigen::VectorXd::Ones(2));
  EXPECT_EQ(s.csdp_code, 0);
  EXPECT_NEAR(s.y(0), 3.0, 1e-6);
  EXPECT_NEAR(s.y(1), 3.0, 1e-6);
}

TEST(SolveLmi, InfeasibleIsReportedNotThrown) {
  // y <= -1 and y >= 1.
  LmiBlock lo{Eigen::MatrixXd{{-1.0}}, {Eigen::MatrixXd{{1.0}}}};
  LmiBlock hi{Eigen::MatrixXd{{-1.0}}, {Eigen::MatrixXd{{-1.0}}}};
  const SdpSolution s = SolveLmi({lo, hi}, Eigen::VectorXd::Ones(1));
  EXPECT_NE(s.csdp_code, 0);
}

TEST(SolveLmi, RejectsMalformedBlocks) {
  LmiBlock bad{Eigen::MatrixXd::Zero(2, 3), {Eigen::MatrixXd::Zero(2, 3)}};
  EXPECT_THROW(SolveLmi({bad}, Eigen::VectorXd::Ones(1)), InvalidSpec);
  LmiBlock asym{Eigen::MatrixXd::Zero(2, 2), {Eigen::MatrixXd{{0.0, 1.0}, {0.0, 0.0}}}};
  EXPECT_THROW(SolveLmi({asym}, Eigen::VectorXd::Ones(1)), InvalidSpec);
  LmiBlock ok{Eigen::MatrixXd::Zero(1, 1), {Eigen::MatrixXd{{1.0}}}};
  EXPECT_THROW(SolveLmi({ok}, Eigen::VectorXd::Ones(2)), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
