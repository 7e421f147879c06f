// A stage through a driver library (tests/plugins: an encoder and a DAC on one sample clock, the
// paper's plant behind them, no plant emulator), as a lab's hardware is: its clock thread made
// through the driver API at the deployment's priority, its options checked by the driver before
// anything starts and named as file:line:key, and the whole workflow on it: identify on the wall
// clock, design from plant.csv, certify with the delay, launch, report. In realtime_test (SERIAL).
// Domains 71 to 74.
#include "support/driver_stage.hpp"

#include <gtest/gtest.h>
#include <sched.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

namespace fs = std::filesystem;
using crest::test::ClockedStage;
using crest::test::Crest;
using crest::test::kDeploy;
using crest::test::Text;

// Fields 40 (rt_priority) and 41 (policy) of /proc/PID/task/TID/stat, after the command name.
std::pair<long, long> PriorityAndPolicy(const fs::path& task) {
  const std::string stat = Text((task / "stat").string());
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));  // field 3 on
  std::string value;
  long priority = -1, policy = -1;
  for (int field = 3; rest >> value; ++field) {
    if (field == 40) priority = std::stol(value);
    if (field == 41) policy = std::stol(value);
  }
  return {priority, policy};
}

// The threads of process pid named `name` (/proc/PID/task/*/comm).
std::vector<fs::path> ThreadsNamed(pid_t pid, const std::string& name) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& task : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec))
    if (Text((task.path() / "comm").string()) == name + "\n") found.push_back(task.path());
  return found;
}

// The driver's sample clock is part of the loop: made through ctx.realtime_threads() it runs at the
// deployment's SCHED_FIFO priority (80, local-realtime.yaml), as /proc sees it while the run goes,
// beside the rate loop at the same priority. The run, at the deployment's own watchdog (200
// periods) and deadline (100 ticks), does not trip. Before, a driver's own std::thread ran at
// normal priority and the first hardware runs tripped ("watchdog: no command for 1 ms").
TEST(DriverStage, ItsClockThreadRunsAtTheDeploymentsPriorityAndTheRunDoesNotTrip) {
  const std::string dir = crest::test::TempDir("driver_priority");
  const std::string deploy = ClockedStage(dir);
  const auto probe = Crest("launch " + deploy + " --domain 71 --duration-s 0.1 --json --run-dir " +
                           dir + "/probe");
  if (probe.out.find("SCHED_FIFO priority 80 not permitted") != std::string::npos)
    GTEST_SKIP() << "SCHED_FIFO is not permitted here: " << probe.out;
  ASSERT_EQ(probe.exit_code, 0) << probe.out;
  const pid_t stage = crest::test::StartRealtimeRun(dir, 71, "stage", 3.0, "", deploy);
  ASSERT_GT(stage, 0) << Text(dir + "/out");
  const std::vector<fs::path> clock = ThreadsNamed(stage, "stage clock");
  const std::vector<fs::path> loop = ThreadsNamed(stage, "rate loop");
  ASSERT_EQ(clock.size(), 1u) << "the driver's clock thread, by the name it gave crest";
  ASSERT_EQ(loop.size(), 1u);
  EXPECT_EQ(PriorityAndPolicy(clock[0]), std::make_pair(80L, static_cast<long>(SCHED_FIFO)));
  EXPECT_EQ(PriorityAndPolicy(loop[0]), std::make_pair(80L, static_cast<long>(SCHED_FIFO)));
  EXPECT_EQ(crest::test::WaitForExitCode(dir), "0\n") << Text(dir + "/out");
  const std::string out = Text(dir + "/out");
  EXPECT_NE(out.find("thread stage clock: SCHED_FIFO priority 80"), std::string::npos) << out;
  EXPECT_EQ(out.find("watchdog"), std::string::npos) << out;
}

