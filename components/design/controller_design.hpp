#pragma once
// From a design config to a certified controller file, and the certificate of a live update: the
// design and certification steps every front end shares (crest design, the reset controller's
// start-up design and its live updates, crest simulate and the studies). The maths is crone's;
// the formats are io's; this joins them.

#include <optional>
#include <string>
#include <vector>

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

// The loop as deployed: the plant's delay plus D = latency_budget_samples sample periods (the
// command computed from sample k drives the stage at k + D), in a model and in measured data
// alike. What DesignController designs and certifies on; apply it to a config as loaded, once.
io::DesignConfig LoopAsDeployed(io::DesignConfig config);

// What a design from a deployed config (LoopAsDeployed) is certified on: its Sigma_nr and the
// plant model or measurement, with the config's delay treatment. Empty without a plant.
std::optional<io::CertificationBasis> BasisOf(const io::DesignConfig& deployed,
                                              const crone::Zpk& nonreset);
// The certificate of a reset part on a basis: crone::CertifyLoop on a model, the frequency-domain
// test on a measurement (its delay is in the data, so the treatment must be exact). Throws
// InvalidSpec.
crone::StabilityCertificate CertifyOnBasis(const crone::ResetSystem& reset_part,
                                           const io::CertificationBasis& basis,
                                           const crone::CertifyOptions& options = {});

// The certificate of a design made from `config` (as loaded; the loop as deployed is made here):
// on its plant model (crone::CertifyDesign: the
// LMI, or the frequency-domain test with the delay exactly), or, for a measured plant, the
// frequency-domain test on the data (the delay is in them, so stability.delay must be exact;
// crone::LoopResponse::FromData says what is assumed outside the data). Throws InvalidSpec.
crone::StabilityCertificate CertifyConfigured(const io::DesignConfig& config,
                                              const crone::CroneResetDesign& design,
                                              const crone::CertifyOptions& options = {});

// The certificate of the same loop with new reset fractions (a live update). Throws InvalidSpec
// when the file has no certification basis or the fractions are out of range.
crone::StabilityCertificate CertifyWithFractions(const io::ControllerFile& file, double gamma,
                                                 double p,
                                                 const crone::CertifyOptions& options = {});

// A controller file's certificate checked against the coefficients it actually carries, never
// believed: the discrete sections must be the Tustin discretisation of the certification basis's
// Sigma_nr at the file's rate and prewarp, the reset element's matrices those of its base with its
// gamma and p, and the certificate is solved again on that loop (the basis's plant, delay and
// treatment; the LMI and its independent checks: about 0.1 s for the paper's controller, at load,
// off the real-time path). The file's own "certified" counts for nothing.
struct CertificateCheck {
  bool verified = false;
  // Why not, naming what differs ("" when verified): no claim, no basis, a coefficient that is not
  // the basis's, or a loop the re-solved certificate does not cover.
  std::string refusal;
  std::optional<crone::StabilityCertificate> certificate;  // the one solved here, when it was
  double seconds = 0.0;                                    // what the check cost
};
CertificateCheck VerifyCertificate(const io::ControllerFile& file);

// How a certificate treated a loop delay of delay_s, in words for summaries and reports: "the
// plant's 250 us delay exactly", "... ignored (the paper's choice)", "... replaced by its pade:2
// approximant"; "no delay" when delay_s is 0.
std::string DelayTreatmentInWords(const crone::DelayTreatment& delay, double delay_s);

// What a design config's certificate covers (config as loaded), as every certificate states it
// ("scope"): the
// delay treatment, the loop's delay, the plant ("model" or "none"), the sample rate, the latency
// budget and the same in words.
nlohmann::json CertificateScopeJson(const io::DesignConfig& config);

// Which reset fractions of a design config can be certified: for each gamma, the smallest p whose
// design (the config's strategy, gamma and p replaced) is certified with `delay`. p is scanned from
// 1 down in steps of `step` while certified and the edge is then bisected to step/16; `gap` says
// whether a smaller p on the scan was certified again (the range is then not one interval, and
// p_min is where the first refusal from above was found).
struct CertifiableEdge {
  double gamma = 0.0;
  std::optional<double> p_min;  // empty when even p = 1 - step is refused
  bool gap = false;
};
std::vector<CertifiableEdge> CertifiableRange(const io::DesignConfig& config,
                                              const std::vector<double>& gammas,
                                              crone::DelayTreatment delay, double step = 0.05);

}  // namespace crest::design
