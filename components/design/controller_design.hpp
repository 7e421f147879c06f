#pragma once
// From a design config to a certified controller file, and the certificate of a live update: the
// design and certification steps every front end shares (crest design, the reset controller's
// start-up design and its live updates, crest simulate and the studies). The maths is crone's;
// the formats are io's; this joins them.

#include <optional>
#include <string>

#include "crone/stability/certificate.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"

namespace crest::design {

// A design config turned into a controller: the design, its discretisation, its certificate (when
// the plant model allows one) and the certification basis, ready to save.
struct DesignedController {
  crone::CroneResetDesign design;
  io::ControllerFile file;
  std::optional<crone::StabilityCertificate> certificate;  // empty when it could not be computed
  std::string certificate_error;                           // why, then
};
// Throws InvalidSpec located in the config file for a design that cannot be made.
DesignedController DesignController(const io::DesignConfig& config,
                                    const crone::CertifyOptions& options = {});

// The certificate of the same loop with new reset fractions (a live update). Throws InvalidSpec
// when the file has no certification basis or the fractions are out of range.
crone::StabilityCertificate CertifyWithFractions(const io::ControllerFile& file, double gamma,
                                                 double p);

}  // namespace crest::design
