#include "crone/design/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

// Bisection on log omega for a sign change of f between a and b.
template <typename F>
double Bisect(const F& f, double a, double b) {
  double fa = f(a);
  for (int i = 0; i < 200 && b / a - 1.0 > 1e-13; ++i) {
    const double m = std::sqrt(a * b);
    const double fm = f(m);
    if ((fm < 0.0) == (fa < 0.0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return std::sqrt(a * b);
}

// The phase measured from -180 deg, wrapped into (-180, 180]: the phase margin at a crossover.
double PhaseFromMinus180(double phase_rad) { return WrapPi(phase_rad + kPi); }

}  // namespace

LoopFunction OpenLoop(const CroneResetDesign& design, const Plant& plant, bool with_delay) {
  return [&design, &plant, with_delay](double w) {
    const auto [controller, controller_phase] = design.ControllerResponseAndPhase(w);
    return LoopPoint{controller * plant.Evaluate(w, with_delay),
                     controller_phase + plant.PhaseRad(w, with_delay)};
  };
}

std::pair<double, double> AnalysisBand(const Crone1Spec& spec) {
  return {HzToRadS(spec.crossover_hz) * 1e-3, HzToRadS(spec.lag_corner_hz) * 100.0};
}

std::pair<double, double> AnalysisBand(const Crone1Spec& spec, const Plant& plant) {
  auto band = AnalysisBand(spec);
  if (const auto& data = plant.data()) {
    band.first = std::max(band.first, data->omega_rad_s().front());
    band.second = std::min(band.second, data->omega_rad_s().back());
  }
  return band;
}

Margins ComputeMargins(const LoopFunction& loop, double omega_min_rad_s, double omega_max_rad_s,
                       int points_per_decade) {
  if (!(omega_min_rad_s > 0.0) || !(omega_max_rad_s > omega_min_rad_s) || points_per_decade < 2) {
    std::ostringstream msg;
    msg << "margin analysis band [" << omega_min_rad_s << ", " << omega_max_rad_s
        << "] rad/s is empty";
    throw InvalidSpec(msg.str());
  }
  auto log_gain = [&](double w) { return std::log(std::abs(loop(w).value)); };
  // sin((phi + pi)/2) is zero exactly where the continuous phase phi crosses -180 deg + k 360 deg
  // and changes sign there, so its sign changes are the phase crossovers.
  auto phase_indicator = [&](double w) { return std::sin((loop(w).phase_rad + kPi) / 2.0); };

  const int n = static_cast<int>(
      std::ceil(std::log10(omega_max_rad_s / omega_min_rad_s) * points_per_decade));
  Margins m;
  std::vector<double> phase_crossings;
  double w_prev = omega_min_rad_s, g_prev = 0.0, p_prev = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double w = omega_min_rad_s * std::pow(omega_max_rad_s / omega_min_rad_s, double(i) / n);
    const LoopPoint point = loop(w);  // one evaluation per grid point for both indicators
    const double g = std::log(std::abs(point.value));
    const double p = std::sin((point.phase_rad + kPi) / 2.0);
    if (i > 0 && (g < 0.0) != (g_prev < 0.0))
      m.crossovers_rad_s.push_back(Bisect(log_gain, w_prev, w));
    if (i > 0 && (p < 0.0) != (p_prev < 0.0))
      phase_crossings.push_back(Bisect(phase_indicator, w_prev, w));
    w_prev = w;
    g_prev = g;
    p_prev = p;
  }
  for (double wc : m.crossovers_rad_s) {
    const double pm = PhaseFromMinus180(loop(wc).phase_rad);
    if (!m.phase_margin_rad || pm < *m.phase_margin_rad) {
      m.phase_margin_rad = pm;
      m.crossover_rad_s = wc;
    }
  }
  for (double wp : phase_crossings) {
    const double db = -MagnitudeToDb(std::abs(loop(wp).value));
    if (m.crossover_rad_s && wp > *m.crossover_rad_s) {
      if (!m.gain_margin_db || db < *m.gain_margin_db) {
        m.gain_margin_db = db;
        m.phase_crossover_rad_s = wp;
      }
    } else if (m.crossover_rad_s && -db < m.lower_gain_margin_db.value_or(INFINITY)) {
      m.lower_gain_margin_db = -db;
    }
  }
  return m;
}

double GainAdvantageDb(const LoopFunction& loop, const LoopFunction& reference, double omega_rad_s,
                       double crossover_rad_s) {
  const double difference = MagnitudeToDb(std::abs(loop(omega_rad_s).value)) -
                            MagnitudeToDb(std::abs(reference(omega_rad_s).value));
  return omega_rad_s > crossover_rad_s ? -difference : difference;
}

DesignAnalysis AnalyzeDesign(const CroneResetDesign& design, const Plant& plant) {
  ResetSpec linear = design.reset_spec;
  linear.p = 1.0;
  DesignAnalysis a{DesignCroneReset(plant, design.spec, linear), {}, {}, {}, false};
  a.band_rad_s = AnalysisBand(design.spec, plant);
  a.measured_band = plant.data() && a.band_rad_s != AnalysisBand(design.spec);
  const auto [w_min, w_max] = a.band_rad_s;
  a.margins = ComputeMargins(OpenLoop(design, plant, true), w_min, w_max);
  a.linear_margins = ComputeMargins(OpenLoop(a.linear_reference, plant, true), w_min, w_max);
  return a;
}

}  // namespace crest::crone
