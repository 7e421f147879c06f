#include <cmath>
#include <cstdio>

#include "crone/design/crone1.hpp"

int main() {
  using namespace crest::crone;
  const Plant plant =
      Plant::FromModel(Zpk::FromPolynomials({0.5474}, {0.5718, 0.95, 146.3}, 2.5e-4));
  const CroneResetDesign d = DesignCroneReset(plant, Crone1Spec{}, {ResetStrategy::kLag, 0.5, 0.5});
  std::printf("nu* = %.5f\n", d.nu);
  return std::abs(d.nu - 0.71087) < 1e-4 ? 0 : 1;
}
