#include "io/element_file.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "crone/df/describing_function.hpp"

namespace crest::io {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseResetElement(text, "e.yaml");
  } catch (const InvalidSpec& e) {
    return e.what();
  }
  return "no error";
}

TEST(ElementFile, CleggWithGammaAndP) {
  const crone::ResetSystem r =
      ParseResetElement("A: [[0]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\ngamma: 0\np: 0.5\n", "e.yaml");
  EXPECT_EQ(r.order(), 2);
  EXPECT_NEAR(crone::PhaseLeadRad(r, 3.0), crone::closed_form::IntegratorPhaseLeadRad(0.5, 0.0),
              1e-12);
}

TEST(ElementFile, BadInput) {
  EXPECT_EQ(ErrorOf("A: [[0, 1]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\ngamma: 0\n"),
            "e.yaml:1: element: A is 1x2, not square");
  EXPECT_EQ(ErrorOf("A: [[0], [1, 2]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\ngamma: 0\n"),
            "e.yaml:1: A: row 1 has 2 entries, row 0 has 1 (rows must have equal length)");
  EXPECT_EQ(ErrorOf("A: [[.nan]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\ngamma: 0\n"),
            "e.yaml:1: A[0][0] = .nan is not a finite number");
  EXPECT_EQ(ErrorOf("A: [[0]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\n"),
            "e.yaml: give exactly one of gamma and reset_matrix");
  EXPECT_EQ(ErrorOf("A: [[0]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\nreset_matrix: [[0, 0]]\n"),
            "e.yaml:5: reset_matrix is 1x2, expected 1x1");
  EXPECT_EQ(ErrorOf("A: [[0]]\nB: [[1]]\nC: [[1]]\nD: [[0]]\ngamma: 2\n"),
            "e.yaml:5: gamma = 2 outside [0, 1]");
  EXPECT_EQ(ErrorOf("A: []\nB: []\nC: [[]]\nD: [[0]]\ngamma: 0\n"),
            "e.yaml:1: A is empty: a reset element needs at least one state");
}

}  // namespace
}  // namespace crest::io
