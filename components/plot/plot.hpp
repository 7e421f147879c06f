#pragma once
// Figures for reports: stacked panels of line plots rendered by gnuplot to SVG or PNG.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace crest::plot {

struct Series {
  std::string title;
  std::vector<double> x, y;
  bool points = false;  // markers instead of a line
  double point_size = 0.5;
  bool dashed = false;  // told apart by line style, not colour alone (a linear reference)
};

// A marked value on a panel, in the colour of the series titled `of` (dark grey when none is): a
// dotted vertical line across the panel at x, or with y_from and y_to an arrow between them (a
// margin); the label beside it.
struct Mark {
  double x = 0.0;
  std::optional<double> y_from = std::nullopt, y_to = std::nullopt;
  std::string label;
  std::string of;
};

struct Panel {
  std::string ylabel;
  std::vector<Series> series;
  bool log_y = false;
  std::optional<double> y_min = std::nullopt,
                        y_max = std::nullopt;  // fixed range; automatic when unset
  std::vector<Mark> marks = {};
  std::vector<double> y_lines = {};  // thin horizontal reference lines (0 dB, -180 deg)
};

struct Figure {
  std::string title;
  std::string xlabel;
  bool log_x = false;
  std::vector<Panel> panels;  // stacked top to bottom, sharing the x axis
  int width_px = 900;
  int height_px_per_panel = 330;
  std::optional<double> x_min = std::nullopt, x_max = std::nullopt;  // automatic when unset
  bool equal_axes = false;  // one unit as long on x as on y (a Nyquist plot); the key goes below
  // One legend for the figure: a title is listed the first time it appears, and a series keeps its
  // title's colour in every panel; the panels' plot areas line up whatever their labels.
};

// Renders to `out` (.svg or .png) through a temporary file, so that a failure leaves nothing.
// Throws InvalidSpec for another extension, std::runtime_error when gnuplot is missing or fails.
void Render(const Figure& figure, const std::filesystem::path& out);

}  // namespace crest::plot