// Where SCHED_FIFO is not permitted (here: root without CAP_SYS_NICE, setpriv), crest launch of the
// realtime example says so before the run, keeps it in the summary, and the run goes on at normal
// priority (each process says the same in its log).
TEST(DriverStage, APriorityThisHostRefusesIsAWarningAndTheRunGoesOn) {
  const std::string dir = crest::test::TempDir("priority_refused");
  const std::string deploy = crest::test::TolerantRealtime(dir);
  const auto r = crest::test::RunCommandSplit(
      "setpriv --bounding-set=-sys_nice " CREST_EXECUTABLE " launch " + deploy +
      " --domain 77 --duration-s 0.5 --json --run-dir " + dir);
  if (r.err.find("setpriv:") != std::string::npos) GTEST_SKIP() << "no setpriv here: " << r.err;
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string warning =
      "realtime: SCHED_FIFO priority 80 not permitted (Operation not permitted): the loop runs at "
      "normal priority";
  EXPECT_NE(r.err.find("crest launch: warning: " + warning), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("rate loop: SCHED_FIFO priority 80 not permitted"), std::string::npos)
      << r.err;
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  ASSERT_FALSE(j["warnings"].empty());
  EXPECT_EQ(j["warnings"][0].get<std::string>().rfind(warning, 0), 0u) << j["warnings"];
  EXPECT_EQ(j["recorded"], 2000);
}

