#pragma once
// The discretised CRONE reset controller: what a controller file holds, and the allocation-free
// object that runs it sample by sample.
//
//   e_k -> Sigma*_r (discrete reset element) -> u_r,k -> Sigma_nr (biquad cascade) -> u_k
//
// Sigma_nr is discretised with Tustin per section (optional prewarp). Sigma*_r is integrated with
// the trapezoidal rule on its own state,
//   x_k = Ad x_(k-1) + Bd (e_(k-1) + e_k),  Ad = (I - A/c)^-1 (I + A/c),  Bd = (I - A/c)^-1 B / c
// (c the Tustin constant), whose transfer function is exactly the Tustin one while x_k stays the
// continuous state, so that the reset map A_rho acts on the state it is defined for. The element
// resets at sample k when e_k and e_(k-1) differ in sign or e_k = 0: x_k <- A_rho x_k, before the
// output u_r,k = C x_k + D e_k is computed.

#include <array>
#include <optional>
#include <vector>

#include "crone/core/sections.hpp"
#include "crone/design/crone1.hpp"

namespace crest::crone {

// The largest reset-element order the real-time objects hold without allocating (Sigma*_r of a
// one-state base has two states).
inline constexpr int kMaxResetStates = 8;

struct DiscreteReset {
  Eigen::MatrixXd Ad, Bd, C, D, reset_matrix;
  int order() const { return static_cast<int>(Ad.rows()); }
};

// Throws InvalidSpec when the system is invalid or has more than kMaxResetStates states.
DiscreteReset DiscretizeReset(const ResetSystem& system, double sample_time_s,
                              std::optional<double> prewarp_rad_s = std::nullopt);

struct DiscreteController {
  double sample_rate_hz = 0.0;
  std::optional<double> prewarp_hz;
  DiscreteCascade nonreset;
  DiscreteReset reset;
  // Where the reset part came from, so that gamma and p can be changed live.
  ResetStrategy strategy = ResetStrategy::kNone;
  StateSpace reset_base;
  double gamma = 0.0;
  double p = 1.0;

  double sample_time_s() const { return 1.0 / sample_rate_hz; }
  // Whether it resets at all: a reset element with p < 1 and gamma < 1 (else it is the linear
  // system LinearResponse gives, exactly).
  bool Resets() const {
    return strategy != ResetStrategy::kNone && reset_base.order() > 0 && p < 1.0 && gamma < 1.0;
  }
};

// Throws InvalidSpec when the sample rate is not positive, a corner frequency of the design is at
// or above Nyquist, or the prewarp frequency is not below Nyquist.
DiscreteController Discretize(const CroneResetDesign& design, double sample_rate_hz,
                              std::optional<double> prewarp_hz = std::nullopt);

// The controller's response at z = exp(j omega T) as a linear system, the reset element without its
// resets: Sigma_nr(z) (C (I - Ad z^-1)^-1 Bd (1 + z^-1) + D). Exactly the controller for p = 1 (or
// strategy none); for a reset controller, the base its describing function departs from.
Complex LinearResponse(const DiscreteController& controller, double omega_rad_s);

// The same linear system as second-order sections in scipy.signal's layout, one row
// [b0, b1, b2, 1, a1, a2] per section, in z^-1: the reset element (without its resets) first, then
// Sigma_nr's sections, its gain folded into the first of them. scipy.signal.sosfilt(sos, e) from
// rest gives u sample for sample for p = 1 (or strategy none). Empty when the reset element has
// more than two states (no single section holds it).
std::vector<std::array<double, 6>> LinearSections(const DiscreteController& controller);

// The same controller with a new reset fraction and linear share (a live update): only the reset
// element's output and reset matrices change, so its states carry over unchanged.
DiscreteController WithResetFractions(const DiscreteController& controller, double gamma, double p);

// Runs a DiscreteReset. Configure allocates nothing either: the matrices are fixed-capacity
// arrays, and Step loops over the actual order (a handful of states: plain loops beat a dynamic
// matrix-vector product several times over).
class DiscreteResetElement {
 public:
  using Vector = std::array<double, kMaxResetStates>;

