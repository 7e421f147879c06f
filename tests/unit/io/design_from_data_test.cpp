// Designing from measured data alone (issue 15, item 4): synthetic measurements of known plants,
// 1 Hz to 2 kHz as a measurement at 20 kHz gives them (phase wrapped into (-180, 180] deg, as an
// analyser prints it), design the same controller as their models: nu* and C0 within 0.5 %.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "common/errors.hpp"
#include "crone/design/analysis.hpp"
#include "crone/design/crone1.hpp"
#include "io/design_config.hpp"
#include "support/measurement.hpp"
#include "support/paper.hpp"

namespace crest::io {
namespace {

namespace fs = std::filesystem;

std::string Polynomial(const std::vector<double>& c) {
  std::ostringstream s;
  s << std::setprecision(17) << "[";
  for (size_t i = 0; i < c.size(); ++i) s << (i ? ", " : "") << c[i];
  return s.str() + "]";
}

struct Case {
  const char* name;
  std::vector<double> numerator, denominator;
};

fs::path Measure(const crone::Zpk& model, const std::string& name, double from_hz, double to_hz,
                 bool db = false, int points = 400) {
  return test::WriteMeasurement(
      model,
      fs::temp_directory_path() /
          ("crest_design_from_data_" + std::to_string(getpid()) + "_" + name + ".csv"),
      from_hz, to_hz, db, points);
}

DesignConfig WithPlant(const std::string& plant) {
  return ParseDesignConfig("plant: " + plant + "\n" + test::paper::kTableIDesignYaml, "data.yaml");
}

TEST(DesignFromData, MeasuredPlantsGiveTheirModelsDesign) {
  const double wr = crone::HzToRadS(600.0), zeta = 0.05;  // the resonance of the third plant
  const std::vector<Case> cases = {
      {"mass", {0.5474}, {0.5718, 0.0, 0.0}},
      {"damped_mass", {0.5474}, {0.5718, 0.95, 0.0}},
      {"mass_spring_resonance",
       {0.5474 * wr * wr},
       {0.5718, 0.95 + 0.5718 * 2 * zeta * wr, 146.3 + 0.95 * 2 * zeta * wr + 0.5718 * wr * wr,
        146.3 * 2 * zeta * wr + 0.95 * wr * wr, 146.3 * wr * wr}}};
  for (const Case& c : cases) {
    const std::string delay = "delay_s: 2.5e-4";
    const DesignConfig model =
        WithPlant("{ numerator: " + Polynomial(c.numerator) +
                  ", denominator: " + Polynomial(c.denominator) + ", " + delay + " }");
    for (const bool db : {false, true}) {
      const fs::path file = Measure(*model.plant_model, c.name, 1.0, 2000.0, db);
      const DesignConfig data =
          WithPlant("{ frequency_data: " + file.string() + ", " + delay + " }");
      const crone::CroneResetDesign a =
          crone::DesignCroneReset(model.plant, model.design, model.reset);
      const crone::CroneResetDesign b =
          crone::DesignCroneReset(data.plant, data.design, data.reset);
      EXPECT_NEAR(b.nu / a.nu, 1.0, 0.005) << c.name;
      EXPECT_NEAR(b.c0 / a.c0, 1.0, 0.005) << c.name;
      // The margins, looked for inside the measured band only, match the model's there.
      const crone::DesignAnalysis from_data = crone::AnalyzeDesign(b, data.plant);
      EXPECT_TRUE(from_data.measured_band);
      EXPECT_NEAR(from_data.band_rad_s.first, crone::HzToRadS(1.0), 1e-9);
      const crone::Margins m =
          crone::ComputeMargins(crone::OpenLoop(a, model.plant, true), from_data.band_rad_s.first,
                                from_data.band_rad_s.second);
      ASSERT_TRUE(from_data.margins.phase_margin_rad && m.phase_margin_rad) << c.name;
      EXPECT_NEAR(crone::RadToDeg(*from_data.margins.phase_margin_rad),
                  crone::RadToDeg(*m.phase_margin_rad), 0.1)
          << c.name;
      std::cout << c.name << (db ? " (dB)" : "") << ": nu* " << b.nu << " vs " << a.nu << ", C0 "
                << b.c0 << " vs " << a.c0 << "\n";
      fs::remove(file);
    }
  }
}

TEST(DesignFromData, AMassLineIsAtMinus180DegreesNotPlus180) {
  // With its delay the mass's phase is -180.09 deg at 1 Hz, which an analyser prints as +179.91.
  const crone::Zpk mass = crone::Zpk::FromPolynomials({1.0}, {1.0, 0.0, 0.0}, 2.5e-4);
  const fs::path file = Measure(mass, "mass_line", 1.0, 2000.0);
  for (const std::optional<int> integrators : {std::optional<int>(), std::optional<int>(2)}) {
    const crone::FrequencyData d = LoadFrequencyDataCsv(file, integrators);
    EXPECT_NEAR(d.PhaseRad(crone::HzToRadS(1.0)), mass.PhaseRad(crone::HzToRadS(1.0)), 1e-9);
    // (log-frequency interpolation of the delay's phase, which is linear in frequency: 5e-6)
    EXPECT_NEAR(d.PhaseRad(crone::HzToRadS(100.0)), mass.PhaseRad(crone::HzToRadS(100.0)), 1e-4);
  }
  // A declared count is taken at its word (0: the +179.91 deg branch).
  EXPECT_NEAR(LoadFrequencyDataCsv(file, 0).PhaseRad(crone::HzToRadS(1.0)),
              mass.PhaseRad(crone::HzToRadS(1.0)) + 2 * crone::kPi, 1e-9);
  fs::remove(file);
}

TEST(DesignFromData, DataThatDoesNotCoverTheBandIsRefusedNamingBothBands) {
  const crone::Zpk plant = crone::Zpk::FromPolynomials({0.5474}, {0.5718, 0.95, 146.3}, 2.5e-4);
  const fs::path file = Measure(plant, "narrow", 1.0, 100.0);
  try {
    WithPlant("{ frequency_data: " + file.string() + " }");
    FAIL() << "accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("data.yaml: plant.frequency_data " + file.string() +
                                         " covers 1 to 100 Hz; the design needs the plant from "
                                         "10 to 1000 Hz (a decade either side of "
                                         "design.crossover_hz 100)"),
              std::string::npos)
        << e.what();
  }
  fs::remove(file);
}

TEST(DesignFromData, BadColumnsAndCountsAreRefusedNamingTheFile) {
  const fs::path file = fs::temp_directory_path() / "crest_design_from_data_columns.csv";
  std::ofstream(file) << "hz,magnitude,magnitude_db,phase_deg\n1,1,0,0\n2,1,0,0\n";
  try {
    LoadFrequencyDataCsv(file);
    FAIL() << "accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("one of magnitude (linear) or magnitude_db"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(file) << "hz,magnitude,phase_deg\n1,1,0\n2,x,0\n";
  try {
    LoadFrequencyDataCsv(file);
    FAIL() << "accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(
        std::string(e.what()).find(file.string() + ":3: magnitude 'x' is not a finite number"),
        std::string::npos)
        << e.what();
  }
  std::ofstream(file) << "hz,magnitude,phase_deg\n1,1,0\n200,1,0\n";
  try {
    WithPlant("{ frequency_data: " + file.string() + ", integrators: 5 }");
    FAIL() << "accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("integrators = 5 must be in 0..4"), std::string::npos)
        << e.what();
  }
  fs::remove(file);
}

}  // namespace
}  // namespace crest::io