// deploy/hardware.yaml with the test driver's stage in place of a lab's: the loop in one process at
// 20 kHz, the driver's clock thread and the rate loop at the file's SCHED_FIFO 80, the actuator's
// default watchdog of 10 periods (0.5 ms). 5 s without a trip. Before (priority 0, the driver's own
// std::thread) the issue's first hardware runs tripped at once ("watchdog: no command for 1 ms
// after sample 42"). Where this VM itself stalls a thread of the loop beyond 0.5 ms (the clock
// thread once 1.27 ms, with the rate loop on the other core on time) the test says so and skips:
// most runs here have no such stall, and then no trip.
TEST(DriverStage, TheHardwareExampleDoesNotTripWithItsDefaultWatchdog) {
  const std::string dir = crest::test::TempDir("driver_hardware");
  std::string encoder = Text(kDeploy + "/params/hardware/encoder_acquisition.yaml");
  std::string dac = Text(kDeploy + "/params/hardware/actuator_output.yaml");
  for (std::string* file : {&encoder, &dac}) {
    const std::string library = "library: /opt/lab/lib/libstage_io.so";
    file->replace(file->find(library), library.size(), "library: " CREST_TEST_DRIVER);
  }
  encoder.replace(encoder.find("name: stage_encoder"), 19, "name: test_clocked_encoder");
  encoder.replace(encoder.find("options: {}"), 11,
                  "options: { stage: " + kDeploy + "/params/plant_emulator.yaml }");
  dac.replace(dac.find("name: stage_dac"), 15, "name: test_clocked_dac");
  ASSERT_NE(dac.find("watchdog_periods: 10 "), std::string::npos) << "the default, as shipped";
  std::ofstream(dir + "/encoder.yaml") << encoder;
  std::ofstream(dir + "/dac.yaml") << dac;
  const std::string deploy =
      crest::test::Variant("hardware.yaml", dir + "/hardware.yaml",
                           {{"params/hardware/encoder_acquisition.yaml", dir + "/encoder.yaml"},
                            {"params/hardware/actuator_output.yaml", dir + "/dac.yaml"}});
  const auto r = Crest("launch " + deploy + " --domain 76 --duration-s 5 --run-dir " + dir);
  if (r.out.find("SCHED_FIFO priority 80 not permitted") != std::string::npos)
    GTEST_SKIP() << "SCHED_FIFO is not permitted here: " << r.out;
  // The loop's own rate loop says how late this host woke it. A host that stalled a SCHED_FIFO 80
  // thread for longer than the watchdog (this non-PREEMPT_RT VM does, a few ms now and then, as
  // cyclictest shows) trips any watchdog that short: that is the host, and a tuned stage PC is what
  // the default is for (deploy/README.md, "Tuning a real-time host").
  // (The loop process's rate loop ticks the actuator's watchdog at 1 kHz; the encoder's clock
  // thread runs the loop at 20 kHz.)
  const size_t at = r.out.find("[crest:loop] info: rate loop at ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const size_t max_at = r.out.find(", max ", at);
  ASSERT_NE(max_at, std::string::npos) << r.out;
  double max_late_us = std::stod(r.out.substr(max_at + 6));
  // And how late the stage's clock thread (SCHED_FIFO 80 through crest) served each tick.
  // (dac_record.csv.partial when the run tripped: the record of a run cut short is not whole.)
  for (const auto& tick :
       crest::test::Csv(dir + (fs::exists(dir + "/dac_record.csv") ? "/dac_record.csv"
                                                                   : "/dac_record.csv.partial")))
    max_late_us = std::max(max_late_us, std::stod(tick[1]));
  if (r.exit_code != 0 && max_late_us > 500.0)
    GTEST_SKIP() << "this host woke a SCHED_FIFO 80 thread of the loop " << max_late_us
                 << " us late, beyond the 0.5 ms watchdog: " << r.out.substr(r.out.find("FAILED"));
  EXPECT_EQ(r.exit_code, 0) << "tripped though no wake-up was later than " << max_late_us << " us\n"
                            << r.out;
  EXPECT_NE(r.out.find("100000 of 100000 samples"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("watchdog"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("thread stage clock: SCHED_FIFO priority 80"), std::string::npos) << r.out;
}

// What a driver refuses in its options is refused before any process starts, as the file, line
// and key: by its factory (an unknown key) or by its CheckOptions entry (a stage file that is not
// there). What only Open finds (the stage file's own typo) fails the process, and the launch
// summary says why, not only "exit status 2". Before: "process loop died before the run finished
// (exit status 2)", the cause only in a log line.
TEST(DriverStage, AnOptionTheDriverRefusesIsNamedInTheSummaryAsFileLineAndKey) {
  const std::string dir = crest::test::TempDir("driver_options");
  const std::string deploy = ClockedStage(dir);
  const std::string good = Text(dir + "/encoder.yaml");
  const std::string stage_option =
      "  options: { stage: " + kDeploy + "/params/plant_emulator.yaml }";
  ASSERT_NE(good.find(stage_option), std::string::npos) << good;
  const auto with_options = [&](const std::string& options) {
    std::string text = good;
    text.replace(text.find(stage_option), stage_option.size(), "  options: " + options);
    std::ofstream(dir + "/encoder.yaml") << text;
  };
  const auto launch = [&] {
    return Crest("launch " + deploy + " --domain 72 --duration-s 0.2 --run-dir " + dir +
                 "/run --force");
  };
  with_options("{ stage: " + kDeploy + "/params/plant_emulator.yaml, mass_kgg: 2.5 }");
  auto r = launch();
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(dir + "/encoder.yaml:4: unknown key driver.options.mass_kgg"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("configured"), std::string::npos) << "a process started\n" << r.out;
  with_options("{ stage: " + dir + "/no_such_stage.yaml }");
  r = launch();
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(dir + "/encoder.yaml:4: driver.options.stage: " + dir +
                       "/no_such_stage.yaml does not exist"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("configured"), std::string::npos) << "a process started\n" << r.out;
  // The stage file is there but wrong: only the driver's Open reads it.
  std::ofstream(dir + "/typo_stage.yaml")
      << "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }\n"
      << "encoder_resolutoin_m: 1.0e-8\n";
  with_options("{ stage: " + dir + "/typo_stage.yaml }");
  r = launch();
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("FAILED: process stage could not start (exit status 2): " + dir +
                       "/typo_stage.yaml:2: unknown key encoder_resolutoin_m"),
            std::string::npos)
      << r.out;
  const auto json = crest::test::CrestSplit("launch " + deploy +
                                            " --domain 72 --duration-s 0.2 --json --run-dir " +
                                            dir + "/run --force");
  const auto summary = nlohmann::json::parse(json.out, nullptr, false);
  ASSERT_TRUE(summary.is_object()) << json.out << json.err;
  EXPECT_NE(summary["failure"].get<std::string>().find(
                "typo_stage.yaml:2: unknown key encoder_resolutoin_m"),
            std::string::npos)
      << summary["failure"];
}

// A stage weaker than the model its controller was designed on (a tenth of the gain): the checks
// before the run pass the excitation (on the model it needs a third of the drive limit), the stage
// needs ten times that, and the identifier stops the excitation as soon as the drive nears the
// limit (crone::Overdrive), failing the run with the sample and the line named; the loop records no
// excitation from shortly after that sample on. (The stage then goes safe as at every failure: the
// other processes are stopped after the grace, the actuator writing its safe value.)
TEST(DriverStage, AnExcitationThatDrivesTheStageToItsLimitIsStoppedWhileItRuns) {
  const std::string dir = crest::test::TempDir("driver_overdrive");
  std::ofstream(dir + "/weak_stage.yaml")
      << "plant: { numerator: [0.05474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }\n"
      << "encoder_resolution_m: 1.0e-8\n";
  const std::string stage = ClockedStage(dir);
  std::string dac = Text(dir + "/dac.yaml");  // the clocked DAC, with a limit of 0.05
  dac.replace(dac.find("limit: 10.0"), 11, "limit: 0.05");
  std::ofstream(dir + "/dac.yaml") << dac;
  std::string encoder = Text(dir + "/encoder.yaml");
  const std::string paper = kDeploy + "/params/plant_emulator.yaml";
  encoder.replace(encoder.find(paper), paper.size(), dir + "/weak_stage.yaml");
  std::ofstream(dir + "/encoder.yaml") << encoder;
  const auto r = Crest("identify " + stage +
                       " --f-min-hz 3 --f-max-hz 5 --points 2 --settle-s 0.2 --cycles 4 "
                       "--amplitude-m 2e-5 --domain 75 --out " +
                       dir + "/id");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("frequency_identifier failed: the drive reached "), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("(the actuator's limit is 0.05) at sample "), std::string::npos) << r.out;
  // (3 Hz on the --f-min-hz 3 grid: crone::LogGrid's 3.000750188 Hz, the line whose whole periods
  // fit.)
  EXPECT_NE(r.out.find(", while settling to the line at 3.000750188 Hz: the excitation is stopped"),
            std::string::npos)
      << r.out;
  // Where the drive first came within 5 % of the limit during the excitation (the tracking burst
  // before it needs the limit too, on this stage), and where the excitation ended.
  const auto plan = nlohmann::json::parse(Text(dir + "/id/identifier_raw_plan.json"));
  const long long start_k = plan["start_k"].get<long long>();
  // Records of a run cut short keep their .partial names (issue 35, item 3): the identifier's raw
  // record and the clocked DAC's, as the launcher's loop record.
  for (const char* file : {"/id/identifier_raw.csv", "/id/dac_record.csv", "/id/loop.csv"}) {
    EXPECT_FALSE(fs::exists(dir + file)) << file;
    EXPECT_TRUE(fs::exists(dir + file + std::string(".partial"))) << file;
  }
  const auto rows = crest::test::Csv(dir + "/id/loop.csv.partial");
  ASSERT_FALSE(rows.empty());
  long long over = -1, last_n = -1;
  for (const auto& row : rows) {
    const long long k = std::stoll(row[0]);
    if (k >= start_k && over < 0 && std::abs(std::stod(row[6])) >= 0.95 * 0.05) over = k;  // u
    if (std::stod(row[4]) != 0.0) last_n = k;                                              // n
  }
  ASSERT_GT(over, 0) << "the drive never neared the limit";
  EXPECT_NE(r.out.find("at sample " + std::to_string(over) + ","), std::string::npos) << r.out;
  // The identifier sees the loop in blocks of 100 samples (25 ms) and polls every 10 ms: the
  // controller's next step after its plan of none has no excitation.
  EXPECT_GE(last_n, over);
  EXPECT_LT(last_n - over, 400) << "excitation went on for " << (last_n - over) << " samples";
  std::cout << "the drive neared its limit at sample " << over << "; the last excited sample was "
            << last_n << " (" << static_cast<double>(last_n - over) / 4.0 << " ms later)\n";
}

// The whole workflow on the driver's stage, nothing edited by hand between the steps: the files
// each step writes are the next one's input.
//   1. crest identify of the realtime deployment, the amplitude chosen by the pre-scan: the plant
//      from the DAC's record, the stage's exact sampled response within 0.5 dB and 3 deg, under the
//      shipped reset controller (p = 0.8).
//   2. A design config from plant.csv (the delay in the data: the stage's 250 us and the hold's
//      half sample), as deploy/designs/realtime_4khz.yaml designs: crest design from the data.
//   3. crest stability certifies it on the data with the loop's delay.
//   4. crest launch of it on the stage: certified on the measurement, no trip.
//   5. crest report of the run.
TEST(DriverStage, IdentifyDesignCertifyLaunchAndReportWithNothingEditedInBetween) {
  const std::string dir = crest::test::TempDir("driver_workflow");
  const std::string stage = ClockedStage(dir);
  // 1.
  const auto id = Crest("identify " + stage +
                        " --f-min-hz 4 --f-max-hz 600 --points 12 --settle-s 0.3 --cycles 8 "
                        "--amplitude-m auto --domain 73 --out " +
                        dir + "/id");
  ASSERT_EQ(id.exit_code, 0) << id.out;
  const auto j = nlohmann::json::parse(Text(dir + "/id/identification.json"));
  EXPECT_EQ(j["mode"], "realtime");
  EXPECT_EQ(j["plant_from"], "the stage record: Y over the drive the stage applied");
  EXPECT_EQ(j["stage_record"], dir + "/id/dac_record.csv");
  const auto [db, deg, lines] =
      crest::test::AgainstPlant(dir + "/id/plant.csv", crest::test::PaperStage(4000.0));
  EXPECT_EQ(lines + j["dropped_lines"].size(), 12u);
  EXPECT_GE(lines, 10u) << j["dropped_lines"];
  EXPECT_LT(db, 0.5);
  EXPECT_LT(deg, 3.0);
  // 2.
  std::string design = Text(kDeploy + "/designs/realtime_4khz.yaml");
  const std::string model =
      "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }";
  ASSERT_NE(design.find(model), std::string::npos);
  design.replace(design.find(model), model.size(),
                 "plant: { frequency_data: " + dir + "/id/plant.csv, delay_s: 3.75e-4 }");
  std::ofstream(dir + "/data_design.yaml") << design;
  const auto d = Crest("design " + dir + "/data_design.yaml --json");
  ASSERT_EQ(d.exit_code, 0) << d.out;
  const auto dj = nlohmann::json::parse(d.out.substr(d.out.find('{')));
  EXPECT_TRUE(dj["analysis_band_hz"]["within_measured_data"].get<bool>()) << dj["analysis_band_hz"];
  EXPECT_NEAR(dj["open_loop"]["crossover_hz"].get<double>(), 50.0, 2.0);
  // 3.
  const auto cert = Crest("stability " + dir + "/data_design.yaml --json");
  ASSERT_EQ(cert.exit_code, 0) << cert.out;
  const auto cj = nlohmann::json::parse(cert.out.substr(cert.out.find('{')));
  EXPECT_TRUE(cj["certified"].get<bool>()) << cj.dump(2);
  EXPECT_EQ(cj["scope"]["plant"].get<std::string>().rfind("measured: ", 0), 0u) << cj["scope"];
  // 4.
  std::ofstream(dir + "/data_controller.yaml")
      << "controller: { design: " << dir << "/data_design.yaml }\n"
      << "reference: { kind: sine, amplitude_m: 1.0e-6, frequency_hz: 10, duration_s: 0.2 }\n"
      << "loop_signals_block: 100\n";
  const std::string deploy =
      ClockedStage(dir, {{"reset_controller: params/realtime/certified_reset_controller.yaml",
                          "reset_controller: " + dir + "/data_controller.yaml"}});
  const auto run = Crest("launch " + deploy + " --domain 74 --duration-s 2 --record " + dir +
                         "/run/loop.csv --run-dir " + dir + "/run");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(
      run.out.find("frequency-domain H_beta on the plant measured in " + dir + "/id/plant.csv"),
      std::string::npos)
      << run.out;
  EXPECT_EQ(run.out.find("uncertified"), std::string::npos) << run.out;
  // 5.
  const auto report = Crest("report " + deploy + " --run-dir " + dir + "/run");
  ASSERT_EQ(report.exit_code, 0) << report.out;
  const std::string md = Text(dir + "/run/report.md");
  EXPECT_NE(md.find("Not compared: the deployment has no plant emulator"), std::string::npos) << md;
  EXPECT_NE(md.find("## 2. Tracking"), std::string::npos) << md;
  std::cout << "the driver's stage: " << lines << " lines, within " << db << " dB and " << deg
            << " deg of the stage; the design from them: "
            << dj["open_loop"]["phase_margin_deg"].get<double>() << " deg at "
            << dj["open_loop"]["crossover_hz"].get<double>() << " Hz as run, certified\n";
}

}  // namespace
