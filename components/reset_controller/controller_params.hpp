#pragma once
// The reset controller's parameters (components/reset_controller/README.md documents each key),
// loaded strictly from YAML; the controller itself comes from a controller file or is designed at
// start-up from a design config.

#include <filesystem>
#include <string>

#include "common/limits.hpp"
#include "io/controller_file.hpp"
#include "io/strict_yaml.hpp"

namespace crest::components {

enum class ReferenceKind { kNone, kConstant, kStep, kSine, kScan };
struct ReferenceParams {
  ReferenceKind kind = ReferenceKind::kNone;
  double position_m = 0.0;    // constant
  double amplitude_m = 0.0;   // step, sine
  double at_s = 0.0;          // step time
  double frequency_hz = 0.0;  // sine
  double duration_s = 0.0;    // step, sine: the reference returns to 0 after this long (0: never)
  // scan: a fourth-order triangular scan 0 -> amplitude_m -> 0, `cycles` times
  // (crone/motion/trajectory.hpp)
  int cycles = 1;
  double velocity_m_s = 0.0, acceleration_m_s2 = 0.0, jerk_m_s3 = 0.0, snap_m_s4 = 0.0;
  double dwell_s = 0.0;
};

// Second-order feedforward of the reference (Lambrechts et al. 2005): for a plant
// gain / (mass s^2 + damping s + stiffness) with an input delay, u_ff = (mass a + damping v +
// stiffness x) / gain of the scan at t + advance_s + T/2 (the delay, and half a sample for the
// hold).
struct FeedforwardParams {
  bool enabled = false;
  double mass = 0.0, damping = 0.0, stiffness = 0.0, gain = 1.0;
  double advance_s = 0.0;
};

struct ControllerParams {
  io::ControllerFile controller;  // from controller.file, or designed from controller.design
  std::string controller_source;  // the file it came from, for messages
  // A controller file's certificate was checked against its coefficients at load
  // (design::VerifyCertificate; a refusal is its certificate's reason): what it cost, s.
  double certificate_verified_s = 0.0;
  ReferenceParams reference;
  FeedforwardParams feedforward;
  bool feedback = true;  // false: u is the feedforward alone (commissioning, tests)
  bool excitation_from_identifier = false;  // wait for an excitation plan before the run starts
  int loop_signals_block = 100;
  bool allow_uncertified = false;
  // The supervisor: a measured |y| beyond this travel trips it (no command computed from it or
  // after it), as a non-finite command does. (0, 1] m.
  double travel_m = kMaxTravelM;
};

// The reference and feedforward maps of a controller parameter file, read from an open map (the
// study configs of crest experiment embed them). The caller finishes the map.
ReferenceParams ReadReference(io::StrictMap& reference, double sample_rate_hz,
                              const std::string& default_kind = "none");
FeedforwardParams ReadFeedforward(io::StrictMap& feedforward, const io::ControllerFile& controller);

// A live reference update: the reference map as YAML text ("{kind: constant, position_m: 2e-6}"),
// read as the parameter file's is, and refused when it would take the stage beyond the
// supervisor's travel. Throws InvalidSpec naming source and the key.
ReferenceParams ReferenceFromText(const std::string& text, const std::string& source,
                                  double sample_rate_hz, double travel_m);
// The drive the loop as run would need to follow reference r, by its linear base loop in the steady
// state (issue 35, item 1): |C S| near 0 Hz (0.01 Hz, or a measured plant's lowest line) times the
// level of a constant, a step or a scan (a scan's quasi-static part: its accelerations need more),
// |C S| at a sine's frequency times its amplitude; C the controller's sections as run without
// resets, S = 1 / (1 + C P) with the file's certification plant (crone::SampledLoop). NaN when the
// file carries no plant or the loop is not predicted there (beyond a measured plant's data, at or
// above Nyquist): then only the travel bounds a reference.
double SteadyDriveOf(const ReferenceParams& r, const io::ControllerFile& file);
// Throws InvalidSpec (source, the key and both numbers) when SteadyDriveOf(r, file) exceeds
// drive_limit, the actuator's limit (none when it is 0: no actuator): a reference the stage would
// follow saturated (finding 12 of issue 35: a constant of 69 mm held the drive at its limit for
// 2000 ticks).
void CheckReferenceDrive(const ReferenceParams& r, const io::ControllerFile& file,
                         double drive_limit, const std::string& source);

// The reference as a one-line YAML map that ReferenceFromText reads back exactly.
std::string ReferenceText(const ReferenceParams& reference);

// Throws InvalidSpec "file:line: key ..." for a bad, missing or unknown key. sample_rate_hz is the
// deployment's.
// latency_budget_samples: the deployment's D; a controller file must have been designed for it,
// a design at start-up is made for it.
ControllerParams LoadControllerParams(const std::filesystem::path& file, double sample_rate_hz,
                                      int latency_budget_samples = 0);

}  // namespace crest::components
