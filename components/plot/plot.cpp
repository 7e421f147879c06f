#include "plot/plot.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/errors.hpp"

namespace crest::plot {
namespace {

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// Colours that stand out on white (no yellow, no light grey), in a fixed order.
constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                    "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
constexpr int kColourCount = 8;
constexpr const char* kMarkGrey = "#444444";

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

void Render(const Figure& figure, const std::filesystem::path& out) {
  namespace fs = std::filesystem;
  const std::string ext = out.extension().string();
  if (ext != ".svg" && ext != ".png") {
    throw InvalidSpec(out.string() + ": plot output must end in .svg or .png");
  }
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    throw std::runtime_error(
        "gnuplot is not installed (apt-get install gnuplot-nox); cannot write " + out.string());
  }
  std::error_code ec;
  if (out.has_parent_path()) fs::create_directories(out.parent_path(), ec);
  const fs::path work = fs::temp_directory_path() /
                        ("crest-plot-" + std::to_string(::getpid()) + "-" + out.stem().string());
  fs::create_directories(work);
  const fs::path tmp_out = out.string() + ".tmp." + std::to_string(::getpid()) + ext;

  std::ostringstream gp;
  const int height = figure.height_px_per_panel * static_cast<int>(figure.panels.size());
  if (ext == ".svg") {
    gp << "set terminal svg size " << figure.width_px << "," << height
       << " dynamic font 'Helvetica,12' background rgb 'white'\n";
  } else {
    gp << "set terminal pngcairo size " << figure.width_px << "," << height
       << " font 'Helvetica,10'\n";
  }
  gp << "set output " << Quote(tmp_out.string()) << "\n";
  for (int i = 0; i < kColourCount; ++i)
    gp << "set linetype " << i + 1 << " lc rgb '" << kColours[i] << "' lw 1.5\n";
  gp << "set linetype cycle " << kColourCount << "\n";
  gp << "set datafile separator ','\nset grid\n";
  if (figure.equal_axes) {
    gp << "set size ratio -1\nset key below\n";
  } else {
    // The key in a right margin every panel keeps, so that the plot areas line up.
    gp << "set key outside right top Left reverse\nset lmargin 11\nset rmargin at screen 0.70\n";
  }
  // One colour per title, in order of first appearance; listed in the key once.
  std::vector<std::string> titles;
  auto colour_of = [&](const std::string& title) -> int {
    for (size_t i = 0; i < titles.size(); ++i)
      if (titles[i] == title) return static_cast<int>(i);
    return -1;
  };
  for (const Panel& panel : figure.panels)
    for (const Series& series : panel.series)
      if (colour_of(series.title) < 0) titles.push_back(series.title);
  std::vector<bool> listed(titles.size(), false);
  gp << "set multiplot layout " << figure.panels.size() << ",1 title " << Quote(figure.title)
     << "\n";
  if (figure.log_x) gp << "set logscale x\nset format x '10^{%T}'\n";
  // Stacked panels share one x-axis: the figure's range, else the span of every series.
  double x_lo = INFINITY, x_hi = -INFINITY;
  for (const Panel& panel : figure.panels)
    for (const Series& series : panel.series)
      for (const double x : series.x)
        if (std::isfinite(x) && (!figure.log_x || x > 0.0))
          x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
  auto bound = [](const std::optional<double>& given, double found) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", given ? *given : found);
    return given || std::isfinite(found) ? std::string(buf) : std::string("*");
  };
  if (!(x_hi > x_lo)) x_lo = INFINITY, x_hi = -INFINITY;  // one x (or none): gnuplot's own range
  gp << "set xrange [" << bound(figure.x_min, x_lo) << ":" << bound(figure.x_max, x_hi) << "]\n";
  int file_index = 0;
  for (size_t p = 0; p < figure.panels.size(); ++p) {
    const Panel& panel = figure.panels[p];
    gp << (panel.log_y ? "set logscale y\n" : "unset logscale y\n");
    gp << "set ylabel " << Quote(panel.ylabel) << "\n";
    gp << "set yrange [" << (panel.y_min ? std::to_string(*panel.y_min) : std::string("*")) << ":"
       << (panel.y_max ? std::to_string(*panel.y_max) : std::string("*")) << "]\n";
    gp << "set xlabel " << Quote(p + 1 == figure.panels.size() ? figure.xlabel : "") << "\n";
    gp << "unset arrow\nunset label\n";
    for (const double y : panel.y_lines)
      gp << "set arrow from graph 0, first " << Number(y) << " to graph 1, first " << Number(y)
         << " nohead back lw 1.2 lc rgb '" << kMarkGrey << "'\n";
    int marked = 0;
    for (const Mark& m : panel.marks) {
      const int c = colour_of(m.of);
      const std::string colour = c < 0 ? kMarkGrey : kColours[c % kColourCount];
      const std::string x = Number(m.x);
      if (m.y_from && m.y_to) {
        gp << "set arrow from first " << x << ", first " << Number(*m.y_from) << " to first " << x
           << ", first " << Number(*m.y_to) << " heads size screen 0.006,90 front lw 2 lc rgb '"
           << colour << "'\n";
        gp << "set label " << Quote(m.label) << " at first " << x << ", first "
           << Number(0.5 * (*m.y_from + *m.y_to)) << " offset 0.7," << -1.1 * marked
           << " front font ',9' tc rgb '" << colour << "'\n";
      } else {
        gp << "set arrow from first " << x << ", graph 0 to first " << x
           << ", graph 1 nohead back dt 3 lw 1.2 lc rgb '" << colour << "'\n";
        gp << "set label " << Quote(m.label) << " at first " << x << ", graph "
           << Number(0.94 - 0.07 * marked) << " offset 0.5,0 front font ',9' tc rgb '" << colour
           << "'\n";
      }
      ++marked;
    }
    gp << "plot ";
    for (size_t s = 0; s < panel.series.size(); ++s) {
      const Series& series = panel.series[s];
      const fs::path data = work / ("series" + std::to_string(file_index++) + ".csv");
      std::ofstream f(data);
      f.precision(10);
      // A non-finite value breaks the line (an empty row) and is counted in the legend: shown as
      // missing, never silently joined over.
      size_t missing = 0;
      for (size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) {
        if (std::isfinite(series.x[i]) && std::isfinite(series.y[i])) {
          f << series.x[i] << "," << series.y[i] << "\n";
        } else {
          ++missing;
          f << "\n";
        }
      }
      const int c = colour_of(series.title);
      const std::string title =
          missing == 0 ? series.title
                       : series.title + " (" + std::to_string(missing) + " not finite, not drawn)";
      // Listed once, unless this panel's copy has points the first one drew.
      const bool list = !listed[static_cast<size_t>(c)] || missing > 0;
      listed[static_cast<size_t>(c)] = true;
      gp << (s ? ", " : "") << Quote(data.string()) << " using 1:2 with "
         << (series.points ? "points pt 7 ps " + std::to_string(std::max(series.point_size, 0.8))
                           : std::string("lines lw 1.5") + (series.dashed ? " dt 2" : ""))
         << " lt " << c % kColourCount + 1 << (list ? " title " + Quote(title) : " notitle");
    }
    gp << "\n";
  }
  gp << "unset multiplot\n";
  const fs::path script = work / "figure.gp";
  std::ofstream(script) << gp.str();
  const std::string command = "gnuplot " + Quote(script.string()) + " > " +
                              Quote((work / "gnuplot.log").string()) + " 2>&1";
  const int rc = std::system(command.c_str());
  std::string log;
  {
    std::ifstream in(work / "gnuplot.log");
    std::ostringstream s;
    s << in.rdbuf();
    log = s.str();
  }
  fs::remove_all(work, ec);
  if (rc != 0 || !fs::exists(tmp_out)) {
    fs::remove(tmp_out, ec);
    throw std::runtime_error("gnuplot failed writing " + out.string() + ": " + log);
  }
  fs::rename(tmp_out, out, ec);
  if (ec) throw std::runtime_error(out.string() + ": cannot be written: " + ec.message());
}

}  // namespace crest::plot
