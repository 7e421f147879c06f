#include "crest/bode.hpp"

#include <cmath>

namespace crest::cli {

using namespace crest::crone;

plot::Figure OpenLoopBode(const std::string& title, const Plant& plant,
                          const std::vector<LabelledDesign>& designs, double f_min_hz,
                          double f_max_hz, bool with_delay) {
  plot::Figure fig;
  fig.title = title;
  fig.xlabel = "frequency (Hz)";
  fig.log_x = true;
  fig.panels = {{"|L| (dB)", {}, false, {}, {}}, {"arg L (deg)", {}, false, -360.0, 0.0}};
  constexpr int kPoints = 600;
  for (const LabelledDesign& d : designs) {
    const LoopFunction loop = OpenLoop(*d.design, plant, with_delay);
    plot::Series mag{d.label, {}, {}}, phase{d.label, {}, {}};
    for (int i = 0; i <= kPoints; ++i) {
      const double hz = f_min_hz * std::pow(f_max_hz / f_min_hz, double(i) / kPoints);
      const LoopPoint point = loop(HzToRadS(hz));
      mag.x.push_back(hz);
      mag.y.push_back(MagnitudeToDb(std::abs(point.value)));
      phase.x.push_back(hz);
      phase.y.push_back(RadToDeg(point.phase_rad));
    }
    fig.panels[0].series.push_back(std::move(mag));
    fig.panels[1].series.push_back(std::move(phase));
  }
  return fig;
}

}  // namespace crest::cli
