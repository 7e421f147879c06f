// The I/O-free cores of the five components: each against a hand calculation, the live update
// against the controller element updated directly, and every Step free of allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <fstream>
#include <limits>
#include <numbers>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/controller_file.hpp"
#include "studies/in_process_loop.hpp"
#include "support/alloc_counter.hpp"
#include "support/run_command.hpp"

namespace crest::components {

using crone::Excitation;
using crone::LoopSample;

namespace {

constexpr double kFs = 20000.0;

const ControllerParams& TableIController() {
  static const ControllerParams p =
      LoadControllerParams(CREST_SOURCE_DIR "/deploy/params/reset_controller.yaml", kFs);
  return p;
}

TEST(EncoderCore, CountsToMetresWithResolutionOffsetAndDirection) {
  EncoderParams p;
  p.resolution_m = 1e-8;
  EXPECT_EQ(EncoderCore(p).Position(123), 123 * 1e-8);
  p.offset_m = 5e-7;
  p.direction = -1;
  EXPECT_DOUBLE_EQ(EncoderCore(p).Position(123), -123e-8 - 5e-7);
}

TEST(EmulatorCore, CountsAreTheFloorOfPositionOverResolution) {
  EmulatorParams p;
  p.plant = crone::Zpk(1.0, {}, {crone::Complex(0.0, 0.0)});  // an integrator: y = sum of u T
  p.encoder_resolution_m = 1e-8;
  EmulatorCore e(p, kFs);
  EXPECT_EQ(e.Counts(), 0);
  // u = 2.5e-4 per sample: y_k = k * 2.5e-4 / 20000 = k * 1.25e-8 m.
  for (int k = 1; k <= 8; ++k) {
    e.Step(2.5e-4);
    EXPECT_EQ(e.Counts(), static_cast<int64_t>(std::floor(k * 1.25 + 1e-12))) << "k = " << k;
  }
  // Negative positions round down too (floor, not truncation).
  EmulatorCore n(p, kFs);
  n.Step(-2.5e-4);
  EXPECT_EQ(n.Counts(), -2);
}

TEST(EmulatorCore, DisturbanceAndNoiseFollowTheirParameters) {
  EmulatorParams p;
  p.plant = crone::Zpk(1.0, {}, {crone::Complex(0.0, 0.0)});
  p.disturbance.bias = 1.0;  // a constant force: the integrator ramps at 1 m/s
  EmulatorCore e(p, kFs);
  for (int k = 0; k < 20000; ++k) e.Step(0.0);
  EXPECT_NEAR(e.Position(), 1.0, 1e-12);
  p.disturbance.bias = 0.0;
  p.sensor_noise_m = 1e-7;
  EmulatorCore noisy(p, kFs);
  double sum2 = 0.0;
  for (int k = 0; k < 20000; ++k) {
    sum2 += std::pow(static_cast<double>(noisy.Counts()) * 1e-8, 2);
    noisy.Step(0.0);
  }
  EXPECT_NEAR(std::sqrt(sum2 / 20000), 1e-7, 0.05e-7);  // quantised white noise of 100 nm rms
}

using Kind = StageInput::Kind;
using Offered = StageInput::Offered;

TEST(StageInput, TickKAppliesTheCommandOfSampleKMinusDAndNoOther) {
  StageInput stage(2, 4, 0.0, 10.0);
  // Ticks 0 and 1: nothing can have been computed for them yet.
  EXPECT_EQ(stage.Offer(0, 0.5, 0), Offered::kAccepted);
  const StageInput::Choice c0 = stage.Select(0);
  EXPECT_EQ(c0.kind, Kind::kBeforeFirst);
  EXPECT_EQ(c0.value, 0.0);
  EXPECT_EQ(c0.command_k, -1);
  EXPECT_EQ(stage.Offer(1, 0.75, 1), Offered::kAccepted);
  EXPECT_EQ(stage.Select(1).kind, Kind::kBeforeFirst);
  // Tick 2: command 0, not the newer command 1 that is also there.
  const StageInput::Choice c2 = stage.Select(2);
  EXPECT_EQ(c2.kind, Kind::kOnTime);
  EXPECT_EQ(c2.value, 0.5);
  EXPECT_EQ(c2.command_k, 0);
  EXPECT_EQ(stage.Select(3).value, 0.75);
}

TEST(StageInput, AMissHoldsTheValueBeforeAndALateCommandIsNeverApplied) {
  StageInput stage(1, 3, -0.25, 10.0);
  stage.Offer(0, 1.0, 0);
  stage.Select(0);
  EXPECT_EQ(stage.Select(1).value, 1.0);  // command 0 at tick 1
  // Command 1 does not come in time for tick 2: the value before is held, counted.
  const StageInput::Choice miss = stage.Select(2);
  EXPECT_EQ(miss.kind, Kind::kMiss);
  EXPECT_EQ(miss.value, 1.0);
  EXPECT_EQ(miss.command_k, 0);
  // It comes now, at tick 3: after its tick, never applied; command 2 is on time.
  EXPECT_EQ(stage.Offer(1, 2.0, 3), Offered::kLate);
  EXPECT_EQ(stage.Offer(2, 3.0, 3), Offered::kAccepted);
  EXPECT_EQ(stage.Select(3).value, 3.0);
  EXPECT_EQ(stage.counts().misses, 1u);
  EXPECT_EQ(stage.counts().late, 1u);
  EXPECT_EQ(stage.tripped_at(), -1);
}

TEST(StageInput, DeadlinePeriodsMissesInARowLatchTheSafeDriveForGood) {
  StageInput stage(1, 3, -0.25, 10.0);
  stage.Offer(0, 1.0, 0);
  stage.Select(0);
  stage.Select(1);
  EXPECT_EQ(stage.Select(2).kind, Kind::kMiss);
  EXPECT_EQ(stage.Select(3).kind, Kind::kMiss);
  const StageInput::Choice trip = stage.Select(4);  // the third in a row
  EXPECT_EQ(trip.kind, Kind::kSafe);
  EXPECT_EQ(trip.value, -0.25);
  EXPECT_EQ(stage.tripped_at(), 4);
  // Commands keep coming, on time: the safe drive stays.
  for (uint64_t s = 5; s < 50; ++s) {
    EXPECT_EQ(stage.Offer(s - 1, 5.0, s), Offered::kAccepted);
    ASSERT_EQ(stage.Select(s).value, -0.25) << s;
  }
  stage.Latch(Kind::kStop);  // the first cause stays
  EXPECT_EQ(stage.Select(50).kind, Kind::kSafe);
}

TEST(StageInput, ForgedIndicesValuesAndSecondCommandsAreDroppedAndCounted) {
  StageInput stage(2, 4, 0.0, 10.0);
  for (uint64_t s = 0; s < 10; ++s) {
    stage.Offer(s, 0.1 * static_cast<double>(s), s);
    stage.Select(s);
  }
  // At tick 10: an index beyond the stage clock (the attack's 2^64 - 2 among them), no overflow.
  EXPECT_EQ(stage.Offer(std::numeric_limits<uint64_t>::max() - 1, 0.5, 10), Offered::kFuture);
  EXPECT_EQ(stage.Offer(11, 0.5, 10), Offered::kFuture);
  // Finite but beyond the stage's drive range, and not finite: dropped, not clamped.
  EXPECT_EQ(stage.Offer(10, 1e300, 10), Offered::kOutOfRange);
  EXPECT_EQ(stage.Offer(10, 10.000001, 10), Offered::kOutOfRange);
  EXPECT_EQ(stage.Offer(10, std::nan(""), 10), Offered::kOutOfRange);
  // The first command for a sample wins; a second one (another writer) is dropped.
  EXPECT_EQ(stage.Offer(10, 1.0, 10), Offered::kAccepted);
  EXPECT_EQ(stage.Offer(10, -9.0, 10), Offered::kDuplicate);
  // Far in the past: late.
  EXPECT_EQ(stage.Offer(0, 1.0, 10), Offered::kLate);
  const StageInput::Counts n = stage.counts();
  EXPECT_EQ(n.future, 2u);
  EXPECT_EQ(n.out_of_range, 3u);
  EXPECT_EQ(n.duplicates, 1u);
  EXPECT_EQ(n.late, 1u);
  EXPECT_EQ(stage.Select(10).value, 0.1 * 8);  // tick 10 applies command 8, untouched
  stage.Select(11);
  EXPECT_EQ(stage.Select(12).value, 1.0);
}

// Misses that never come in a row still trip the stage: 2 x deadline_periods (8) of them within
// 8 x 4 ticks. One miss in two trips at the 8th miss (tick 15, D = 0); one in five never does: any
// 32 ticks hold at most 7 of its misses (eight span 36 ticks).
TEST(StageInput, InterleavedMissesTripTheWindowedWatchdog) {
  StageInput alternating(0, 4, 0.0, 10.0);
  EXPECT_EQ(alternating.window_ticks(), 32);
  int64_t tripped = -1;
  for (uint64_t s = 0; s < 100 && tripped < 0; ++s) {
    if (s % 2 == 0) alternating.Offer(s, 0.5, s);  // the odd ticks miss
    const StageInput::Choice c = alternating.Select(s);
    if (c.kind == StageInput::Kind::kSafe) tripped = static_cast<int64_t>(s);
  }
  EXPECT_EQ(tripped, 15);
  EXPECT_EQ(alternating.tripped_at(), 15);
  EXPECT_TRUE(alternating.tripped_by_window());
  EXPECT_EQ(alternating.Select(16).value, 0.0);  // latched
  StageInput sparse(0, 4, 0.0, 10.0);
  for (uint64_t s = 0; s < 10000; ++s) {
    if (s % 5 != 4) sparse.Offer(s, 0.5, s);  // one tick in five misses
    ASSERT_NE(sparse.Select(s).kind, StageInput::Kind::kSafe) << s;
  }
  EXPECT_EQ(sparse.tripped_at(), -1);
  // Four in a row after three odd misses (7 in the window, short of 8): the in-a-row watchdog,
  // named as such.
  StageInput stall(0, 4, 0.0, 10.0);
  for (uint64_t s = 0; s < 20; ++s) {
    if (s < 12 && s != 1 && s != 3 && s != 5) stall.Offer(s, 0.5, s);
    stall.Select(s);
  }
  EXPECT_EQ(stall.tripped_at(), 15);
  EXPECT_FALSE(stall.tripped_by_window());
}

TEST(StageInput, OutOfRangeBudgetsAreRefused) {
  EXPECT_THROW(StageInput(-1, 4, 0.0, 10.0), InvalidSpec);
  EXPECT_THROW(StageInput(511, 4, 0.0, 10.0), InvalidSpec);
  EXPECT_THROW(StageInput(2, 0, 0.0, 10.0), InvalidSpec);
  EXPECT_NO_THROW(StageInput(256, 1, 0.0, 10.0));
}

// Issue 35, item 4: the bound on time at the drive limit. n = 2000 commands at the limit in a row
// trip (the 2000th, not the 1999th); so do 2000 within any 4000, not in a row: one command in two
// at the limit trips at the 2000th of them, command 3998 (finding 7: a loop at its limit for 2015
// ticks under interleaved misses); one in three never does (any 4000 hold at most 1334).
TEST(SaturationSupervisor, BoundsTimeAtTheDriveLimitInARowAndWithinAWindow) {
  SaturationSupervisor row(2000);
  EXPECT_EQ(row.window(), 4000u);
  for (uint64_t k = 0; k < 1999; ++k) ASSERT_FALSE(row.Record(k, true)) << k;
  EXPECT_TRUE(row.Record(1999, true));
  EXPECT_FALSE(row.by_window());
  // 1999 at the limit and one free is no run of 2000, but the next at the limit is the 2000th
  // within 4000: the window trips.
  SaturationSupervisor broken(2000);
  for (uint64_t k = 0; k < 2000; ++k) ASSERT_FALSE(broken.Record(k, k != 1999)) << k;
  EXPECT_TRUE(broken.Record(2000, true));
  EXPECT_TRUE(broken.by_window());
  // 1999, then 2001 free, then 1999 again: no 4000 commands hold 2000 at the limit.
  SaturationSupervisor apart(2000);
  for (uint64_t k = 0; k < 5999; ++k) ASSERT_FALSE(apart.Record(k, k < 1999 || k >= 4000)) << k;

  SaturationSupervisor alternating(2000);
  int64_t tripped = -1;
  for (uint64_t k = 0; k < 100000 && tripped < 0; ++k)
    if (alternating.Record(k, k % 2 == 0)) tripped = static_cast<int64_t>(k);
  EXPECT_EQ(tripped, 3998);
  EXPECT_TRUE(alternating.by_window());
  SaturationSupervisor third(2000);
  for (uint64_t k = 0; k < 100000; ++k) ASSERT_FALSE(third.Record(k, k % 3 == 0)) << k;
  SaturationSupervisor off(0);  // saturation_trip_periods 0: never
  for (uint64_t k = 0; k < 10000; ++k) ASSERT_FALSE(off.Record(k, true));
}

TEST(ActuatorCore, SaturatesSlewsAndQuantises) {
  ActuatorParams p;
  p.limit = 1.0;
  p.slew_per_s = 2000.0;  // 0.1 per sample at 20 kHz
  p.dac_bits = 8;
  p.dac_range = 1.28;  // step 0.01
  ActuatorCore a(p, kFs);
  messages::Flags<messages::DriveFlag> flags;
  EXPECT_DOUBLE_EQ(a.Command(0.05, &flags), 0.05);
  EXPECT_EQ(flags, messages::DriveFlag::kValid);
  EXPECT_DOUBLE_EQ(a.Command(5.0, &flags), 0.15);  // slew from 0.05 by 0.1
  EXPECT_EQ(flags, messages::DriveFlag::kValid | messages::DriveFlag::kSaturated |
                       messages::DriveFlag::kSlewLimited);
  for (int i = 0; i < 20; ++i) a.Command(5.0, &flags);
  EXPECT_DOUBLE_EQ(a.Command(5.0, &flags), 1.0);  // at the limit
  EXPECT_EQ(flags, messages::DriveFlag::kValid | messages::DriveFlag::kSaturated);
  ActuatorCore q(
      ActuatorParams{.limit = 10.0, .slew_per_s = 1e12, .dac_bits = 8, .dac_range = 1.28}, kFs);
  EXPECT_DOUBLE_EQ(q.Command(0.123, &flags), 0.12);
  EXPECT_DOUBLE_EQ(q.Command(-0.125, &flags), -0.13);  // halves away from zero
  EXPECT_DOUBLE_EQ(q.Command(7.0, &flags), 1.28);      // the DAC's own range
  EXPECT_DOUBLE_EQ(q.Safe(), 0.0);
  // A limit between two DAC steps (0.055 with steps of 0.01): the command at the limit is the step
  // below it, never the nearest step beyond it, which the stage would refuse as out of its range
  // (a DAC on the stage clock then held and tripped its watchdog 100 ticks later).
  ActuatorCore between(
      ActuatorParams{.limit = 0.055, .slew_per_s = 1e12, .dac_bits = 8, .dac_range = 1.28}, kFs);
  EXPECT_DOUBLE_EQ(between.Command(5.0, &flags), 0.05);
  EXPECT_DOUBLE_EQ(between.Command(-5.0, &flags), -0.05);
  EXPECT_DOUBLE_EQ(between.Command(0.054, &flags), 0.05);
  EXPECT_DOUBLE_EQ(between.Command(0.0549, &flags), 0.05);
  EXPECT_DOUBLE_EQ(between.Command(0.044, &flags), 0.04);  // inside: the nearest step, as before
}

TEST(Excitation, TablesHoldExactlyTheValuesOfTheFormula) {
  messages::ExcitationPlan plan{};
  plan.kind = messages::PlanKind::kSteppedSine;
  plan.start_k = 7;
  plan.amplitude_m = 1e-7;
  plan.lines = 3;
  plan.settle_cycles = 1;
  plan.measure_cycles = 2;
  const double periods[] = {40.0, 1000.0, 80000.0};  // the last is longer than a table holds
  for (int i = 0; i < 3; ++i) {
    plan.frequency_hz[i] = kFs / periods[i];
    plan.amplitude_scale[i] = 1.0 + i;
    plan.phase_rad[i] = 0.1 * i;
  }
  const Excitation x(plan, kFs);
  ASSERT_EQ(x.lines(), 3);
  EXPECT_EQ(x.end_k(), 7u + 3 * (40 + 1000 + 80000));
  EXPECT_EQ(x.At(6), 0.0);
  EXPECT_EQ(x.At(x.end_k()), 0.0);
  for (uint64_t k = 7; k < x.end_k(); k += 13) {
    int i = 0;
    uint64_t start = 7;
    while (i < 2 && k >= start + 3 * static_cast<uint64_t>(periods[i]))
      start += 3 * static_cast<uint64_t>(periods[i++]);
    const int64_t m = static_cast<int64_t>(k - start) % static_cast<int64_t>(periods[i]);
    const double want =
        plan.amplitude_m * plan.amplitude_scale[i] *
        std::sin(crone::kTwoPi * static_cast<double>(m) / periods[i] + plan.phase_rad[i]);
    ASSERT_EQ(x.At(k), want) << "k = " << k;
  }
  plan.frequency_hz[0] = 333.0;  // 60.06 samples per period
  EXPECT_THROW(Excitation(plan, kFs), InvalidSpec);
}

TEST(Excitation, SteppedSinePlanSnapsToWholeSamplePeriods) {
  IdentifierParams p;
  p.frequencies_hz = {333.0, 1000.0};
  const messages::ExcitationPlan plan = SteppedSinePlan(p, kFs, 4);
  EXPECT_EQ(plan.lines, 2u);
  EXPECT_DOUBLE_EQ(plan.frequency_hz[0], kFs / 60.0);
  EXPECT_DOUBLE_EQ(plan.frequency_hz[1], 1000.0);
  EXPECT_EQ(plan.start_k, static_cast<uint64_t>(std::llround(p.start_s * kFs)));
}

TEST(Reference, EachKind) {
  ReferenceParams r;
  r.kind = ReferenceKind::kStep;
  r.amplitude_m = 1e-6;
  r.at_s = 0.001;
  EXPECT_EQ(Reference(r, kFs).At(19), 0.0);
  EXPECT_EQ(Reference(r, kFs).At(20), 1e-6);
  r.kind = ReferenceKind::kSine;
  r.frequency_hz = 10.0;
  r.duration_s = 0.2;
  EXPECT_DOUBLE_EQ(Reference(r, kFs).At(500), 1e-6);  // a quarter period
  EXPECT_EQ(Reference(r, kFs).At(4000), 0.0);         // after duration_s
  r.kind = ReferenceKind::kConstant;
  r.position_m = 3e-6;
  EXPECT_EQ(Reference(r, kFs).At(1000000), 3e-6);
}

// A sine of a whole number of samples per period is tabulated, any other computed directly: both
// are amplitude * sin(2 pi f k / fs) to rounding, in every period.
TEST(Reference, SineTableAndDirectFormAgree) {
  ReferenceParams r;
  r.kind = ReferenceKind::kSine;
  r.amplitude_m = 2e-6;
  for (const double f :
       {10.0, 400.0, 7.3, 0.25}) {  // periods 2000, 50 samples; 7.3 Hz not whole; 0.25 Hz > 65536
    r.frequency_hz = f;
    const Reference ref(r, kFs);
    double worst = 0.0;  // in units of the rounding the direct form itself carries
    for (uint64_t k = 0; k < 300000; k += 7) {
      const double arg = 2.0 * std::numbers::pi * f * static_cast<double>(k) / kFs;
      // The direct form's argument is rounded to an ulp of arg (the table's is exact modulo the
      // period), so the two may differ by about amplitude * arg * 2^-52.
      const double tolerance =
          r.amplitude_m * 4.0 * std::numeric_limits<double>::epsilon() * (1.0 + arg);
      worst = std::max(worst, std::abs(ref.At(k) - r.amplitude_m * std::sin(arg)) / tolerance);
    }
    EXPECT_LT(worst, 1.0) << f << " Hz";
  }
}

TEST(ControllerCore, ALiveUpdateTakesEffectAtItsSampleAndKeepsEveryState) {
  const ControllerParams& p = TableIController();
  ControllerCore core(p, kFs);
  crone::DiscreteResetController direct(p.controller.controller);
  const crone::DiscreteController next =
      crone::WithResetFractions(p.controller.controller, 0.5, 0.25);
  ASSERT_TRUE(core.Schedule(next, 300));
  EXPECT_FALSE(core.Schedule(next, 400)) << "a second update while one is pending";
  for (uint64_t k = 0; k < 1000; ++k) {
    const double y = 1e-8 * std::floor(20.0 * std::sin(0.01 * static_cast<double>(k)));
    if (k == 300) {
      ASSERT_TRUE(direct.UpdateReset(next.reset));
    }
    const LoopSample s = core.Step(k, y);
    ASSERT_EQ(s.u, direct.Step(s.e)) << "k = " << k;
    ASSERT_EQ(s.reset, direct.reset_fired());
  }
  EXPECT_EQ(core.TakeApplied(), std::optional<uint64_t>(300));
  EXPECT_EQ(core.TakeApplied(), std::nullopt);
  EXPECT_EQ(core.current().p, 0.25);
}

TEST(ControllerCore, ANewReferenceTakesEffectAtItsSampleWithoutAllocating) {
  const ControllerParams& p = TableIController();
  ControllerCore core(p, kFs);
  ReferenceParams next;
  next.kind = ReferenceKind::kSine;
  next.amplitude_m = 3e-6;
  next.frequency_hz = 400.0;  // 50 samples a period: tabulated when scheduled, not in Step
  const Reference direct(next, kFs);
  ASSERT_TRUE(core.ScheduleReference(next, 300));
  EXPECT_FALSE(core.Schedule(p.controller.controller, 400)) << "one update pending at a time";
  EXPECT_FALSE(core.ScheduleReference(next, 400));
  const Reference before(p.reference, kFs);
  test::AllocationScope scope;
  for (uint64_t k = 0; k < 1000; ++k) {
    const LoopSample s = core.Step(k, 0.0);
    ASSERT_EQ(s.r, k < 300 ? before.At(k) : direct.At(k)) << "k = " << k;
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(core.TakeApplied(), std::optional<uint64_t>(300));
  EXPECT_EQ(core.reference().amplitude_m, 3e-6);
  EXPECT_TRUE(core.Schedule(p.controller.controller, 2000)) << "the slot is free again";
}

// A live reference is read as the parameter file's is, kept within the supervisor's travel, and
// written back as text that reads back exactly.
TEST(ControllerCore, ReferenceTextReadsBackExactlyAndBadOnesAreNamed) {
  for (const char* text :
       {"{kind: none}", "{kind: constant, position_m: 2.5e-7}",
        "{kind: step, amplitude_m: 1e-6, at_s: 0.1, duration_s: 0.3}",
        "{\"kind\": \"sine\", \"amplitude_m\": 1e-6, \"frequency_hz\": 7.3}",
        "{kind: scan, amplitude_m: 1e-3, cycles: 2, velocity_m_s: 0.01, acceleration_m_s2: 1, "
        "jerk_m_s3: 100, snap_m_s4: 1e5}"}) {
    const ReferenceParams r = ReferenceFromText(text, "test", kFs, 0.01);
    const ReferenceParams back = ReferenceFromText(ReferenceText(r), "test", kFs, 0.01);
    EXPECT_EQ(ReferenceText(back), ReferenceText(r)) << text;
    for (uint64_t k : {0u, 1999u, 2000u, 7777u, 40000u})
      EXPECT_EQ(Reference(back, kFs).At(k), Reference(r, kFs).At(k)) << text << " k = " << k;
  }
  auto refusal = [](const std::string& text) {
    try {
      ReferenceFromText(text, "the scope", kFs, 1e-3);
    } catch (const InvalidSpec& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refusal("{kind: constant, position_m: 0.002}")
                .find("position_m = 0.002 m is beyond the supervisor's travel +-0.001 m"),
            std::string::npos);
  EXPECT_NE(refusal("{kind: sine, amplitude_m: -0.005, frequency_hz: 3}").find("amplitude_m"),
            std::string::npos);
  EXPECT_NE(refusal("{kind: constant, position_m: .nan}").find("position_m"), std::string::npos);
  EXPECT_NE(refusal("{kind: sine, amplitude_m: 1e-6, frequency_hz: 15000}").find("Nyquist"),
            std::string::npos);
  EXPECT_NE(refusal("{kind: ramp}").find("must be none, constant, step, sine or scan"),
            std::string::npos);
  EXPECT_NE(refusal("{kind: constant, position_m: 1e-6, speed: 3}").find("speed"),
            std::string::npos);
  EXPECT_NE(refusal("[1, 2]").find("mapping"), std::string::npos);
  EXPECT_NE(refusal("{kind: constant").find("the scope"), std::string::npos);
}

// Issue 35, item 1 (finding 12: a constant of 69 mm held the drive at its limit for 2000 ticks): a
// reference is bounded by the drive it needs, not only by the travel. The loop's steady-state drive
// for a level r is r / P(0) (C S -> 1 / P where the loop gain is large): the paper's plant
// 0.5474 / (0.5718 s^2 + 0.95 s + 146.3) gives P(0) = 0.5474 / 146.3, closed form. For a sine well
// inside the bandwidth, C S is 1 / P(j w) within |S|: at 2 Hz, |P(j w)| from the same closed form.
TEST(ControllerCore, AReferenceIsBoundedByTheDriveItNeedsAgainstTheClosedForm) {
  const ControllerParams& p = TableIController();
  const double p0 = 0.5474 / 146.3;
  for (const double level : {1e-4, 3e-3, 0.069}) {
    ReferenceParams r;
    r.kind = ReferenceKind::kConstant;
    r.position_m = level;
    EXPECT_NEAR(SteadyDriveOf(r, p.controller), level / p0, 1e-3 * level / p0) << level;
    r.kind = ReferenceKind::kStep;
    r.amplitude_m = -level;
    EXPECT_NEAR(SteadyDriveOf(r, p.controller), level / p0, 1e-3 * level / p0) << level;
  }
  ReferenceParams sine;
  sine.kind = ReferenceKind::kSine;
  sine.amplitude_m = 1e-3;
  sine.frequency_hz = 2.0;
  const double w = crone::HzToRadS(2.0);
  const double p_2hz = 0.5474 / std::abs(std::complex<double>(146.3 - 0.5718 * w * w, 0.95 * w));
  EXPECT_NEAR(SteadyDriveOf(sine, p.controller), 1e-3 / p_2hz, 0.02 * 1e-3 / p_2hz);
  sine.frequency_hz = 12000.0;  // beyond Nyquist: not predicted, the travel alone bounds it
  EXPECT_TRUE(std::isnan(SteadyDriveOf(sine, p.controller)));
  ReferenceParams none;
  EXPECT_EQ(SteadyDriveOf(none, p.controller), 0.0);

  auto refusal = [&](const std::string& text, double limit) {
    try {
      CheckReferenceDrive(ReferenceFromText(text, "the scope", kFs, 1.0), p.controller, limit,
                          "the scope");
    } catch (const InvalidSpec& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // The limit 10 holds 10 P(0) = 37.4 mm; the 69 mm of the finding needs 18.4.
  EXPECT_EQ(refusal("{kind: constant, position_m: 0.069}", 10.0),
            "the scope: reference.position_m = 0.069 m needs a drive of " +
                FormatNumber(SteadyDriveOf(
                    ReferenceFromText("{kind: constant, position_m: 0.069}", "t", kFs, 1.0),
                    p.controller)) +
                " in the steady state, beyond the actuator's limit 10: the stage would follow it "
                "saturated (at most 0.03741684235 m here)");
  EXPECT_EQ(refusal("{kind: constant, position_m: 0.037}", 10.0), "accepted");
  EXPECT_EQ(refusal("{kind: constant, position_m: 0.069}", 0.0), "accepted") << "no actuator";
  EXPECT_NE(refusal("{kind: sine, amplitude_m: 0.2, frequency_hz: 2}", 10.0)
                .find("reference.amplitude_m = 0.2 m at 2 Hz needs a drive of "),
            std::string::npos);
  // A controller file without its plant (no basis): nothing to predict with, the travel alone.
  ControllerParams bare = p;
  bare.controller.basis.reset();
  EXPECT_TRUE(std::isnan(SteadyDriveOf(
      ReferenceFromText("{kind: constant, position_m: 0.069}", "t", kFs, 1.0), bare.controller)));
}

// Issue 35, finding 2: a live controller file was believed on its "certified: true" label; the
// same sign-flipped file that crest launch refuses with exit 3 moved the stage 37.5 mm. It is now
// checked as at launch, and only a file certified on the running controller's loop is taken.
TEST(ControllerCore, ALiveControllerFileIsCheckedAsAtLaunchNeverBelievedOnItsLabel) {
  const io::ControllerFile& running = TableIController().controller;
  const nlohmann::json good = io::ControllerToJson(running);
  const auto decide = [&](const nlohmann::json& j, bool allow = false) {
    return DecideFileUpdate(running, j.dump(), "configuration 7", allow);
  };
  const UpdateDecision same = decide(good);
  EXPECT_TRUE(same.accepted) << same.reason;
  EXPECT_FALSE(same.uncertified);

  nlohmann::json flipped = good;  // the attack: the gain's sign flipped, the certificate kept
  flipped["nonreset"]["gain"] = -good["nonreset"]["gain"].get<double>();
  const UpdateDecision refused = decide(flipped);
  EXPECT_FALSE(refused.accepted);
  EXPECT_EQ(refused.reason.rfind("the new controller file is refused: its certificate does not "
                                 "verify: nonreset.gain is -",
                                 0),
            0u)
      << refused.reason;
  // Allowed uncertified (--allow-uncertified): taken, and said to be uncertified.
  const UpdateDecision allowed = decide(flipped, true);
  EXPECT_TRUE(allowed.accepted);
  EXPECT_TRUE(allowed.uncertified);

  nlohmann::json unlabelled = good;
  unlabelled["certificate"] = nullptr;
  EXPECT_EQ(decide(unlabelled).reason,
            "the new controller file is refused: it is not certified (no certificate)");

  nlohmann::json rate = good;
  rate["sample_rate_hz"] = 10000.0;
  EXPECT_EQ(decide(rate).reason,
            "the new controller file is refused: it is discretised at 10000 Hz, the loop runs at "
            "20000 Hz");

  nlohmann::json budget = good;
  budget["designed_for"]["latency_budget_samples"] = 3;
  EXPECT_NE(decide(budget).reason.find("designed for a latency budget of 3 samples, the loop "
                                       "runs with 0"),
            std::string::npos)
      << decide(budget).reason;

  // Certified, and it verifies, but on a stage with another delay than the running loop's.
  nlohmann::json other = good;
  other["certification_basis"]["plant"]["delay_s"] = 1e-4;
  const UpdateDecision elsewhere = decide(other);
  EXPECT_FALSE(elsewhere.accepted);
  EXPECT_NE(elsewhere.reason.find("refused"), std::string::npos) << elsewhere.reason;

  // Not a controller file at all: named, not thrown past the controller.
  EXPECT_THROW(DecideFileUpdate(running, "{\"x\": 1}", "configuration 8", false), InvalidSpec);
}

TEST(ControllerCore, AnUpdateOfAnotherStructureIsRefused) {
  const ControllerParams& p = TableIController();
  ControllerCore core(p, kFs);
  crone::DiscreteController other = p.controller.controller;
  other.nonreset.sections.pop_back();
  EXPECT_THROW(core.Schedule(other, 10), InvalidSpec);
  EXPECT_TRUE(core.Schedule(p.controller.controller, 10)) << "the refused one left nothing pending";
}

TEST(Cores, EveryStepIsAllocationFree) {
  const ControllerParams& p = TableIController();
  ControllerCore controller(p, kFs);
  IdentifierParams ip;
  ip.start_s = 0.0;
  ASSERT_TRUE(controller.SetExcitation(SteppedSinePlan(ip, kFs, 1)));
  ASSERT_TRUE(
      controller.Schedule(crone::WithResetFractions(p.controller.controller, 0.5, 0.75), 50));
  EmulatorParams ep = LoadEmulatorParams(CREST_SOURCE_DIR "/deploy/params/plant_emulator.yaml");
  ep.sensor_noise_m = 1e-9;
  ep.disturbance.amplitude = 0.01;
  ep.disturbance.frequency_hz = 3.0;
  EmulatorCore emulator(ep, kFs);
  const EncoderCore encoder(
      LoadEncoderParams(CREST_SOURCE_DIR "/deploy/params/encoder_acquisition.yaml"));
  ActuatorCore actuator(LoadActuatorParams(CREST_SOURCE_DIR "/deploy/params/actuator_output.yaml"),
                        kFs);
  StageInput stage(2, 4, 0.0, 10.0);
  test::AllocationScope scope;
  for (uint64_t k = 0; k < 5000; ++k) {
    const LoopSample s = controller.Step(k, encoder.Position(emulator.Counts()));
    messages::Flags<messages::DriveFlag> flags;
    stage.Offer(k, actuator.Command(s.u, &flags), k);
    emulator.Step(stage.Select(k).value);
  }
  EXPECT_EQ(scope.allocations(), 0u) << "the excitation swap, the controller swap and every step";
  EXPECT_TRUE(controller.TakeApplied().has_value());
}

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(Params, UnknownKeysAndBadValuesNameTheFileAndKey) {
  const std::string dir = test::TempDir("loop_params");
  Write(dir + "/actuator.yaml", "device: sim\nlimit: 10\nslew: 5\n");
  try {
    LoadActuatorParams(dir + "/actuator.yaml");
    FAIL() << "unknown key accepted";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("actuator.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("slew"), std::string::npos) << e.what();
  }
  Write(dir + "/encoder.yaml", "resolution_m: -1e-8\n");
  EXPECT_THROW(LoadEncoderParams(dir + "/encoder.yaml"), InvalidSpec);
  Write(dir + "/encoder.yaml", "direction: 2\n");
  EXPECT_THROW(LoadEncoderParams(dir + "/encoder.yaml"), InvalidSpec);
  Write(dir + "/identifier.yaml", "frequencies_hz: [10, .nan]\n");
  EXPECT_THROW(LoadIdentifierParams(dir + "/identifier.yaml"), InvalidSpec);
  EXPECT_THROW(LoadEmulatorParams(dir + "/missing.yaml"), InvalidSpec);
}

TEST(Params, AmplitudesAndLimitsOutsideTheirRangesAreRefused) {
  const std::string dir = test::TempDir("param_ranges");
  const auto error = [](auto&& load) -> std::string {
    try {
      load();
    } catch (const InvalidSpec& e) {
      return e.what();
    }
    return "accepted";
  };
  // limit beyond the DAC's range, and dac_bits 0 no longer lifting the clamp.
  Write(dir + "/actuator.yaml", "limit: 1e300\ndac_bits: 0\n");
  EXPECT_NE(error([&] {
              LoadActuatorParams(dir + "/actuator.yaml");
            }).find("actuator.yaml:1: limit = 1e+300 must be within dac_range (10)"),
            std::string::npos);
  ActuatorParams p;
  p.dac_bits = 0;
  ActuatorCore core(p, 20000.0);
  EXPECT_EQ(core.Command(1e300, nullptr), 10.0);
  Write(dir + "/emulator.yaml", "plant_from_design: " CREST_SOURCE_DIR
                                "/deploy/designs/paper_table1.yaml\ninitial_position_m: 5\n");
  EXPECT_NE(error([&] {
              LoadEmulatorParams(dir + "/emulator.yaml");
            }).find("initial_position_m must be within +-1 m"),
            std::string::npos);
  Write(dir + "/identifier.yaml", "amplitude_m: 1e300\n");
  EXPECT_NE(error([&] {
              LoadIdentifierParams(dir + "/identifier.yaml");
            }).find("amplitude_m must be in (0, 1] m"),
            std::string::npos);
  for (const char* outside : {"../../x.csv", "/tmp/x.csv", "a/../../x.csv", ""}) {
    Write(dir + "/identifier.yaml", std::string("output: \"") + outside + "\"\n");
    EXPECT_NE(error([&] {
                LoadIdentifierParams(dir + "/identifier.yaml");
              }).find("must be a relative path inside the run folder"),
              std::string::npos)
        << outside;
  }
  Write(dir + "/controller.yaml", "controller: { design: " CREST_SOURCE_DIR
                                  "/deploy/designs/paper_table1.yaml }\nreference: { kind: sine, "
                                  "amplitude_m: 1e300, frequency_hz: 10 }\n");
  EXPECT_NE(error([&] {
              LoadControllerParams(dir + "/controller.yaml", 20000.0);
            }).find("reference.amplitude_m = 1e+300 must be within +-1 m"),
            std::string::npos);
}

// Per-line amplitudes (crest identify --amplitude-m auto): one scale per frequency in (0, 1], for
// the stepped sine, read back as written, and each line's amplitude in the plan.
TEST(Params, IdentifierAmplitudeScalesAreOnePerLineInRangeAndReachThePlan) {
  const std::string dir = test::TempDir("amplitude_scales");
  const auto error = [&](const std::string& text) -> std::string {
    Write(dir + "/identifier.yaml", text);
    try {
      LoadIdentifierParams(dir + "/identifier.yaml");
    } catch (const InvalidSpec& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_NE(error("frequencies_hz: [10, 20]\namplitude_scales: [1]\n")
                .find("identifier.yaml:2: amplitude_scales needs one scale per frequency (2)"),
            std::string::npos);
  EXPECT_NE(error("frequencies_hz: [10, 20]\namplitude_scales: [1, 1.5]\n")
                .find("amplitude_scales entries must be in (0, 1]"),
            std::string::npos);
  EXPECT_NE(error("method: multisine\nfrequencies_hz: [10, 20]\namplitude_scales: [1, 0.5]\n")
                .find("amplitude_scales are for method stepped only"),
            std::string::npos);
  IdentifierParams p;
  p.frequencies_hz = {10.0, 20.0, 40.0};
  p.amplitude_m = 2e-6;
  p.amplitude_scales = {1.0, 0.25, 0.123456789012345678};
  Write(dir + "/identifier.yaml", IdentifierParamsYaml(p));
  const IdentifierParams back = LoadIdentifierParams(dir + "/identifier.yaml");
  EXPECT_EQ(back.amplitude_scales, p.amplitude_scales);
  const messages::ExcitationPlan plan = ExcitationPlanFor(back, 20000.0, 1);
  EXPECT_EQ(plan.amplitude_scale[1], 0.25);
  EXPECT_EQ(plan.amplitude_m * plan.amplitude_scale[2], 2e-6 * 0.123456789012345678);
}

}  // namespace
}  // namespace crest::components
