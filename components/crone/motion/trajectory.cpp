#include "crone/motion/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/errors.hpp"
#include "common/format.hpp"

namespace crest::crone {
namespace {

void RequirePositive(double v, const std::string& name) {
  if (!(v > 0.0) || !std::isfinite(v))
    throw InvalidSpec("trajectory: " + name + " = " + FormatNumber(v) +
                      " must be positive and finite");
}

// The state after dt of constant snap from s0.
MotionState Propagate(const MotionState& s0, double snap, double dt) {
  MotionState s;
  s.snap = snap;
  s.jerk = s0.jerk + snap * dt;
  s.acceleration = s0.acceleration + s0.jerk * dt + snap * dt * dt / 2.0;
  s.velocity =
      s0.velocity + s0.acceleration * dt + s0.jerk * dt * dt / 2.0 + snap * dt * dt * dt / 6.0;
  s.position = s0.position + s0.velocity * dt + s0.acceleration * dt * dt / 2.0 +
               s0.jerk * dt * dt * dt / 6.0 + snap * dt * dt * dt * dt / 24.0;
  return s;
}

}  // namespace

MoveTimes PlanMove(double h, const MotionLimits& l) {
  RequirePositive(h, "distance");
  RequirePositive(l.velocity, "velocity limit");
  RequirePositive(l.acceleration, "acceleration limit");
  RequirePositive(l.jerk, "jerk limit");
  RequirePositive(l.snap, "snap limit");
  const double s = l.snap;
  MoveTimes t;
  // 1. Snap time, with no constant-jerk, -acceleration or -velocity phase.
  t.t_s = std::min({std::pow(h / (8.0 * s), 0.25), std::cbrt(l.velocity / (2.0 * s)),
                    std::sqrt(l.acceleration / s), l.jerk / s});
  const double ts = t.t_s;
  // 2. Constant jerk: the acceleration bound, the velocity bound (a quadratic) and the distance
  //    (2 s ts (ts + tj) (2 ts + tj)^2 = h, increasing in tj: bisection).
  const double by_acceleration = l.acceleration / (s * ts) - ts;
  const double by_velocity = 0.5 * (-3.0 * ts + std::sqrt(ts * ts + 4.0 * l.velocity / (s * ts)));
  auto distance_j = [&](double tj) {
    return 2.0 * s * ts * (ts + tj) * (2.0 * ts + tj) * (2.0 * ts + tj);
  };
  double lo = 0.0, hi = std::max(0.0, std::min(by_acceleration, by_velocity));
  if (distance_j(0.0) >= h * (1.0 - 1e-12)) {
    hi = 0.0;  // the distance already fixed t_s: no constant-jerk phase
  } else if (distance_j(hi) > h) {
    for (int i = 0; i < 200 && hi - lo > 1e-15 * std::max(1.0, hi); ++i) {
      const double mid = 0.5 * (lo + hi);
      (distance_j(mid) > h ? hi : lo) = mid;
    }
  }
  t.t_j = std::max(0.0, hi);
  // 3. Constant acceleration: the velocity bound, and the distance (a quadratic).
  const double ap = s * ts * (ts + t.t_j);
  const double b = 2.0 * ts + t.t_j;
  t.t_a = std::max(
      0.0, std::min(l.velocity / ap - b, 0.5 * (-3.0 * b + std::sqrt(b * b + 4.0 * h / ap))));
  // 4. Constant velocity for the distance left.
  const double vp = ap * (b + t.t_a);
  t.t_v = std::max(0.0, h / vp - (2.0 * b + t.t_a));
  return t;
}

void Trajectory::AddMove(double distance_m, const MotionLimits& limits, double dwell_after_s) {
  const double sign = distance_m < 0.0 ? -1.0 : 1.0;
  const MoveTimes t = PlanMove(std::abs(distance_m), limits);
  moves_.push_back(t);
  const double s = sign * limits.snap;
  const std::array<std::pair<double, double>, 15> pattern{{{s, t.t_s},
                                                           {0, t.t_j},
                                                           {-s, t.t_s},
                                                           {0, t.t_a},
                                                           {-s, t.t_s},
                                                           {0, t.t_j},
                                                           {s, t.t_s},
                                                           {0, t.t_v},
                                                           {-s, t.t_s},
                                                           {0, t.t_j},
                                                           {s, t.t_s},
                                                           {0, t.t_a},
                                                           {s, t.t_s},
                                                           {0, t.t_j},
                                                           {-s, t.t_s}}};
  MotionState state = End();
  double t0 = duration();
  for (const auto& [snap, dt] : pattern) {
    if (!(dt > 0.0)) continue;
    segments_.push_back({t0, dt, snap, state});
    state = Propagate(state, snap, dt);
    t0 += dt;
  }
  // Rounding leaves the end a hair off rest: the next move starts from exact rest at the target.
  if (dwell_after_s > 0.0) {
    MotionState rest;
    rest.position = state.position;
    segments_.push_back({t0, dwell_after_s, 0.0, rest});
  }
}

Trajectory Trajectory::TriangularScan(double amplitude_m, int cycles, const MotionLimits& limits,
                                      double dwell_s) {
  if (cycles < 1)
    throw InvalidSpec("trajectory: cycles = " + std::to_string(cycles) + " must be at least 1");
  Trajectory tr;
  for (int c = 0; c < cycles; ++c) {
    tr.AddMove(amplitude_m, limits, dwell_s);
    tr.AddMove(-amplitude_m, limits, dwell_s);
  }
  return tr;
}

MotionState Trajectory::End() const {
  if (segments_.empty()) return {};
  const Segment& last = segments_.back();
  MotionState s = Propagate(last.start, last.snap, last.dt);
  s.snap = 0.0;
  return s;
}

MotionState Trajectory::At(double t) const {
  if (segments_.empty() || t <= 0.0)
    return segments_.empty() ? MotionState{} : segments_.front().start;
  if (t >= duration()) return End();
  // The last segment starting at or before t.
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                                   [](double v, const Segment& s) { return v < s.t0; });
  const Segment& seg = *(it - 1);
  return Propagate(seg.start, seg.snap, t - seg.t0);
}

}  // namespace crest::crone
