// Fourth-order trajectories (crone/motion/trajectory): switching times against hand calculations
// for the four cases (snap-, jerk-, acceleration- and velocity-limited), every bound held to 1e-9
// relative on a dense sampling of a scan, continuity up to jerk, exact end points, clear errors.
#include "crone/motion/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/errors.hpp"

namespace crest::crone {

namespace {

constexpr double kBig = 1e9;

TEST(PlanMove, SwitchingTimesMatchHandCalculations) {
  // Snap and distance only: h = 8 s t_s^4 -> t_s = 1.
  MoveTimes t = PlanMove(8.0, {kBig, kBig, kBig, 1.0});
  EXPECT_NEAR(t.t_s, 1.0, 1e-15);
  EXPECT_EQ(t.t_j, 0.0);
  EXPECT_EQ(t.t_a, 0.0);
  EXPECT_NEAR(t.t_v, 0.0, 1e-12);
  EXPECT_NEAR(t.duration(), 8.0, 1e-12);
  // Jerk-limited: t_s = j / s = 0.5, then h = 2 s t_s (t_s + t_j)(2 t_s + t_j)^2 = 6 at t_j = 1.
  t = PlanMove(6.0, {kBig, kBig, 0.5, 1.0});
  EXPECT_NEAR(t.t_s, 0.5, 1e-15);
  EXPECT_NEAR(t.t_j, 1.0, 1e-12);
  EXPECT_EQ(t.t_a, 0.0);
  // Acceleration-limited: t_s = 1, t_j = a/(s t_s) - t_s = 1 (a_p = 2), then
  // h = a_p (b + t_a)(2b + t_a) with b = 3: 80 at t_a = 2.
  t = PlanMove(80.0, {kBig, 2.0, 1.0, 1.0});
  EXPECT_NEAR(t.t_s, 1.0, 1e-15);
  EXPECT_NEAR(t.t_j, 1.0, 1e-12);
  EXPECT_NEAR(t.t_a, 2.0, 1e-12);
  EXPECT_NEAR(t.t_v, 0.0, 1e-12);
  // Velocity-limited: the same with v = 8: t_a = v/a_p - b = 1, v_p = 8, t_v = h/v_p - (2b + t_a)
  // = 3.
  t = PlanMove(80.0, {8.0, 2.0, 1.0, 1.0});
  EXPECT_NEAR(t.t_a, 1.0, 1e-12);
  EXPECT_NEAR(t.t_v, 3.0, 1e-12);
  EXPECT_NEAR(t.duration(), 8.0 + 4.0 + 2.0 + 3.0, 1e-12);
}

TEST(Trajectory, AScanHoldsEveryBoundIsContinuousToJerkAndEndsWhereItShould) {
  // A stage-like scan: 1 mm, 50 mm/s, 1 m/s^2, 100 m/s^3, 1e5 m/s^4, two cycles.
  const MotionLimits limits{0.05, 1.0, 100.0, 1e5};
  const Trajectory tr = Trajectory::TriangularScan(1e-3, 2, limits, 0.01);
  ASSERT_EQ(tr.moves().size(), 4u);
  const double end = tr.duration();
  EXPECT_NEAR(end, 4.0 * (tr.moves()[0].duration() + 0.01), 1e-12);
  const int n = 200000;
  MotionState prev = tr.At(0.0);
  double max_v = 0, max_a = 0, max_j = 0, max_s = 0, max_jump_j = 0, max_jump_a = 0;
  for (int i = 1; i <= n; ++i) {
    const MotionState s = tr.At(end * i / n);
    max_v = std::max(max_v, std::abs(s.velocity));
    max_a = std::max(max_a, std::abs(s.acceleration));
    max_j = std::max(max_j, std::abs(s.jerk));
    max_s = std::max(max_s, std::abs(s.snap));
    max_jump_j = std::max(max_jump_j, std::abs(s.jerk - prev.jerk));
    max_jump_a = std::max(max_jump_a, std::abs(s.acceleration - prev.acceleration));
    prev = s;
  }
  EXPECT_LE(max_v, limits.velocity * (1 + 1e-9));
  EXPECT_LE(max_a, limits.acceleration * (1 + 1e-9));
  EXPECT_LE(max_j, limits.jerk * (1 + 1e-9));
  EXPECT_LE(max_s, limits.snap * (1 + 1e-9));
  EXPECT_GT(max_v, 0.5 * limits.velocity);  // the bounds are actually reached, not avoided
  // Continuous: between samples dt apart the jerk moves by at most snap * dt (no jumps).
  const double dt = end / n;
  EXPECT_LE(max_jump_j, limits.snap * dt * (1 + 1e-6));
  EXPECT_LE(max_jump_a, limits.jerk * dt * (1 + 1e-6));
  // At the far end of each move and back at the start, at rest.
  const double move = tr.moves()[0].duration();
  const MotionState top = tr.At(move + 0.005);
  EXPECT_NEAR(top.position, 1e-3, 1e-15);
  EXPECT_NEAR(top.velocity, 0.0, 1e-15);
  const MotionState back = tr.At(end);
  EXPECT_NEAR(back.position, 0.0, 1e-15);
  EXPECT_NEAR(back.velocity, 0.0, 1e-15);
  EXPECT_NEAR(back.acceleration, 0.0, 1e-12);
}

TEST(Trajectory, BadLimitsAreClearErrors) {
  try {
    PlanMove(1e-3, {0.05, 1.0, 100.0, -1.0});
    FAIL() << "a negative snap limit was accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("snap limit = -1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(PlanMove(0.0, {1, 1, 1, 1}), InvalidSpec);
  EXPECT_THROW(PlanMove(1.0, {std::nan(""), 1, 1, 1}), InvalidSpec);
  EXPECT_THROW(Trajectory::TriangularScan(1e-3, 0, {1, 1, 1, 1}), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
