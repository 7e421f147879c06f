#include "io/element_file.hpp"

#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/json_util.hpp"
#include "io/strict_yaml.hpp"

namespace crest::io {

crone::ResetSystem ParseResetElement(const std::string& text, const std::string& name) {
  Source source{name};
  StrictMap root(ParseYaml(text, source), "", source);
  auto matrix = [&](const std::string& key) {
    const auto rows = root.Rows(key);
    try {
      return MatrixFromRows(rows, key);
    } catch (const InvalidSpec& e) {
      root.Fail(key, e.what());
    }
  };
  crone::StateSpace base{matrix("A"), matrix("B"), matrix("C"), matrix("D")};
  if (base.A.rows() == 0) root.Fail("A", "A is empty: a reset element needs at least one state");
  try {
    base.Validate("element");
  } catch (const InvalidSpec& e) {
    root.Fail("A", e.what());
  }
  const bool has_gamma = root.Has("gamma"), has_matrix = root.Has("reset_matrix");
  if (has_gamma == has_matrix) root.Fail("gamma", "give exactly one of gamma and reset_matrix");
  Eigen::MatrixXd reset_matrix;
  if (has_gamma) {
    const double gamma = root.Number("gamma");
    if (gamma < 0.0 || gamma > 1.0)
      root.Fail("gamma", "gamma = " + FormatNumber(gamma) + " outside [0, 1]");
    reset_matrix = gamma * Eigen::MatrixXd::Identity(base.order(), base.order());
  } else {
    reset_matrix = matrix("reset_matrix");
    if (reset_matrix.rows() != base.order() || reset_matrix.cols() != base.order()) {
      root.Fail("reset_matrix", "reset_matrix is " + std::to_string(reset_matrix.rows()) + "x" +
                                    std::to_string(reset_matrix.cols()) + ", expected " +
                                    std::to_string(base.order()) + "x" +
                                    std::to_string(base.order()));
    }
  }
  crone::ResetSystem system{base, reset_matrix};
  if (root.Has("p")) {
    const double p = root.Number("p");
    if (p < 0.0 || p > 1.0) root.Fail("p", "p = " + FormatNumber(p) + " outside [0, 1]");
    system = crone::ConvexReset(base, reset_matrix, p);
  }
  root.Finish();
  return system;
}

crone::ResetSystem LoadResetElement(const std::filesystem::path& path) {
  return ParseResetElement(ReadTextFile(path), path.string());
}

}  // namespace crest::io