  DiscreteResetElement() = default;
  explicit DiscreteResetElement(const DiscreteReset& reset) { Configure(reset); }

  // Sets the matrices and clears the state. Throws InvalidSpec for more than kMaxResetStates
  // states.
  void Configure(const DiscreteReset& reset);
  // Replaces the matrices of a same-order element, keeping the state (a bumpless update).
  // Returns false, changing nothing, when the order differs.
  bool UpdateMatrices(const DiscreteReset& reset) noexcept;
  void ClearState() noexcept;

  double Step(double e) noexcept;
  bool reset_fired() const { return reset_fired_; }
  const Vector& state() const { return x_[cur_]; }
  int order() const { return n_; }
  // Takes over another same-order element's state and last error (a bumpless switch).
  void CopyStateFrom(const DiscreteResetElement& other) noexcept;

 private:
  template <int N>  // N = 0: any order
  double StepOrder(double e) noexcept;

  int n_ = 0;
  std::array<double, kMaxResetStates * kMaxResetStates> ad_{}, reset_matrix_{};  // row-major
  Vector bd_{}, c_{};
  Vector c_reset_{};  // c_ A_rho: the output row when the reset fires
  // Ping-pong state buffers: x_[cur_] is x_k; Step writes the other one and flips cur_ (copying a
  // freshly written array back costs a store-forwarding stall per sample).
  std::array<Vector, 2> x_{};
  int cur_ = 0;
  double d_ = 0.0;
  double e_prev_ = 0.0;
  bool reset_fired_ = false;
};

// Runs a DiscreteCascade in direct form II transposed.
class BiquadCascade {
 public:
  BiquadCascade() = default;
  explicit BiquadCascade(const DiscreteCascade& cascade) { Configure(cascade); }

  void Configure(const DiscreteCascade& cascade);  // allocates
  void ClearState() noexcept;
  double Step(double x) noexcept;
  // Same number of sections: the states of one can carry over to the other.
  bool SameStructure(const BiquadCascade& other) const noexcept {
    return stages_.size() == other.stages_.size();
  }
  void CopyStateFrom(const BiquadCascade& other) noexcept;

  const DiscreteCascade& cascade() const { return cascade_; }

 private:
  // Coefficients and states side by side: one cache line per section on the real-time path.
  struct Stage {
    double b0, b1, b2, a1, a2;
    double w1 = 0.0, w2 = 0.0;
    bool second_order = true;
  };
  DiscreteCascade cascade_;
  double gain_ = 1.0;
  std::vector<Stage> stages_;
};

// The whole controller. Configure allocates; Step does not.
class DiscreteResetController {
 public:
  DiscreteResetController() = default;
  explicit DiscreteResetController(const DiscreteController& controller) { Configure(controller); }

  void Configure(const DiscreteController& controller);
  void ClearState() noexcept;
  // Applies a new gamma/p (same strategy and base) at this sample boundary, keeping every state.
  bool UpdateReset(const DiscreteReset& reset) noexcept { return reset_.UpdateMatrices(reset); }

  // u_k for the error e_k.
  double Step(double e) noexcept;
  bool reset_fired() const { return reset_.reset_fired(); }

  // A controller of the same structure (sections and reset order) can take over this one's states,
  // which makes switching between them bumpless in the states.
  bool SameStructure(const DiscreteResetController& other) const noexcept {
    return reset_.order() == other.reset_.order() && nonreset_.SameStructure(other.nonreset_);
  }
  void CopyStateFrom(const DiscreteResetController& other) noexcept {
    reset_.CopyStateFrom(other.reset_);
    nonreset_.CopyStateFrom(other.nonreset_);
  }

 private:
  DiscreteResetElement reset_;
  BiquadCascade nonreset_;
};

}  // namespace crest::crone
