// Figures as a control engineer reads them: stacked panels on one x-axis, non-finite values shown
// as missing (counted in the legend), colours that stand out on white.
#include "plot/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <set>

#include "support/run_command.hpp"

namespace crest::plot {
namespace {

std::string Read(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Plot, PanelsShareTheXAxisAndNonFiniteValuesAreCounted) {
  Figure fig{"two panels", "frequency (Hz)", true, {}, 800, 250};
  Series wide{"wide", {1.0, 10.0, 1000.0}, {0.0, 1.0, 2.0}};
  Series narrow{"narrow", {10.0, 20.0, 30.0, 40.0}, {1.0, NAN, 3.0, INFINITY}, true};
  fig.panels = {{"upper", {wide}}, {"lower", {narrow}}};
  const std::filesystem::path out = std::filesystem::path(crest::test::TempDir("plot")) / "fig.svg";
  Render(fig, out);
  const std::string svg = Read(out);
  EXPECT_NE(svg.find("narrow (2 not finite, not drawn)"), std::string::npos);
  // Both panels label the same decades: 10^0 to 10^3 (the lower one's data span one decade only).
  const std::regex tick(R"(>10</tspan><tspan[^>]*>([0-9]+)</tspan>)");
  std::multiset<std::string> exponents;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), tick); it != std::sregex_iterator();
       ++it)
    exponents.insert((*it)[1]);
  for (const char* e : {"0", "1", "2", "3"}) EXPECT_EQ(exponents.count(e), 2u) << "10^" << e;
  // No yellow: every colour drawn is dark enough to read on white.
  EXPECT_EQ(svg.find("rgb(255, 255, 0)"), std::string::npos);
  EXPECT_EQ(svg.find("#ffff00"), std::string::npos);
}

}  // namespace
}  // namespace crest::plot
