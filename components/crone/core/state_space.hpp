#pragma once
// Single-input single-output state-space models  x' = A x + B u,  y = C x + D u.

#include <Eigen/Dense>

#include "crone/core/sections.hpp"

namespace crest::crone {

struct StateSpace {
  Eigen::MatrixXd A;  // n x n
  Eigen::MatrixXd B;  // n x 1
  Eigen::MatrixXd C;  // 1 x n
  Eigen::MatrixXd D;  // 1 x 1

  int order() const { return static_cast<int>(A.rows()); }

  // C (j omega I - A)^-1 B + D.
  Complex Evaluate(double omega_rad_s) const;

  // Throws InvalidSpec naming `what` when the dimensions do not fit a SISO model or an entry is
  // not finite.
  void Validate(const char* what) const;
};

// A static gain (no states).
StateSpace StaticGain(double gain);

// Realises a cascade as the series connection of its sections, each in a scaled controllable form
// (companion form with the position state scaled by the natural frequency, so that A stays near the
// section's time scale). The cascade gain is applied at the input.
StateSpace Realize(const Cascade& cascade);

// first, then second: u -> first -> second -> y.
StateSpace Series(const StateSpace& first, const StateSpace& second);

}  // namespace crest::crone
