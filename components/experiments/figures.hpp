#pragma once
// The figures crest's reports draw: the open-loop Bode plot of designs, measured frequency
// responses against the describing function's prediction, and long time series thinned for a
// figure.

#include <array>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "crone/design/analysis.hpp"
#include "crone/identification/estimators.hpp"
#include "plot/plot.hpp"

namespace crest::experiments {

struct LabelledDesign {
  std::string label;
  const crone::CroneResetDesign* design;
  // The loop to draw, when it is not the design's continuous one (crone::OpenLoop): the loop as it
  // runs (crone::SampledLoop), say.
  crone::LoopFunction loop = {};
};

// Magnitude (dB) and phase (deg, drawn in [-360, 0]) of L = Sigma_nr N_r P, on the plant with or
// without its delay, from f_min_hz to f_max_hz.
plot::Figure OpenLoopBode(const std::string& title, const crone::Plant& plant,
                          const std::vector<LabelledDesign>& designs, double f_min_hz,
                          double f_max_hz, bool with_delay = true);

// The Nyquist plot of L = Sigma_nr N_r P (describing function, plant with its delay) from f_min_hz
// to f_max_hz around the -1 point (the window [-2.5, 1.5] on both axes; |L| > 10 is left out),
// with the unit circle, and markers at the given frequencies on the last design's curve (the
// certificate's binding frequencies).
plot::Figure NyquistFigure(const std::string& title, const crone::Plant& plant,
                           const std::vector<LabelledDesign>& designs, double f_min_hz,
                           double f_max_hz,
                           const std::vector<std::pair<std::string, double>>& marks);

// L(j w) as the controller file predicts it for the loop as it runs (studies::PredictedLoop: the
// describing function of its resets on the sampled loop); empty when there is no prediction.
using PredictedLoopFn = std::function<crone::Complex(double w_rad_s)>;

// Measured S and T (and L with with_l) of stepped-sine points as markers, over the prediction's
// lines from f_min_hz to f_max_hz (300 log-spaced points) when there is one: magnitude (dB) and
// phase (deg) panels. measured_suffix follows each measured series' name ("|S|" + suffix).
plot::Figure FrequencyResponseFigure(const std::string& title,
                                     const std::vector<crone::SteppedSinePoint>& points,
                                     const PredictedLoopFn& predicted, bool with_l, double f_min_hz,
                                     double f_max_hz, const std::string& measured_suffix,
                                     const std::string& predicted_suffix);

// At most about max_points points of a long series for a figure: per bucket its minimum and
// maximum, in time order, so that peaks survive.
plot::Series Envelope(const std::string& title, const std::vector<double>& x,
                      const std::vector<double>& y, size_t max_points = 3000);

// The figure as SVG, and as PNG beside it when png is set.
void Draw(const plot::Figure& figure, const std::filesystem::path& svg, bool png);

// 20 log10 |v| and arg v in degrees.
double Db(crone::Complex v);
double Deg(crone::Complex v);

// Harmonics 3, 5 and 7 of a line in dB relative to the fundamental (crone::HarmonicDb): as JSON,
// null for none at all, and as a report's table cell, "none" for none at all.
nlohmann::json HarmonicsDbJson(const std::array<double, 3>& ratios);
std::string HarmonicText(double ratio);

}  // namespace crest::experiments
