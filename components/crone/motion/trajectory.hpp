#pragma once
// Fourth-order (snap-limited) point-to-point motion, after Lambrechts, Boerlage and Steinbuch,
// "Trajectory planning and feedforward design for electromechanical motion systems" (2005), the
// paper's reference for its tracking experiment.
//
// A move of distance h is built from constant-snap segments: snap +-s for t_s, constant jerk for
// t_j, constant acceleration for t_a, constant velocity for t_v, in the 15-segment pattern
//   + 0 - 0 - 0 +   0   - 0 + 0 + 0 -      (snap sign; t_s t_j t_s t_a t_s t_j t_s  t_v  ...)
// so that jerk, acceleration, velocity and position are continuous and the profile is symmetric.
// The times are chosen as Lambrechts does, one after the other: t_s as long as every bound allows
// with t_j = t_a = t_v = 0, then t_j with t_a = t_v = 0, then t_a, then t_v from the distance left.
// Times are continuous (not rounded to samples); every bound holds exactly and the move ends at h.

#include <array>
#include <vector>

namespace crest::crone {

struct MotionLimits {
  double velocity = 0.0;      // m/s
  double acceleration = 0.0;  // m/s^2
  double jerk = 0.0;          // m/s^3
  double snap = 0.0;          // m/s^4
};

// The switching times of one move.
struct MoveTimes {
  double t_s = 0.0, t_j = 0.0, t_a = 0.0, t_v = 0.0;
  double duration() const { return 8.0 * t_s + 4.0 * t_j + 2.0 * t_a + t_v; }
};

// Throws InvalidSpec naming the limit that is not positive and finite, or h <= 0.
MoveTimes PlanMove(double distance_m, const MotionLimits& limits);

struct MotionState {
  double position = 0.0, velocity = 0.0, acceleration = 0.0, jerk = 0.0, snap = 0.0;
};

// A sequence of moves back to back, evaluated exactly (piecewise polynomials of degree 4).
class Trajectory {
 public:
  Trajectory() = default;
  // A triangular scan: from 0 to +amplitude and back to 0, `cycles` times, each move planned with
  // limits (a dwell of dwell_s between moves).
  static Trajectory TriangularScan(double amplitude_m, int cycles, const MotionLimits& limits,
                                   double dwell_s = 0.0);
  // One more move of distance_m (its sign gives the direction) from where the last one ended,
  // then at rest for dwell_after_s.
  void AddMove(double distance_m, const MotionLimits& limits, double dwell_after_s = 0.0);

  MotionState At(double t_s) const;
  double duration() const {
    return segments_.empty() ? 0.0 : segments_.back().t0 + segments_.back().dt;
  }
  const std::vector<MoveTimes>& moves() const { return moves_; }

 private:
  struct Segment {
    double t0 = 0.0, dt = 0.0, snap = 0.0;
    MotionState start;  // at t0
  };
  MotionState End() const;
  std::vector<Segment> segments_;
  std::vector<MoveTimes> moves_;
};

}  // namespace crest::crone
