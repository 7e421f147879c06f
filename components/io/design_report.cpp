#include "io/design_report.hpp"

#include <cmath>
#include <optional>
#include <string>

#include "common/format.hpp"
#include "io/json_util.hpp"

namespace crest::io {

using namespace crest::crone;

namespace {

nlohmann::json OptionalJson(const std::optional<double>& v, double scale = 1.0) {
  return v ? nlohmann::json(*v * scale) : nlohmann::json();
}

// What a control engineer would want to be told about the design against its spec: a phase margin
// more than half a degree from the one asked for, a crossover more than 1 % off, and why when the
// reason is known (the plant's delay left out of eq. (alpha), as the paper does).
nlohmann::json SpecWarnings(const CroneResetDesign& design, const Plant& plant,
                            const Margins& margins) {
  nlohmann::json warnings = nlohmann::json::array();
  const Crone1Spec& spec = design.spec;
  const double wc = HzToRadS(spec.crossover_hz);
  if (!margins.phase_margin_rad) {
    warnings.push_back(
        "the open loop has no phase margin: it does not cross 0 dB in the band "
        "looked at, the spec asks " +
        FormatNumber(spec.phase_margin_deg) + " deg at " + FormatNumber(spec.crossover_hz) + " Hz");
    return warnings;
  }
  const double pm_deg = RadToDeg(*margins.phase_margin_rad);
  if (std::abs(pm_deg - spec.phase_margin_deg) > 0.5) {
    std::string w = "the phase margin is " + FormatFixed(pm_deg, 2) + " deg, the spec asks " +
                    FormatNumber(spec.phase_margin_deg) + " deg";
    std::string why;
    if (plant.delay_s() > 0.0 && !spec.include_delay_in_design) {
      why = "the plant's " + FormatNumber(plant.delay_s() * 1e6) + " us delay takes " +
            FormatFixed(RadToDeg(wc * plant.delay_s()), 2) +
            " deg at the crossover and the design leaves it out of eq. (alpha) "
            "(design.include_delay_in_design: false, as the paper does; true designs for it)";
    }
    // Eq. (alpha) is exact for the fractional order; the controller is its Oustaloup approximation.
    why += (why.empty() ? "" : "; ") + std::string("the ") + std::to_string(spec.oustaloup_cells) +
           "-cell Oustaloup approximation departs from the fractional order's phase by up to " +
           FormatFixed(RadToDeg(design.oustaloup_phase_ripple_rad), 2) +
           " deg over its band (design.oustaloup_cells: more cells, less ripple)";
    warnings.push_back(w + ": " + why);
  }
  if (margins.crossover_rad_s && std::abs(*margins.crossover_rad_s / wc - 1.0) > 0.01) {
    std::string w = "the crossover is at " + FormatFixed(RadSToHz(*margins.crossover_rad_s), 2) +
                    " Hz, the spec asks " + FormatNumber(spec.crossover_hz) + " Hz";
    // C0 from the linear gain leaves the reset part's describing-function gain in the loop.
    const double df_db = MagnitudeToDb(std::abs(design.ResetResponse(wc)) /
                                       std::abs(design.reset_base_tf.Evaluate(wc)));
    if (spec.c0_gain == C0Gain::kLinear && design.reset_spec.strategy != ResetStrategy::kNone)
      w += ": C0 makes the linear loop's gain 1 there (design.c0_gain: linear), and the reset "
           "part's describing function adds " +
           FormatFixed(df_db, 2) + " dB to it (describing_function sets C0 for the reset loop)";
    warnings.push_back(w);
  }
  return warnings;
}

// What the loop as run holds, and what its parts cost in phase at its crossover.
nlohmann::json LoopAsRunJson(const SampledDesignAnalysis& a, double plant_delay_s) {
  const double fs = a.sample_rate_hz;
  nlohmann::json j = {
      {"sample_rate_hz", fs},
      {"nyquist_hz", fs / 2.0},
      {"hold", "zero-order"},
      {"latency_budget_samples", a.latency_budget_samples},
      {"plant_delay_s", plant_delay_s},
      {"loop_delay_s", a.loop_delay_s},
      {"controller", "the discretised sections as run (Tustin per section)"},
      {"reset_form", a.resets ? "describing function of Sigma*_r over its continuous base, applied "
                                "to the sampled base (an approximation for a resetting element)"
                              : "linear (exact: no resets)"}};
  if (a.margins.crossover_rad_s) {
    const double wc = *a.margins.crossover_rad_s;
    j["at_crossover_deg"] = {{"hold", RadToDeg(wc / fs / 2.0)},
                             {"latency_budget", RadToDeg(wc * a.latency_budget_samples / fs)},
                             {"plant_delay", RadToDeg(wc * plant_delay_s)}};
  }
  return j;
}

// The loop as run losing phase margin the continuous analysis does not show: said when it is more
// than 0.5 deg below the spec and more than 0.1 deg below the continuous loop's, with what the hold
// and the latency budget cost at its crossover.
std::optional<std::string> AsRunWarning(const Crone1Spec& spec, const SampledDesignAnalysis& a,
                                        const Margins& continuous, double plant_delay_s) {
  if (!a.margins.phase_margin_rad || !a.margins.crossover_rad_s) {
    return "the loop as run (" + FormatNumber(a.sample_rate_hz) +
           " Hz, hold and latency budget included) does not cross 0 dB below Nyquist";
  }
  const double pm = RadToDeg(*a.margins.phase_margin_rad);
  const double pm_c = continuous.phase_margin_rad ? RadToDeg(*continuous.phase_margin_rad) : pm;
  if (!(pm < spec.phase_margin_deg - 0.5 && pm < pm_c - 0.1)) return std::nullopt;
  const double wc = *a.margins.crossover_rad_s, fs = a.sample_rate_hz;
  std::string w = "as it runs at " + FormatNumber(fs) + " Hz the phase margin is " +
                  FormatFixed(pm, 2) + " deg at " + FormatFixed(RadSToHz(wc), 2) + " Hz (" +
                  FormatFixed(pm_c - pm, 2) + " deg below the continuous loop's " +
                  FormatFixed(pm_c, 2) + " deg), the spec asks " +
                  FormatNumber(spec.phase_margin_deg) + " deg: the zero-order hold takes " +
                  FormatFixed(RadToDeg(wc / fs / 2.0), 2) + " deg there";
  if (a.latency_budget_samples > 0) {
    w += " and the latency budget of " + std::to_string(a.latency_budget_samples) + " sample" +
         (a.latency_budget_samples == 1 ? "" : "s") + " " +
         FormatFixed(RadToDeg(wc * a.latency_budget_samples / fs), 2) +
         " deg (design.include_delay_in_design: true designs for the budget, with the plant's " +
         FormatNumber(plant_delay_s * 1e6) + " us)";
  }
  return w;
}

}  // namespace

nlohmann::json MarginsToJson(const Margins& m) {
  nlohmann::json crossovers = nlohmann::json::array();
  for (double w : m.crossovers_rad_s) crossovers.push_back(RadSToHz(w));
  return {{"crossover_hz", OptionalJson(m.crossover_rad_s, 1.0 / kTwoPi)},
          {"phase_margin_deg", OptionalJson(m.phase_margin_rad, 180.0 / kPi)},
          {"gain_margin_db", OptionalJson(m.gain_margin_db)},
          {"phase_crossover_hz", OptionalJson(m.phase_crossover_rad_s, 1.0 / kTwoPi)},
          {"lower_gain_margin_db", OptionalJson(m.lower_gain_margin_db)},
          {"crossovers_hz", crossovers}};
}

nlohmann::json DesignToJson(const DesignConfig& config, const CroneResetDesign& design,
                            const SampledDesignAnalysis& as_run,
                            const std::vector<double>& eval_hz) {
  const Plant& plant = config.plant;
  const DesignAnalysis& analysis = as_run.continuous;
  const CroneResetDesign& linear = analysis.linear_reference;
  const LoopFunction loop = OpenLoop(design, plant, true);
  const LoopFunction reference = OpenLoop(linear, plant, true);
  const double wcg = HzToRadS(design.spec.crossover_hz);

  nlohmann::json j;
  j["source"] = config.source.name;
  j["strategy"] = std::string(ToString(design.reset_spec.strategy));
  j["gamma"] = design.reset_spec.gamma;
  j["p"] = design.reset_spec.p;
  j["nu"] = design.nu;
  j["nu_linear"] = design.nu_linear;
  j["nu_star"] = design.nu;
  j["c0"] = design.c0;
  j["phase_lead_deg"] = RadToDeg(design.phase_lead_rad);
  j["design_basis"] = {{"include_delay_in_design", design.spec.include_delay_in_design},
                       {"c0_gain", std::string(ToString(design.spec.c0_gain))},
                       {"plant_delay_s", plant.delay_s()},
                       {"plant_from", plant.model() ? "model" : "frequency_data"}};
  j["oustaloup"] = {{"exponent", design.oustaloup_exponent},
                    {"cells", design.spec.oustaloup_cells},
                    {"phase_ripple_deg", RadToDeg(design.oustaloup_phase_ripple_rad)}};
  j["nonreset"] = ZpkToJson(design.nonreset);
  nlohmann::json reset = ZpkToJson(design.reset_base_tf);
  reset["state_space"] = {{"A", MatrixToJson(design.reset.base.A)},
                          {"B", MatrixToJson(design.reset.base.B)},
                          {"C", MatrixToJson(design.reset.base.C)},
                          {"D", MatrixToJson(design.reset.base.D)},
                          {"reset_matrix", MatrixToJson(design.reset.reset_matrix)}};
  j["reset"] = reset;
  j["open_loop"] = MarginsToJson(as_run.margins);
  j["open_loop_continuous"] = MarginsToJson(analysis.margins);
  j["loop_as_run"] = LoopAsRunJson(as_run, plant.delay_s());
  j["spec"] = {{"phase_margin_deg", design.spec.phase_margin_deg},
               {"crossover_hz", design.spec.crossover_hz}};
  j["warnings"] = SpecWarnings(design, plant, analysis.margins);
  if (auto w = AsRunWarning(design.spec, as_run, analysis.margins, plant.delay_s()))
    j["warnings"].push_back(*w);
  // Where the margins were looked for: with measured data, only inside the measured band; the loop
  // as run up to Nyquist.
  j["analysis_band_hz"] = {{"from", as_run.band_rad_s.first / HzToRadS(1.0)},
                           {"to", as_run.band_rad_s.second / HzToRadS(1.0)},
                           {"within_measured_data", plant.data().has_value()}};
  j["analysis_band_continuous_hz"] = {{"from", analysis.band_rad_s.first / HzToRadS(1.0)},
                                      {"to", analysis.band_rad_s.second / HzToRadS(1.0)}};
  j["linear_reference"] = {{"nu", linear.nu},
                           {"c0", linear.c0},
                           {"open_loop", MarginsToJson(as_run.linear_margins)},
                           {"open_loop_continuous", MarginsToJson(analysis.linear_margins)}};
  nlohmann::json advantage = nlohmann::json::array();
  for (double hz : {design.spec.crossover_hz / 10.0, design.spec.crossover_hz * 10.0}) {
    advantage.push_back({{"hz", hz}, {"db", GainAdvantageDb(loop, reference, HzToRadS(hz), wcg)}});
  }
  j["gain_advantage_db"] = advantage;
  j["sample_rate_hz"] = config.sample_rate_hz;
  if (!eval_hz.empty()) {
    nlohmann::json eval = nlohmann::json::array();
    for (double hz : eval_hz) {
      const double w = HzToRadS(hz);
      eval.push_back(
          {{"hz", hz},
           {"nonreset", ComplexToJson(design.nonreset.Evaluate(w))},
           {"reset_df", ComplexToJson(design.ResetResponse(w))},
           {"open_loop", ComplexToJson(loop(w).value)},
           {"open_loop_as_run",
            w < as_run.band_rad_s.second ? ComplexToJson(as_run.loop(w).value) : nlohmann::json()},
           {"gain_advantage_db", GainAdvantageDb(loop, reference, w, wcg)}});
    }
    j["eval"] = eval;
  }
  return j;
}

}  // namespace crest::io
