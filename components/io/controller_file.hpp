#pragma once
// The controller file: a discretised CRONE reset controller as JSON, written by `crest design`
// and loaded by the reset_controller component.
//
//   { "format": "crest-controller", "version": 1, "sample_rate_hz": 20000,
//     "discretization": { "method": "tustin", "prewarp_hz": null },
//     "nonreset": { "gain": g, "sections": [ { "b": [b0, b1, b2], "a": [1, a1, a2] }, ... ] },
//     "reset": { "strategy": "lag", "gamma": 0.5, "p": 0.5,
//                "base": { "A": [[..]], "B": [[..]], "C": [[..]], "D": [[..]] },
//                "Ad": ..., "Bd": ..., "C": ..., "D": ..., "reset_matrix": ... },
//     "design": { ...what it was designed from, for people... },
//     "certificate": null or { "certified": bool, ... },
//     "certification_basis": { "nonreset": zpk, "plant": zpk with delay_s, "delay": "ignore" }
//       or, certified on a measurement, { "nonreset": zpk, "measured_plant": { "file": name,
//       "omega_rad_s": [..], "magnitude": [..], "phase_rad": [..], "delay_s": s }, "delay": "exact"
//       },
//     "designed_for": { "latency_budget_samples": D, "total_delay_s": plant delay + D / fs } }
// (designed_for absent: D = 0; total_delay_s is the basis plant's delay, null without a basis).
//
// Numbers are written with 17 significant digits, so a file read back gives the identical doubles.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "crone/core/plant.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "crone/stability/certificate.hpp"

namespace crest::io {

// What a certificate was solved on, and a live update of gamma and p is certified against: the
// loop's other parts. The plant is a model (Plant::FromModel, its delay the total designed for:
// the plant's plus the latency budget's) or a measured response (Plant::FromData: the measurement
// with the latency budget's delay applied, delay_s the total), written into the file whole so
// that the certificate can be solved again without the measurement file.
struct CertificationBasis {
  crone::Zpk nonreset;  // Sigma_nr, continuous
  crone::Plant plant;
  crone::DelayTreatment delay;
  std::string measured_in;  // the measurement's file, for people ("" for a model)
};

struct ControllerFile {
  crone::DiscreteController controller;
  nlohmann::json design = nlohmann::json::object();  // informational
  nlohmann::json certificate;                        // null until certified
  std::optional<CertificationBasis> basis;           // its plant has the total delay designed for
  int latency_budget_samples = 0;                    // D of the deployment it was designed for
};

// Whether the file carries a certificate that says certified.
bool IsCertified(const ControllerFile& file);
// Why it is not: its certificate's reason, or "no certificate".
std::string UncertifiedReason(const ControllerFile& file);

nlohmann::json ControllerToJson(const ControllerFile& file);
// Validates every field; throws InvalidSpec "<source>: <key> ..." on anything malformed.
ControllerFile ControllerFromJson(const nlohmann::json& j, const std::string& source);

void SaveControllerFile(const std::filesystem::path& path, const ControllerFile& file);
ControllerFile LoadControllerFile(const std::filesystem::path& path);

}  // namespace crest::io
