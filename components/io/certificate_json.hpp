#pragma once
// JSON form of a stability certificate: what `crest stability --json` prints, and what `crest
// design` stores in the report and the controller file.

#include <nlohmann/json.hpp>

#include "crone/stability/certificate.hpp"

namespace crest::io {

// Every field: certified, status, method, reason, delay, states, beta, p_rho, p_eigenvalues,
// margin, base_linear_stable, verification, frequency_domain, lmi_beta_interval, methods_agree.
nlohmann::json CertificateToJson(const crone::StabilityCertificate& certificate);

// What a controller file keeps: certified, status, method, delay, margin, reason, beta, p_rho.
nlohmann::json CertificateSummaryJson(const crone::StabilityCertificate& certificate);

}  // namespace crest::io
