// Stepped-sine identification of the closed loop in one process (studies::IdentifyInProcess)
// against the loop's analytic response: the discrete controller and the exactly discretised plant
// with its delay. Each analytic piece is first checked against a time-domain run of the same object
// (a second algorithm), then the linear loop (p = 1, fine encoder, no DAC quantisation) is
// identified from 1 Hz to 2.5 kHz and must agree within 0.1 dB and 0.5 deg with coherence > 0.99.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "common/errors.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "crone/sim/discrete_plant.hpp"
#include "crone/sim/harmonics.hpp"
#include "design/controller_design.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"
#include "studies/identification.hpp"

namespace crest::studies {

using namespace components;
using namespace crone;

namespace {

using crone::Complex;
constexpr double kFs = 20000.0;

// Steady-state fundamental ratio out / in of a system driven by sin(2 pi k / period), measured over
// `cycles` periods after `skip` samples.
template <typename StepFn>
Complex MeasuredResponse(StepFn step, int period, int skip, int cycles) {
  std::vector<double> in, out;
  for (int k = 0; k < skip + period * cycles; ++k) {
    const double u = std::sin(2.0 * std::numbers::pi * k / period);
    const double y = step(u);
    if (k >= skip) in.push_back(u), out.push_back(y);
  }
  return crone::SineAmplitude(out, cycles, 1) / crone::SineAmplitude(in, cycles, 1);
}

TEST(DiscretePlantResponse, EqualsTheSimulatedPlantAtWholeAndFractionalDelays) {
  // A well-damped plant (its transient is gone within the skipped samples).
  for (const double delay_samples : {0.0, 5.0, 2.3}) {
    const crone::Zpk plant(9e4, {}, {Complex(-210.0, 214.2), Complex(-210.0, -214.2)},
                           delay_samples / kFs);
    for (const int period : {400, 40, 7}) {
      crone::DiscretePlant sim(plant, 1.0 / kFs);
      const Complex measured = MeasuredResponse(
          [&](double u) {
            const double y = sim.Output();
            sim.Step(u);
            return y;
          },
          period, 20000, 20);
      const Complex analytic = crone::DiscretePlant(plant, 1.0 / kFs)
                                   .FrequencyResponse(2.0 * std::numbers::pi * kFs / period);
      EXPECT_LT(std::abs(measured / analytic - 1.0), 1e-9)
          << "delay " << delay_samples << " samples, period " << period;
    }
  }
}

io::DesignConfig PaperDesign(double p) {
  io::DesignConfig config =
      io::LoadDesignConfig(CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml");
  config.reset.p = p;
  return config;
}

TEST(ControllerLinearResponse, EqualsTheSimulatedControllerForPOne) {
  const design::DesignedController d = design::DesignController(PaperDesign(1.0));
  for (const int period : {2000, 200, 20}) {
    crone::DiscreteResetController c(d.file.controller);
    const Complex measured =
        MeasuredResponse([&](double e) { return c.Step(e); }, period, 60000, 10);
    const Complex analytic =
        crone::LinearResponse(d.file.controller, 2.0 * std::numbers::pi * kFs / period);
    EXPECT_LT(std::abs(measured / analytic - 1.0), 1e-7) << "period " << period;
  }
}

// The loop crest simulates, made linear and exact: p = 1, a 1 fm encoder, no DAC quantisation.
LoopSetup LinearLoop() {
  const io::DesignConfig config = PaperDesign(1.0);
  LoopSetup s;
  s.sample_rate_hz = kFs;
  s.emulator.plant = *config.plant_model;
  s.emulator.encoder_resolution_m = 1e-15;
  s.encoder.resolution_m = 1e-15;
  s.actuator.dac_bits = 0;
  s.actuator.limit = 1e6;
  s.actuator.slew_per_s = 1e12;
  s.controller.controller = design::DesignController(config).file;
  return s;
}

IdentifierParams Grid(double f_min, double f_max, int points) {
  IdentifierParams p;
  p.frequencies_hz = LogGrid(f_min, f_max, points);
  p.amplitude_m = 1e-7;
  p.settle_cycles = 4;
  p.measure_cycles = 4;
  p.settle_s = 0.3;  // the loop's slowest closed-loop modes die out in about 0.1 s
  p.measure_s = 0.02;
  p.start_s = 0.0;
  return p;
}

double Db(Complex v) { return 20.0 * std::log10(std::abs(v)); }
double Deg(Complex v) { return crone::RadToDeg(std::arg(v)); }

// The worst disagreement of measured points with the analytic loop, and the lowest coherence.
struct Agreement {
  double worst_db = 0.0, worst_deg = 0.0, min_coherence = 1.0;
};
Agreement AgainstAnalytic(const std::vector<SteppedSinePoint>& points, const LoopSetup& setup) {
  const auto loop = DiscreteLinearLoop(setup);
  Agreement a;
  for (const auto& pt : points) {
    const Complex l = loop(2.0 * std::numbers::pi * pt.frequency_hz);
    const Complex s = 1.0 / (1.0 + l), t = l / (1.0 + l);
    a.worst_db = std::max({a.worst_db, std::abs(Db(pt.S) - Db(s)), std::abs(Db(pt.T) - Db(t))});
    a.worst_deg = std::max({a.worst_deg, std::abs(Deg(pt.S / s)), std::abs(Deg(pt.T / t))});
    a.min_coherence = std::min(a.min_coherence, pt.coherence);
  }
  return a;
}

TEST(IdentifyInProcess, TheLinearLoopMatchesItsAnalyticSAndTFrom1HzTo2500Hz) {
  const LoopSetup setup = LinearLoop();
  const Identification id = IdentifyInProcess(setup, Grid(1.0, 2500.0, 16));
  ASSERT_EQ(id.points.size(), 16u);
  const auto loop = DiscreteLinearLoop(setup);
  double worst_db = 0.0, worst_deg = 0.0;
  for (const auto& p : id.points) {
    const Complex l = loop(2.0 * std::numbers::pi * p.frequency_hz);
    const Complex s = 1.0 / (1.0 + l), t = l / (1.0 + l);
    worst_db = std::max({worst_db, std::abs(Db(p.S) - Db(s)), std::abs(Db(p.T) - Db(t))});
    worst_deg = std::max({worst_deg, std::abs(Deg(p.S / s)), std::abs(Deg(p.T / t))});
    EXPECT_NEAR(Db(p.S), Db(s), 0.1) << p.frequency_hz << " Hz";
    EXPECT_NEAR(Db(p.T), Db(t), 0.1) << p.frequency_hz << " Hz";
    EXPECT_LT(std::abs(Deg(p.S / s)), 0.5) << p.frequency_hz << " Hz";
    EXPECT_LT(std::abs(Deg(p.T / t)), 0.5) << p.frequency_hz << " Hz";
    EXPECT_GT(p.coherence, 0.99) << p.frequency_hz << " Hz";
    EXPECT_LT(p.y_harmonics[0], 1e-6) << p.frequency_hz << " Hz: a linear loop makes no harmonics";
  }
  std::cout << "linear loop, 16 lines 1 Hz - 2.5 kHz: worst |S|, |T| error " << worst_db
            << " dB, phase " << worst_deg << " deg; excitation " << id.excitation_s << " s\n";
  // Margins from the measured points, against the analytic loop's.
  const LoopMargins m = MarginsFromPoints(id.points);
  ASSERT_TRUE(m.crossover_hz.has_value());
  EXPECT_NEAR(*m.crossover_hz, 100.0, 15.0);  // designed for 100 Hz; 16 points interpolate
  ASSERT_TRUE(m.phase_margin_deg.has_value());
  EXPECT_GT(*m.phase_margin_deg, 30.0);
  EXPECT_GT(m.modulus_margin, 0.3);
}

// The same accuracy from a periodic multisine: every line at once, 6 periods of 1 s (2 discarded).
TEST(IdentifyInProcess, AMultisineMeasuresTheLinearLoopAsWellInAFractionOfTheTime) {
  const LoopSetup setup = LinearLoop();
  IdentifierParams p = Grid(1.0, 2500.0, 16);
  p.method = "multisine";
  p.periods = 6;
  p.discard_periods = 2;
  const Identification id = IdentifyInProcess(setup, p);
  ASSERT_EQ(id.points.size(), 16u);
  EXPECT_DOUBLE_EQ(id.excitation_s, 6.0);
  for (const auto& pt : id.points) EXPECT_GT(pt.coherence, 0.99) << pt.frequency_hz << " Hz";
  const Agreement a = AgainstAnalytic(id.points, setup);
  EXPECT_LT(a.worst_db, 0.1);
  EXPECT_LT(a.worst_deg, 0.5);
  std::cout << "multisine, 16 lines 1 Hz - 2.5 kHz: worst |S|, |T| error " << a.worst_db
            << " dB, phase " << a.worst_deg << " deg; excitation " << id.excitation_s << " s\n";
}

// Logarithmic sweeps 1 Hz - 2.5 kHz over the 16-line grid: three of 20 s, the first discarded.
IdentifierParams ThreeSweeps() {
  IdentifierParams p = Grid(1.0, 2500.0, 16);
  p.method = "sweep";
  p.sweep_s = 20.0;
  p.periods = 3;
  p.discard_periods = 1;
  return p;
}

// The paper's excitation, shortened: logarithmic sweeps 1 Hz - 2.5 kHz back to back (20 s each,
// the first discarded), estimated by exact DFT over the two measured sweeps.
TEST(IdentifyInProcess, ASweepMeasuresTheLinearLoopOverWholeSweeps) {
  const LoopSetup setup = LinearLoop();
  const IdentifierParams p = ThreeSweeps();
  const Identification id = IdentifyInProcess(setup, p);
  ASSERT_EQ(id.points.size(), 16u);
  EXPECT_DOUBLE_EQ(id.excitation_s, 60.0);
  const Agreement a = AgainstAnalytic(id.points, setup);
  std::cout << "sweep, 16 lines 1 Hz - 2.5 kHz: worst |S|, |T| error " << a.worst_db
            << " dB, phase " << a.worst_deg << " deg, min coherence " << a.min_coherence
            << "; excitation " << id.excitation_s << " s\n";
  EXPECT_LT(a.worst_db, 0.1);
  EXPECT_LT(a.worst_deg, 0.5);
  EXPECT_GT(a.min_coherence, 0.99);
}

// The same sweep through Welch's H1 (Hann, half-overlapping 4 s segments), the analyser's way: T is
// right to a few hundredths of a dB everywhere, but S = 1 - T inherits T's relative error divided
// by |S|, so where the loop rejects by 30 dB and more (below about 10 Hz) S is off by tenths of a
// dB to dB: the reason the exact DFT over whole sweeps is crest's default.
TEST(IdentifyInProcess, WelchH1OfASweepGetsTButNotTheDeepPartOfS) {
  const LoopSetup setup = LinearLoop();
  const IdentifierParams p = ThreeSweeps();
  const Identification id = IdentifyInProcess(setup, p, true);
  ASSERT_EQ(id.points.size(), 16u);
  const auto loop = DiscreteLinearLoop(setup);
  double worst_deep_s = 0.0;
  for (const auto& pt : id.points) {
    const Complex l = loop(2.0 * std::numbers::pi * pt.frequency_hz);
    const Complex s = 1.0 / (1.0 + l), t = l / (1.0 + l);
    EXPECT_NEAR(Db(pt.T), Db(t), 0.05) << pt.frequency_hz << " Hz";
    EXPECT_LT(std::abs(Deg(pt.T / t)), 0.1) << pt.frequency_hz << " Hz";
    EXPECT_GT(pt.coherence, 0.99) << pt.frequency_hz << " Hz";
    if (Db(s) > -20.0) {
      EXPECT_NEAR(Db(pt.S), Db(s), 0.1) << pt.frequency_hz << " Hz";
    } else {
      worst_deep_s = std::max(worst_deep_s, std::abs(Db(pt.S) - Db(s)));
    }
  }
  std::cout << "Welch H1 of the sweep: S below -20 dB off by up to " << worst_deep_s << " dB\n";
}

TEST(MultisinePlan, LinesOnDistinctBinsWithSchroederPhasesAndIdenticalPeriods) {
  IdentifierParams p;
  p.method = "multisine";
  p.frequencies_hz = {10.0, 10.2, 31.0,
                      1000.0};  // bins of 10 Hz: 10.2 Hz merges with 10, 31 Hz snaps to 30
  p.amplitude_m = 1e-7;
  p.periods = 3;
  p.discard_periods = 1;
  p.start_s = 0.01;
  const messages::ExcitationPlan plan = ExcitationPlanFor(p, kFs, 7);
  EXPECT_EQ(plan.kind, messages::PlanKind::kMultisine);
  EXPECT_EQ(plan.period_samples, 2000u);
  ASSERT_EQ(plan.lines, 3u);
  EXPECT_EQ(plan.frequency_hz[0], 10.0);
  EXPECT_EQ(plan.frequency_hz[1], 30.0);
  EXPECT_EQ(plan.frequency_hz[2], 1000.0);
  EXPECT_DOUBLE_EQ(plan.phase_rad[2], -std::numbers::pi * 2.0 * 3.0 / 3.0);
  const Excitation e(plan, kFs);
  EXPECT_EQ(e.end_k(), 200u + 3u * 2000u);
  EXPECT_EQ(e.At(199), 0.0);
  EXPECT_EQ(e.At(6200), 0.0);
  for (uint64_t m = 0; m < 2000; m += 13) {
    EXPECT_EQ(e.At(200 + m), e.At(200 + 2000 + m));  // every period the same to the bit
    double direct = 0.0;
    for (int i = 0; i < 3; ++i)
      direct += 1e-7 * std::sin(2.0 * std::numbers::pi * plan.frequency_hz[i] *
                                    static_cast<double>(m) / kFs +
                                plan.phase_rad[i]);
    EXPECT_NEAR(e.At(200 + m), direct,
                1e-20);  // 1e-13 of the amplitude: the direct form rounds its argument
  }
  const auto lines = PlanLines(e, plan);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1].period_samples, 2000);
  EXPECT_EQ(lines[1].cycles_per_segment, 3);
  EXPECT_EQ(lines[1].measure_start_k, 2200u);
  EXPECT_EQ(lines[1].measure_samples, 4000u);
}

// The reset loop of the paper (gamma = 0.5, p = 0.5 and p = 0, 10 nm encoder, 16-bit DAC): the
// stepped-sine fundamental equals the first harmonic of the same closed-loop record extracted
// independently, by a least-squares fit of a sin + b cos + c to each line's measured samples.
TEST(IdentifyInProcess, TheResetLoopFundamentalIsTheFirstHarmonicOfTheClosedLoopRecord) {
  for (const double p_reset : {0.5, 0.0}) {
    const io::DesignConfig config = PaperDesign(p_reset);
    LoopSetup setup;
    setup.sample_rate_hz = kFs;
    setup.emulator.plant = *config.plant_model;
    design::DesignedController designed = design::DesignController(config);
    setup.controller.controller = designed.file;
    // p = 0 is not certified; this is analysis, not a stage.
    setup.controller.allow_uncertified = true;
    IdentifierParams params = Grid(10.0, 1000.0, 5);
    params.amplitude_m = 1e-6;
    setup.identifier = params;
    const messages::ExcitationPlan plan = ExcitationPlanFor(params, kFs, 1);
    const Excitation excitation(plan, kFs);
    std::vector<LoopSample> record;
    SimulateLoop(setup, excitation.end_k(), {}, true, [&](std::span<const LoopSample> b) {
      record.insert(record.end(), b.begin(), b.end());
    });
    const auto lines = PlanLines(excitation, plan);
    const auto points = EstimateSteppedSine(record, lines);
    ASSERT_EQ(points.size(), lines.size());
    for (size_t i = 0; i < lines.size(); ++i) {
      // Normal equations of y ~ a sin(w k) + b cos(w k) + c over the line's measured samples.
      Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
      Eigen::Vector3d aty = Eigen::Vector3d::Zero(), atn = Eigen::Vector3d::Zero();
      for (uint64_t j = 0; j < lines[i].measure_samples; ++j) {
        const LoopSample& smp = record[lines[i].measure_start_k + j];
        const double phase = 2.0 * std::numbers::pi * static_cast<double>(j) /
                             static_cast<double>(lines[i].period_samples);
        const Eigen::Vector3d row(std::sin(phase), std::cos(phase), 1.0);
        ata += row * row.transpose();
        aty += row * smp.y;
        atn += row * smp.n;
      }
      const Eigen::Vector3d fy = ata.ldlt().solve(aty), fn = ata.ldlt().solve(atn);
      // a sin + b cos = |H| sin(. + arg H) with H = a + j b.
      const Complex y1(fy(0), fy(1)), n1(fn(0), fn(1));
      const Complex t = -y1 / n1;
      EXPECT_LT(std::abs(points[i].T / t - 1.0), 1e-9)
          << "p = " << p_reset << ", " << lines[i].frequency_hz << " Hz";
    }
  }
}

// With the 10 nm encoder and 5 nm of sensor noise, the linear loop's T errs, at every line, by no
// more than the random error its coherence predicts for M measured periods (Bendat and Piersol:
// the normalised error of the estimate is sqrt(1 - g^2) / (g sqrt(2 M))), taken at 4 sigma.
TEST(IdentifyInProcess, WithQuantisationAndNoiseTheErrorStaysInsideTheCoherenceBound) {
  LoopSetup setup = LinearLoop();
  setup.emulator.encoder_resolution_m = 1e-8;
  setup.encoder.resolution_m = 1e-8;
  setup.emulator.sensor_noise_m = 5e-9;
  IdentifierParams params = Grid(5.0, 1000.0, 6);
  params.measure_cycles = 20;
  const Identification id = IdentifyInProcess(setup, params);
  ASSERT_EQ(id.points.size(), 6u);
  const auto loop = DiscreteLinearLoop(setup);
  int noisy = 0;
  for (const auto& pt : id.points) {
    const Complex l = loop(2.0 * std::numbers::pi * pt.frequency_hz);
    const Complex t = l / (1.0 + l);
    const double m = static_cast<double>(
        id.lines.at(&pt - id.points.data()).measure_samples /
        static_cast<uint64_t>(id.lines.at(&pt - id.points.data()).period_samples));
    const double g = std::sqrt(pt.coherence);
    const double bound = 4.0 * std::sqrt(1.0 - pt.coherence) / (g * std::sqrt(2.0 * m));
    noisy += pt.coherence < 0.9999;
    EXPECT_LT(std::abs(pt.T / t - 1.0), bound + 1e-6)
        << pt.frequency_hz << " Hz, coherence " << pt.coherence;
  }
  EXPECT_GE(noisy, 2) << "the noise should show in the coherence of some lines";
}

TEST(IdentifyInProcess, ALineAtOrAboveNyquistIsRefusedBeforeAnythingRuns) {
  IdentifierParams p = Grid(100.0, 10000.0, 3);
  try {
    IdentifyInProcess(LinearLoop(), p);
    FAIL() << "a 10 kHz line at 20 kHz was accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("Nyquist"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LogGrid(0.0, 10.0, 5), InvalidSpec);
  EXPECT_THROW(LogGrid(10.0, 5.0, 5), InvalidSpec);
  EXPECT_THROW(LogGrid(1.0, 10.0, 1), InvalidSpec);
}

}  // namespace
}  // namespace crest::studies
