#include "experiments/figures.hpp"

#include <algorithm>
#include <cmath>

#include "common/format.hpp"

namespace crest::experiments {

using crone::Complex;

double Db(Complex v) { return 20.0 * std::log10(std::abs(v)); }
double Deg(Complex v) { return crone::RadToDeg(std::arg(v)); }

nlohmann::json HarmonicsDbJson(const std::array<double, 3>& ratios) {
  nlohmann::json j = nlohmann::json::array();
  for (const double r : ratios)
    j.push_back(r > 0.0 ? nlohmann::json(crone::HarmonicDb(r)) : nlohmann::json());
  return j;
}

std::string HarmonicText(double ratio) {
  return ratio > 0.0 ? FormatFixed(crone::HarmonicDb(ratio), 1) : std::string("none");
}

plot::Figure OpenLoopBode(const std::string& title, const crone::Plant& plant,
                          const std::vector<LabelledDesign>& designs, double f_min_hz,
                          double f_max_hz, bool with_delay) {
  plot::Figure fig;
  fig.title = title;
  fig.xlabel = "frequency (Hz)";
  fig.log_x = true;
  fig.panels = {{"|L| (dB)", {}, false, {}, {}, {}, {0.0}},
                {"arg L (deg)", {}, false, -360.0, 0.0, {}, {-180.0}}};
  constexpr int kPoints = 600;
  for (const LabelledDesign& d : designs) {
    const crone::LoopFunction loop =
        d.loop ? d.loop : crone::OpenLoop(*d.design, plant, with_delay);
    // The linear one dashed: told apart from the reset ones by line style, not colour alone.
    const bool linear = d.design->reset_spec.strategy == crone::ResetStrategy::kNone ||
                        d.design->reset_spec.p == 1.0;
    plot::Series mag{d.label, {}, {}}, phase{d.label, {}, {}};
    mag.dashed = phase.dashed = linear;
    for (int i = 0; i <= kPoints; ++i) {
      const double hz = f_min_hz * std::pow(f_max_hz / f_min_hz, double(i) / kPoints);
      const crone::LoopPoint point = loop(crone::HzToRadS(hz));
      mag.x.push_back(hz);
      mag.y.push_back(crone::MagnitudeToDb(std::abs(point.value)));
      phase.x.push_back(hz);
      phase.y.push_back(crone::RadToDeg(point.phase_rad));
    }
    fig.panels[0].series.push_back(std::move(mag));
    fig.panels[1].series.push_back(std::move(phase));
    // Crossover, phase margin and gain margin in the band drawn (crone::ComputeMargins, the
    // design report's figures).
    const crone::Margins m =
        crone::ComputeMargins(loop, crone::HzToRadS(f_min_hz), crone::HzToRadS(f_max_hz));
    if (m.crossover_rad_s && m.phase_margin_rad) {
      const double fc = *m.crossover_rad_s / crone::HzToRadS(1.0);
      const double pm = crone::RadToDeg(*m.phase_margin_rad);
      fig.panels[0].marks.push_back({fc, {}, {}, "f_c " + FormatFixed(fc, 1) + " Hz", d.label});
      fig.panels[1].marks.push_back(
          {fc, -180.0, -180.0 + pm, "PM " + FormatFixed(pm, 1) + " deg", d.label});
    }
    if (m.phase_crossover_rad_s && m.gain_margin_db) {
      const double f180 = *m.phase_crossover_rad_s / crone::HzToRadS(1.0);
      fig.panels[0].marks.push_back({f180, 0.0, -*m.gain_margin_db,
                                     "GM " + FormatFixed(*m.gain_margin_db, 1) + " dB", d.label});
    }
  }
  return fig;
}

plot::Figure NyquistFigure(const std::string& title, const crone::Plant& plant,
                           const std::vector<LabelledDesign>& designs, double f_min_hz,
                           double f_max_hz,
                           const std::vector<std::pair<std::string, double>>& marks) {
  plot::Figure fig{title, "Re L", false, {{"Im L", {}, false, -2.5, 1.5}}, 700, 760,
                   -2.5,  1.5,    true};
  std::vector<plot::Series>& series = fig.panels[0].series;
  constexpr int kPoints = 3000;
  for (const LabelledDesign& d : designs) {
    const crone::LoopFunction loop = d.loop ? d.loop : crone::OpenLoop(*d.design, plant, true);
    plot::Series s{d.label, {}, {}};
    for (int i = 0; i <= kPoints; ++i) {
      const double hz = f_min_hz * std::pow(f_max_hz / f_min_hz, double(i) / kPoints);
      const Complex l = loop(crone::HzToRadS(hz)).value;
      const bool shown = std::abs(l) <= 10.0;
      s.x.push_back(shown ? l.real() : NAN);
      s.y.push_back(shown ? l.imag() : NAN);
    }
    series.push_back(std::move(s));
  }
  plot::Series circle{"|L| = 1", {}, {}};
  for (int i = 0; i <= 360; ++i) {
    circle.x.push_back(std::cos(crone::DegToRad(i)));
    circle.y.push_back(std::sin(crone::DegToRad(i)));
  }
  series.push_back(std::move(circle));
  series.push_back({"-1", {-1.0}, {0.0}, true, 1.5});
  if (!designs.empty()) {
    const LabelledDesign& last = designs.back();
    const crone::LoopFunction loop =
        last.loop ? last.loop : crone::OpenLoop(*last.design, plant, true);
    for (const auto& [label, hz] : marks) {
      const Complex l = loop(crone::HzToRadS(hz)).value;
      series.push_back({label, {l.real()}, {l.imag()}, true, 1.2});
    }
  }
  return fig;
}

namespace {

// One transfer function of the loop (S, T or L) as a magnitude and a phase series.
struct Response {
  std::string name;  // "S", "T", "L"
  Complex (*of_l)(Complex l);
  Complex (*of_point)(const crone::SteppedSinePoint& p);
};

const Response kResponses[] = {
    {"S", [](Complex l) { return 1.0 / (1.0 + l); },
     [](const crone::SteppedSinePoint& p) { return p.S; }},
    {"T", [](Complex l) { return l / (1.0 + l); },
     [](const crone::SteppedSinePoint& p) { return p.T; }},
    {"L", [](Complex l) { return l; }, [](const crone::SteppedSinePoint& p) { return p.L; }},
};

}  // namespace

plot::Figure FrequencyResponseFigure(const std::string& title,
                                     const std::vector<crone::SteppedSinePoint>& points,
                                     const PredictedLoopFn& predicted, bool with_l, double f_min_hz,
                                     double f_max_hz, const std::string& measured_suffix,
                                     const std::string& predicted_suffix) {
  plot::Figure fig{title, "frequency (Hz)", true, {}, 900, 300};
  fig.panels = {{"magnitude (dB)", {}}, {"phase (deg)", {}}};
  const size_t count = with_l ? 3 : 2;
  std::vector<plot::Series> magnitude, phase;  // predicted lines first, then measured points
  // Phases unwrapped along frequency; the measured points on the prediction's branch at their
  // first frequency, so that both are drawn where they agree.
  std::vector<double> branch(count, std::numeric_limits<double>::quiet_NaN());
  if (predicted) {
    constexpr int kLines = 300;
    for (size_t r = 0; r < count; ++r) {
      // The same title in both panels: one legend entry, one colour.
      plot::Series m{kResponses[r].name + predicted_suffix, {}, {}},
          a{kResponses[r].name + predicted_suffix, {}, {}};
      std::vector<Complex> values;
      for (int i = 0; i <= kLines; ++i) {
        const double f = f_min_hz * std::pow(f_max_hz / f_min_hz, i / double(kLines));
        values.push_back(kResponses[r].of_l(predicted(crone::HzToRadS(f))));
        m.x.push_back(f), m.y.push_back(Db(values.back())), a.x.push_back(f);
      }
      for (const double rad : crone::UnwrappedPhase(values)) a.y.push_back(crone::RadToDeg(rad));
      if (!points.empty()) {
        const Complex at =
            kResponses[r].of_l(predicted(crone::HzToRadS(points.front().frequency_hz)));
        // The prediction's unwrapped phase at the first point, from the nearest grid line.
        size_t nearest = 0;
        for (size_t i = 1; i < a.x.size(); ++i)
          if (std::abs(std::log(a.x[i] / points.front().frequency_hz)) <
              std::abs(std::log(a.x[nearest] / points.front().frequency_hz)))
            nearest = i;
        const double there = crone::DegToRad(a.y[nearest]);
        if (std::isfinite(there)) branch[r] = there + crone::WrapPi(std::arg(at) - there);
      }
      magnitude.push_back(std::move(m)), phase.push_back(std::move(a));
    }
  }
  for (size_t r = 0; r < count; ++r) {
    plot::Series m{kResponses[r].name + measured_suffix, {}, {}, true},
        a{kResponses[r].name + measured_suffix, {}, {}, true};
    std::vector<Complex> values;
    for (const crone::SteppedSinePoint& p : points) {
      values.push_back(kResponses[r].of_point(p));
      m.x.push_back(p.frequency_hz), m.y.push_back(Db(values.back()));
      a.x.push_back(p.frequency_hz);
    }
    for (const double rad : crone::UnwrappedPhase(values, branch[r]))
      a.y.push_back(crone::RadToDeg(rad));
    magnitude.push_back(std::move(m)), phase.push_back(std::move(a));
  }
  fig.panels[0].series = std::move(magnitude);
  fig.panels[1].series = std::move(phase);
  return fig;
}

plot::Series Envelope(const std::string& title, const std::vector<double>& x,
                      const std::vector<double>& y, size_t max_points) {
  plot::Series s{title, {}, {}};
  const size_t bucket = std::max<size_t>(1, 2 * x.size() / max_points);
  for (size_t i = 0; i < x.size(); i += bucket) {
    const size_t end = std::min(x.size(), i + bucket);
    size_t lo = i, hi = i;
    for (size_t j = i; j < end; ++j) {
      if (y[j] < y[lo]) lo = j;
      if (y[j] > y[hi]) hi = j;
    }
    for (size_t j : {std::min(lo, hi), std::max(lo, hi)}) {
      if (!s.x.empty() && s.x.back() == x[j]) continue;
      s.x.push_back(x[j]);
      s.y.push_back(y[j]);
    }
  }
  return s;
}

void Draw(const plot::Figure& figure, const std::filesystem::path& svg, bool png) {
  plot::Render(figure, svg);
  if (png) plot::Render(figure, std::filesystem::path(svg).replace_extension(".png"));
}

}  // namespace crest::experiments
