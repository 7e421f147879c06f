#include "io/controller_file.hpp"

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/limits.hpp"
#include "io/certificate_json.hpp"
#include "io/json_util.hpp"
#include "io/strict_yaml.hpp"

namespace crest::io {

nlohmann::json ControllerToJson(const ControllerFile& file) {
  const crone::DiscreteController& c = file.controller;
  nlohmann::json sections = nlohmann::json::array();
  for (const auto& s : c.nonreset.sections) {
    sections.push_back({{"b", {s.b0, s.b1, s.b2}}, {"a", {1.0, s.a1, s.a2}}});
  }
  nlohmann::json j;
  j["format"] = "crest-controller";
  j["version"] = 1;
  j["sample_rate_hz"] = c.sample_rate_hz;
  j["discretization"] = {
      {"method", "tustin"},
      {"prewarp_hz", c.prewarp_hz ? nlohmann::json(*c.prewarp_hz) : nlohmann::json()}};
  j["nonreset"] = {{"gain", c.nonreset.gain}, {"sections", sections}};
  j["reset"] = {{"strategy", std::string(crone::ToString(c.strategy))},
                {"gamma", c.gamma},
                {"p", c.p},
                {"base",
                 {{"A", MatrixToJson(c.reset_base.A)},
                  {"B", MatrixToJson(c.reset_base.B)},
                  {"C", MatrixToJson(c.reset_base.C)},
                  {"D", MatrixToJson(c.reset_base.D)}}},
                {"Ad", MatrixToJson(c.reset.Ad)},
                {"Bd", MatrixToJson(c.reset.Bd)},
                {"C", MatrixToJson(c.reset.C)},
                {"D", MatrixToJson(c.reset.D)},
                {"reset_matrix", MatrixToJson(c.reset.reset_matrix)}};
  // For other tools (scipy.signal.sosfilt, MATLAB's sosfilt): the linear controller, p = 1. Read
  // back by nothing: the sections above are what crest runs.
  nlohmann::json sos = nlohmann::json::array();
  for (const auto& row : crone::LinearSections(c)) sos.push_back(row);
  j["linear_sos"] = {{"layout", "[b0, b1, b2, 1, a1, a2] per row, in z^-1, from rest"},
                     {"covers", "the reset element without its resets, then the nonreset part"},
                     {"sos", sos.empty() ? nlohmann::json() : sos}};
  j["design"] = file.design;
  j["certificate"] = file.certificate;
  if (file.basis) {
    const crone::Plant& p = file.basis->plant;
    nlohmann::json& b = j["certification_basis"];
    b = {{"nonreset", ZpkToJson(file.basis->nonreset)}, {"delay", file.basis->delay.ToString()}};
    if (p.model()) {
      b["plant"] = ZpkToJson(*p.model());
      b["plant"]["delay_s"] = p.delay_s();
    } else {
      b["measured_plant"] = FrequencyDataToJson(*p.data());
      b["measured_plant"]["file"] = file.basis->measured_in;
      b["measured_plant"]["delay_s"] = p.delay_s();
    }
  } else {
    j["certification_basis"] = nullptr;
  }
  j["designed_for"] = {{"latency_budget_samples", file.latency_budget_samples},
                       {"total_delay_s", file.basis ? nlohmann::json(file.basis->plant.delay_s())
                                                    : nlohmann::json()}};
  return j;
}

namespace {

// designed_for.latency_budget_samples (0 when the file has no designed_for).
int LatencyBudgetOf(const nlohmann::json& j, const std::string& source) {
  if (!j.contains("designed_for")) return 0;
  const auto& d = j["designed_for"];
  const auto& budget =
      d.is_object() ? d.value("latency_budget_samples", nlohmann::json()) : nlohmann::json();
  if (!budget.is_number_integer() || budget.get<int64_t>() < 0 ||
      budget.get<int64_t>() > kMaxLatencyBudgetSamples)
    throw InvalidSpec(source + ": designed_for.latency_budget_samples " + budget.dump() +
                      " must be an integer in 0.." + std::to_string(kMaxLatencyBudgetSamples));
  return budget.get<int>();
}

}  // namespace

ControllerFile ControllerFromJson(const nlohmann::json& j, const std::string& source) {
  auto fail = [&](const std::string& what) -> void { throw InvalidSpec(source + ": " + what); };
  if (!j.is_object() || j.value("format", "") != "crest-controller") {
    fail("not a crest controller file (format must be \"crest-controller\")");
  }
  if (j.value("version", 0) != 1)
    fail("version " + j.value("version", nlohmann::json()).dump() +
         " is not supported (expected 1)");
  ControllerFile file;
  crone::DiscreteController& c = file.controller;
  c.sample_rate_hz = JsonNumber(j, "sample_rate_hz", source);
  if (c.sample_rate_hz <= 0.0) fail("sample_rate_hz must be positive");
  c.nonreset.sample_time_s = 1.0 / c.sample_rate_hz;
  if (j.contains("discretization") && j["discretization"].contains("prewarp_hz") &&
      !j["discretization"]["prewarp_hz"].is_null()) {
    c.prewarp_hz = JsonNumber(j["discretization"], "prewarp_hz", source + ": discretization");
  }
  if (!j.contains("nonreset")) fail("missing key nonreset");
  const auto& nr = j["nonreset"];
  c.nonreset.gain = JsonNumber(nr, "gain", source + ": nonreset");
  if (!nr.contains("sections") || !nr["sections"].is_array())
    fail("nonreset.sections must be a list");
  for (size_t i = 0; i < nr["sections"].size(); ++i) {
    const auto& s = nr["sections"][i];
    const std::string where = "nonreset.sections[" + std::to_string(i) + "]";
    const Eigen::MatrixXd b = MatrixFromJson(
        nlohmann::json::array({s.value("b", nlohmann::json())}), source + ": " + where + ".b");
    const Eigen::MatrixXd a = MatrixFromJson(
        nlohmann::json::array({s.value("a", nlohmann::json())}), source + ": " + where + ".a");
    if (b.cols() != 3 || a.cols() != 3 || a(0, 0) != 1.0) {
      fail(where + " must have b = [b0, b1, b2] and a = [1, a1, a2]");
    }
    c.nonreset.sections.push_back({b(0, 0), b(0, 1), b(0, 2), a(0, 1), a(0, 2)});
  }
  if (!j.contains("reset")) fail("missing key reset");
  const auto& r = j["reset"];
  const auto strategy = crone::ParseResetStrategy(r.value("strategy", ""));
  if (!strategy)
    fail("reset.strategy " + r.value("strategy", nlohmann::json()).dump() +
         " is not integrator, fof, lag or none");
  c.strategy = *strategy;
  c.gamma = JsonNumber(r, "gamma", source + ": reset");
  c.p = JsonNumber(r, "p", source + ": reset");
  try {
    crone::ValidateResetFractions(c.gamma, c.p, "reset.");
  } catch (const InvalidSpec& e) {
    fail(e.what());
  }
  auto matrix = [&](const nlohmann::json& parent, const char* key, const std::string& where) {
    if (!parent.contains(key)) fail("missing key " + where + key);
    return MatrixFromJson(parent[key], source + ": " + where + key);
  };
  if (!r.contains("base")) fail("missing key reset.base");
  c.reset_base = {matrix(r["base"], "A", "reset.base."), matrix(r["base"], "B", "reset.base."),
                  matrix(r["base"], "C", "reset.base."), matrix(r["base"], "D", "reset.base.")};
  c.reset = {matrix(r, "Ad", "reset."), matrix(r, "Bd", "reset."), matrix(r, "C", "reset."),
             matrix(r, "D", "reset."), matrix(r, "reset_matrix", "reset.")};
  // A zero-state system reads back as 0x0 matrices ([] has no column count): restore the shapes.
  auto fix_empty = [](Eigen::MatrixXd& a, Eigen::MatrixXd& b, Eigen::MatrixXd& cc) {
    if (a.size() == 0) {
      a.resize(0, 0);
      b.resize(0, 1);
      cc.resize(1, 0);
    }
  };
  fix_empty(c.reset_base.A, c.reset_base.B, c.reset_base.C);
  fix_empty(c.reset.Ad, c.reset.Bd, c.reset.C);
  if (c.reset.order() == 0) c.reset.reset_matrix.resize(0, 0);
  try {
    c.reset_base.Validate("reset.base");
    crone::StateSpace discrete{c.reset.Ad, c.reset.Bd, c.reset.C, c.reset.D};
    discrete.Validate("reset (Ad, Bd, C, D)");
    if (c.reset.reset_matrix.rows() != c.reset.order() ||
        c.reset.reset_matrix.cols() != c.reset.order()) {
      throw InvalidSpec("reset.reset_matrix must be " + std::to_string(c.reset.order()) + "x" +
                        std::to_string(c.reset.order()));
    }
    if (c.reset.order() > crone::kMaxResetStates) {
      throw InvalidSpec("reset has " + std::to_string(c.reset.order()) + " states; at most " +
                        std::to_string(crone::kMaxResetStates) + " are supported");
    }
  } catch (const InvalidSpec& e) {
    fail(e.what());
  }
  file.design = j.value("design", nlohmann::json::object());
  file.certificate = j.value("certificate", nlohmann::json());
  if (j.contains("certification_basis") && !j["certification_basis"].is_null()) {
    const auto& b = j["certification_basis"];
    try {
      if (b.contains("plant") == b.contains("measured_plant"))
        throw InvalidSpec(
            "certification_basis needs plant (a model) or measured_plant, one of them");
      CertificationBasis basis{
          ZpkFromJson(b.value("nonreset", nlohmann::json()), "certification_basis.nonreset"),
          {},
          crone::DelayTreatment::Parse(b.value("delay", "ignore")),
          {}};
      if (b.contains("plant")) {
        basis.plant = crone::Plant::FromModel(ZpkFromJson(b["plant"], "certification_basis.plant"));
      } else {
        const std::string where = "certification_basis.measured_plant";
        const nlohmann::json& m = b["measured_plant"];
        const double delay_s = JsonNumber(m, "delay_s", where);
        if (delay_s < 0.0)
          throw InvalidSpec(where + ".delay_s = " + FormatNumber(delay_s) + " must be >= 0");
        if (!basis.delay.exact)
          throw InvalidSpec("certification_basis.delay = " + basis.delay.ToString() +
                            ": a measured plant is certified with its delay as measured (exact)");
        basis.plant = crone::Plant::FromData(FrequencyDataFromJson(m, where), delay_s);
        if (m.contains("file") && m["file"].is_string()) basis.measured_in = m["file"];
      }
      file.basis = std::move(basis);
    } catch (const InvalidSpec& e) {
      fail(e.what());
    }
  }
  file.latency_budget_samples = LatencyBudgetOf(j, source);
  return file;
}

void SaveControllerFile(const std::filesystem::path& path, const ControllerFile& file) {
  WriteFileAtomically(path, ControllerToJson(file).dump(2) + "\n");
}

ControllerFile LoadControllerFile(const std::filesystem::path& path) {
  return ControllerFromJson(ParseJson(ReadTextFile(path), path.string()), path.string());
}

bool IsCertified(const ControllerFile& file) {
  return file.certificate.is_object() && file.certificate.value("certified", false);
}

std::string UncertifiedReason(const ControllerFile& file) {
  const nlohmann::json& c = file.certificate;
  return c.is_object() && c.contains("reason") && c["reason"].is_string()
             ? c["reason"].get<std::string>()
             : std::string("no certificate");
}

}  // namespace crest::io
