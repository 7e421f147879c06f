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
  // Colours that stand out on white (no yellow, no light grey), in a fixed order.
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                           "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
  for (int i = 0; i < 8; ++i)
    gp << "set linetype " << i + 1 << " lc rgb '" << colours[i] << "' lw 1.5\n";
  gp << "set linetype cycle 8\n";
  gp << "set datafile separator ','\nset grid\n"
     << (figure.equal_axes ? "set size ratio -1\nset key below\n" : "set key outside right top\n");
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
      const std::string title =
          missing == 0 ? series.title
                       : series.title + " (" + std::to_string(missing) + " not finite, not drawn)";
      gp << (s ? ", " : "") << Quote(data.string()) << " using 1:2 with "
         << (series.points ? "points pt 7 ps " + std::to_string(std::max(series.point_size, 0.8))
                           : "lines lw 1.5")
         << " title " << Quote(title);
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
