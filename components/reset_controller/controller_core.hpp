#pragma once
// The reset controller's I/O-free core: reference, excitation, error and the CRONE reset
// controller, with live updates decided and applied at a sample boundary. Step is noexcept and
// allocation-free after construction.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "crone/identification/excitation.hpp"
#include "crone/motion/trajectory.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "crone/sim/loop_sample.hpp"
#include "reset_controller/controller_params.hpp"

namespace crest::components {

using crone::Excitation;
using crone::LoopSample;
using crone::MotionState;
using crone::Trajectory;

// r_k from the controller's reference parameters.
class Reference {
 public:
  Reference(const ReferenceParams& params, double sample_rate_hz);
  double At(uint64_t k) const noexcept;
  // The scan's state at time t (zero for the other kinds): for the feedforward.
  MotionState ScanAt(double t_s) const noexcept;

 private:
  ReferenceParams p_;
  double fs_;
  Trajectory scan_;  // kScan
  // A sine whose period is a whole number of samples (up to Excitation::kMaxTablePeriod) comes from
  // one period tabulated at construction, amplitude * sin(2 pi m / period): libm's sin was 5 % of
  // the loop.
  std::vector<double> sine_;
};

// The controller's computation: reference, excitation, error and the CRONE reset controller, with
// live updates (a controller or a reference) applied at a sample boundary, one pending at a time.
class ControllerCore {
 public:
  ControllerCore(const ControllerParams& params, double sample_rate_hz);

  LoopSample Step(uint64_t k, double y) noexcept;

  // A new excitation plan, prepared off the real-time path and taken up by the next Step (the plan
  // says from which sample it excites). Throws InvalidSpec for a plan that cannot be synthesised;
  // returns false, changing nothing, while the previous plan has not been taken up yet.
  bool SetExcitation(const messages::ExcitationPlan& plan);

  // Live update, prepared off the real-time path: the controller to switch to at sample apply_k
  // (or at the first sample after it is ready). It must have this one's structure, so that every
  // state carries over. Returns false (and changes nothing) while another update is pending.
  bool Schedule(const crone::DiscreteController& next, uint64_t apply_k);
  // Live update of the reference, the same way: r_k is the new reference's from the sample it is
  // applied at (its times count from the run's start, as the parameter file's do).
  bool ScheduleReference(const ReferenceParams& next, uint64_t apply_k);
  // The sample at which the last scheduled update took effect, once it has; each is reported once.
  std::optional<uint64_t> TakeApplied() noexcept;

  const crone::DiscreteController& current() const { return current_data_; }
  // The reference in use, as its parameters (updated by TakeApplied).
  const ReferenceParams& reference() const { return reference_data_; }

 private:
  enum Slot : int { kEmpty, kPending, kApplied };
  // Hands the prepared update to Step, for sample apply_k (the slot was empty).
  void Claim(uint64_t apply_k);
  std::unique_ptr<Reference> reference_, next_reference_;
  ReferenceParams reference_data_, next_reference_data_;
  bool pending_controller_ = false, pending_reference_ = false;  // what the pending slot holds
  FeedforwardParams feedforward_;
  bool feedback_ = true;
  double sample_rate_hz_ = 0.0, sample_time_s_ = 0.0;
  std::unique_ptr<Excitation> excitation_, next_excitation_;
  std::atomic<bool> excitation_pending_{false};
  std::unique_ptr<crone::DiscreteResetController> active_, next_;
  crone::DiscreteController current_data_, next_data_;
  std::atomic<int> slot_{kEmpty};
  uint64_t apply_k_ = 0, applied_k_ = 0;
};

// The controller's answer to an update: the same decision in the component and in crest simulate.
struct UpdateDecision {
  bool accepted = false;
  std::string reason;              // why refused
  crone::DiscreteController next;  // the controller to switch to, when accepted
  bool uncertified = false;        // accepted only because uncertified controllers are allowed
};
UpdateDecision DecideFractionsUpdate(const io::ControllerFile& file,
                                     const crone::DiscreteController& current, double gamma,
                                     double p, bool allow_uncertified);
// A whole controller file sent live (ConfigKind::kControllerFile), checked exactly as crest launch
// checks one at start, never believed on its label: its certificate solved again on its
// certification basis (design::VerifyCertificate), and that basis the running controller's loop
// (the same plant and delay, the same rate and latency budget), which the launch checked against
// the deployment. document: the file's JSON text; source names it in the reasons.
UpdateDecision DecideFileUpdate(const io::ControllerFile& running, const std::string& document,
                                const std::string& source, bool allow_uncertified);

}  // namespace crest::components
