// The process host's failure contract (runtime/host.hpp): a Step that returns kFailed marks its
// component failed, stops the process with every SafeStop run, and the process exits 1; a run that
// finishes exits 0. Fake components on the memory bus, one process, no DDS.
#include "runtime/host.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "runtime/host_check.hpp"
#include "runtime/launcher.hpp"
#include "runtime/priority.hpp"
#include "support/bus_helpers.hpp"
#include "support/run_command.hpp"
#include "transport/bus.hpp"

namespace crest::runtime {
namespace {

namespace fs = std::filesystem;

// The clock owner of a one-component run: Start steps it samples times (on the host thread, as a
// memory-bus writer would); the step at fail_at (if any) fails.
class FakeStage : public Component {
 public:
  FakeStage(uint64_t samples, int64_t fail_at, std::atomic<int>* safe_stops)
      : samples_(samples), fail_at_(fail_at), safe_stops_(safe_stops) {}
  void Configure(ComponentContext&) override {}
  bool Ready() override { return true; }
  void BindTrigger(std::function<void()> step) override { step_ = std::move(step); }
  bool IsClockOwner() const override { return true; }
  void Start() override {
    for (uint64_t k = 0; k < samples_ && step_; ++k) step_();
  }
  StepStatus Step() noexcept override {
    if (static_cast<int64_t>(done_.load()) == fail_at_) {
      failed_ = true;
      return StepStatus::kFailed;
    }
    done_.fetch_add(1);
    return StepStatus::kOk;
  }
  void SafeStop() noexcept override { safe_stops_->fetch_add(1); }
  bool Finished() const override { return done_.load() >= samples_; }
  Counters counters() const override {
    Counters c;
    c.samples = done_.load();
    return c;
  }
  std::string last_error() const override {
    return failed_.load() ? "stage position is not finite at sample 3" : "";
  }

 private:
  uint64_t samples_;
  int64_t fail_at_;
  std::atomic<int>* safe_stops_;
  std::function<void()> step_;
  std::atomic<uint64_t> done_{0};
  std::atomic<bool> failed_{false};
};

class Host : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("crest_host_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "stage.yaml") << "{}\n";
    std::ofstream(dir_ / "deploy.yaml")
        << "name: host_test\nmode: lockstep\nsample_rate_hz: 1000\nduration_s: 0.01\n"
        << "domain_id: 3\nqos_dir: " << CREST_SOURCE_DIR << "/deploy/qos\n"
        << "hosts:\n  local:\n    processes:\n      stage: { bus: memory, components: [fake_stage] "
           "}\n"
        << "components:\n  fake_stage: stage.yaml\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs the process with a FakeStage; returns the exit code and every state its status reported.
  int Run(int64_t fail_at, std::vector<ComponentState>* states) {
    transport::BusOptions m;
    m.backend = "memory";
    m.domain_id = 3;
    m.partition = "process:stage";
    auto bus = transport::Bus::Create(m);
    auto status = bus->CreateSubscriber<messages::ComponentStatus>();
    ProcessOptions o;
    o.deploy = dir_ / "deploy.yaml";
    o.process = "stage";
    o.run_dir = dir_ / ("run" + std::to_string(++runs_));  // each start claims a folder of its own
    o.exit_when_finished = true;
    o.ready_timeout_s = 5.0;
    // A kind crest does not ship: the catalog is all a process needs to know of its components.
    static const ComponentDeclaration fake{"fake_stage", "a stage that fails on request", {}, {}};
    const int code = RunProcess(o, Catalog({&fake}), [&](const std::string&) {
      return std::make_unique<FakeStage>(10, fail_at, &safe_stops_);
    });
    messages::ComponentStatus s;
    while (status.Take(s) == transport::ReadStatus::kNew) {
      states->push_back(s.state);
      last_error_ = messages::Text(s.last_error);
    }
    return code;
  }

  fs::path dir_;
  int runs_ = 0;
  std::atomic<int> safe_stops_{0};
  std::string last_error_;
};

TEST_F(Host, AFinishedRunExitsZero) {
  std::vector<ComponentState> states;
  EXPECT_EQ(Run(-1, &states), 0);
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.back(), ComponentState::kFinished);
  EXPECT_EQ(safe_stops_.load(), 1);
}

TEST_F(Host, AFailedStepFailsTheComponentAndTheProcessExitsOne) {
  std::vector<ComponentState> states;
  EXPECT_EQ(Run(3, &states), 1);
  ASSERT_FALSE(states.empty());
  // The last status says failed, with the component's reason, and the outputs went safe.
  EXPECT_EQ(states.back(), ComponentState::kFailed);
  EXPECT_EQ(last_error_, "stage position is not finite at sample 3");
  EXPECT_EQ(safe_stops_.load(), 1);
}

// A host as sysfs describes it: the governor of every CPU, isolated cores, a PREEMPT_RT kernel;
// each missing one says what to set, and a host without cpufreq (a VM) says it was not checked.
// Issue 35, finding 4: a flood of statuses with zero counters, heard after a component's own,
// hid 200 dropped forged drives (exit 0). The launcher keeps each counter at the most any status
// of the component said (they only grow in a run), and a failure stays a failure.
TEST(MergeStatus, ALaterStatusNeverLowersACounterNorUndoesAFailure) {
  messages::ComponentStatus own;
  own.state = messages::ComponentState::kRunning;
  own.samples = 7000, own.invalid_dropped = 200, own.trips = 1, own.late = 3;
  messages::ComponentStatus forged;  // zero counters, "finished"
  forged.state = messages::ComponentState::kFinished;
  messages::ComponentStatus kept = own;
  MergeStatus(kept, forged);
  EXPECT_EQ(kept.state, messages::ComponentState::kFinished);  // the newest state, for progress
  EXPECT_EQ(kept.samples, 7000u);
  EXPECT_EQ(kept.invalid_dropped, 200u);
  EXPECT_EQ(kept.trips, 1u);
  EXPECT_EQ(kept.late, 3u);
  messages::ComponentStatus later = own;  // the component's own next status: its counts grow
  later.samples = 8000, later.invalid_dropped = 201;
  MergeStatus(kept, later);
  EXPECT_EQ(kept.samples, 8000u);
  EXPECT_EQ(kept.invalid_dropped, 201u);
  messages::ComponentStatus failed = own;
  failed.state = messages::ComponentState::kFailed;
  std::snprintf(failed.last_error.data(), failed.last_error.size(), "watchdog");
  MergeStatus(kept, failed);
  forged.state = messages::ComponentState::kRunning;
  MergeStatus(kept, forged);
  EXPECT_EQ(kept.state, messages::ComponentState::kFailed) << "a failure is never undone";
  EXPECT_EQ(messages::Text(kept.last_error), "watchdog");
}

TEST(HostCheck, SaysWhatARealtimeHostLacks) {
  const fs::path sys = fs::temp_directory_path() / ("crest-sys-" + std::to_string(getpid()));
  fs::remove_all(sys);
  auto write = [&](const std::string& file, const std::string& text) {
    fs::create_directories((sys / file).parent_path());
    std::ofstream(sys / file) << text << "\n";
  };
  write("devices/system/cpu/cpu0/cpufreq/scaling_governor", "performance");
  write("devices/system/cpu/cpu1/cpufreq/scaling_governor", "powersave");
  write("devices/system/cpu/isolated", "");
  std::vector<HostFinding> f = CheckRealtimeHost(sys);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_FALSE(f[0].ok);
  EXPECT_NE(f[0].text.find("cpu1 powersave, not performance"), std::string::npos) << f[0].text;
  EXPECT_EQ(f[0].text.find("cpu0"), std::string::npos) << "only the ones that are not";
  EXPECT_FALSE(f[1].ok);
  EXPECT_NE(f[1].text.find("isolcpus="), std::string::npos);
  EXPECT_FALSE(f[2].ok);
  EXPECT_NE(f[2].text.find("not PREEMPT_RT"), std::string::npos);

  write("devices/system/cpu/cpu1/cpufreq/scaling_governor", "performance");
  write("devices/system/cpu/isolated", "1");
  write("kernel/realtime", "1");
  f = CheckRealtimeHost(sys);
  for (const HostFinding& x : f) EXPECT_TRUE(x.ok) << x.text;
  EXPECT_EQ(f[1].text, "isolated cores: 1");

  fs::remove_all(sys / "devices/system/cpu/cpu0"), fs::remove_all(sys / "devices/system/cpu/cpu1");
  f = CheckRealtimeHost(sys);
  EXPECT_TRUE(f[0].ok);
  EXPECT_NE(f[0].text.find("no cpufreq here"), std::string::npos);
  fs::remove_all(sys);
}

// Scheduling policy and real-time priority of each thread of this process (/proc/self/task).
std::map<int, std::pair<int, int>> SchedulingOfEachThread() {
  std::map<int, std::pair<int, int>> threads;
  for (const auto& task : fs::directory_iterator("/proc/self/task")) {
    const int tid = std::stoi(task.path().filename());
    sched_param sp{};
    const int policy = sched_getscheduler(tid);
    if (policy < 0 || sched_getparam(tid, &sp) != 0) continue;  // it just ended
    threads[tid] = {policy, sp.sched_priority};
  }
  return threads;
}

TEST(Priority, TheMiddlewaresThreadsRunOneBelowTheRateLoopAndTheHostThreadReturnsToNormal) {
  DeploySpec d;
  d.mode = transport::Mode::kRealtime;
  d.realtime.priority = 80;
  EXPECT_EQ(MiddlewarePriority(d), 79);
  d.realtime.priority = 1;
  EXPECT_EQ(MiddlewarePriority(d), 1);  // the rate loop's own: nothing lower is real-time
  d.realtime.priority = 0;
  EXPECT_EQ(MiddlewarePriority(d), 0);
  d.realtime.priority = 80;
  d.mode = transport::Mode::kLockstep;
  EXPECT_EQ(MiddlewarePriority(d), 0);  // lockstep: virtual time, nothing to preempt for

  if (SetThreadPriority(1) != 0) GTEST_SKIP() << "SCHED_FIFO is not permitted here (not root)";
  ASSERT_EQ(SetThreadPriority(0), 0);
  const auto before = SchedulingOfEachThread();
  const std::string backend = transport::Bus::Backends().back();  // a DDS vendor's where built
  std::unique_ptr<transport::Bus> bus;
  {
    const ScopedPriority raised(7);
    ASSERT_TRUE(raised.raised());
    EXPECT_EQ(sched_getscheduler(0), SCHED_FIFO);
    bus = transport::Bus::Create(test::LoopbackOptions(backend, 222, transport::Mode::kRealtime));
    std::thread([] {
      sched_param sp{};
      EXPECT_EQ(sched_getscheduler(0), SCHED_FIFO);
      EXPECT_EQ(sched_getparam(0, &sp), 0);
      EXPECT_EQ(sp.sched_priority, 7);
    }).join();
  }
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);  // the host thread: normal again
  {
    const ScopedPriority none(0);
    EXPECT_FALSE(none.raised());
  }
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
  int created = 0;
  for (const auto& [tid, scheduling] : SchedulingOfEachThread()) {
    if (before.count(tid)) continue;
    ++created;
    EXPECT_EQ(scheduling, std::make_pair(SCHED_FIFO, 7)) << "thread " << tid;
  }
  if (backend != "memory") {
    EXPECT_GT(created, 0) << backend << " created no thread";
  }
}

// A field of /proc/self/task/TID/stat (1-based, as proc(5) numbers them: 40 rt_priority, 41
// policy), read after the command name, which may hold spaces.
long TaskStatField(int tid, int field) {
  std::ifstream in("/proc/self/task/" + std::to_string(tid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));  // field 3 on
  std::string value;
  for (int f = 3; f <= field && rest >> value; ++f) {
  }
  return std::stol(value);
}

std::string TaskLine(int tid, const std::string& file, const std::string& key) {
  std::ifstream in("/proc/self/task/" + std::to_string(tid) + "/" + file);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) return line.substr(key.size());
  return {};
}

// The driver API's threads (ComponentContext::realtime_threads): as /proc sees them, named, at the
// deployment's SCHED_FIFO priority and on its CPU set; the normal scheduler in lockstep.
TEST(Priority, ADriversThreadMadeThroughCrestRunsAtTheDeploymentsPriorityAndCpus) {
  DeploySpec d;
  d.mode = transport::Mode::kRealtime;
  d.realtime.priority = 42;
  d.realtime.cpus = {0};
  EXPECT_EQ(LoopScheduling(d).priority, 42);
  EXPECT_EQ(Describe(LoopScheduling(d)), "SCHED_FIFO priority 42, CPUs 0");
  d.mode = transport::Mode::kLockstep;
  EXPECT_EQ(LoopScheduling(d).priority, 0);
  EXPECT_TRUE(LoopScheduling(d).cpus.empty());
  EXPECT_EQ(Describe(LoopScheduling(d)), "the normal scheduler");
  d.mode = transport::Mode::kRealtime;

  if (!SchedulingRefusedHere(LoopScheduling(d)).empty())
    GTEST_SKIP() << "SCHED_FIFO or CPU 0 not permitted here: "
                 << SchedulingRefusedHere(LoopScheduling(d));
  std::atomic<int> tid{0};
  std::atomic<bool> release{false};
  std::thread t = RealtimeThreads(LoopScheduling(d)).Start("stage clock", [&] {
    tid = static_cast<int>(gettid());
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  while (tid == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(TaskLine(tid, "comm", ""), "stage clock");
  EXPECT_EQ(TaskStatField(tid, 41), SCHED_FIFO);
  EXPECT_EQ(TaskStatField(tid, 40), 42);
  EXPECT_EQ(TaskLine(tid, "status", "Cpus_allowed_list:\t"), "0");
  release = true;
  t.join();
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER) << "the thread that made it is left as it was";

  // In lockstep the thread runs as its maker does.
  d.mode = transport::Mode::kLockstep;
  tid = 0, release = false;
  t = RealtimeThreads(LoopScheduling(d)).Start("lockstep clock", [&] {
    tid = static_cast<int>(gettid());
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  while (tid == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(TaskStatField(tid, 41), SCHED_OTHER);
  EXPECT_EQ(TaskLine(tid, "comm", ""), "lockstep clock");
  release = true;
  t.join();
}

// What a host's measured tail asks of a deployment's timing (runtime/host_check.hpp), by hand: at
// 4 kHz (250 us) a p99.9 of 180 us wake-up + 300 us to the drive is 1.92 periods -> D = 2; a stall
// of 9 ms + 1.5 ms is 42 periods, twice that 84.
TEST(HostTiming, TheNeedsFollowTheTailAndLaunchWarnsAboutAShorterWatchdog) {
  const TimingNeed n = TimingNeedOf(4000, 180.0, 9000.0, 300.0, 1500.0, 10.0);
  EXPECT_EQ(n.latency_budget_samples, 2);
  EXPECT_EQ(n.deadline_periods, 84);
  EXPECT_DOUBLE_EQ(n.stall_us, 10500.0);
  // A quiet host: the floors (one sample of budget, ten periods).
  const TimingNeed quiet = TimingNeedOf(4000, 10.0, 20.0, 30.0, 40.0, 10.0);
  EXPECT_EQ(quiet.latency_budget_samples, 1);
  EXPECT_EQ(quiet.deadline_periods, 10);

  const std::string dir = test::TempDir("host_timing");
  const crest::test::ScopedEnv state("CREST_STATE_DIR", dir);
  EXPECT_EQ(HostTimingFile(), fs::path(dir) / "host-timing.json");
  EXPECT_TRUE(TimingWarnings("stage", 4000, 100, 200, 2).empty()) << "nothing measured: silent";
  TimingNeed cyclone = n;
  cyclone.bus = "cyclonedds";
  TimingNeed fast = TimingNeedOf(4000, 400.0, 20000.0, 500.0, 5000.0, 10.0);  // D 4, 200 periods
  fast.bus = "fastdds";
  SaveTimingNeed("stage", 4000, cyclone);
  SaveTimingNeed("stage", 4000, fast);
  SaveTimingNeed("other", 4000, quiet);
  ASSERT_EQ(LoadTimingNeeds("stage", 4000).size(), 2u);
  EXPECT_TRUE(LoadTimingNeeds("stage", 3000).empty());
  // The worst bus rules: 200 periods and 4 samples.
  std::vector<std::string> w = TimingWarnings("stage", 4000, 100, 200, 2);
  ASSERT_EQ(w.size(), 2u) << ::testing::PrintToString(w);
  EXPECT_NE(w[0].find("deadline_periods = 100 is shorter than the 200 periods stage needs at "
                      "4000 Hz on this host (crest bench realtime, 10 s on fastdds, longest stall "
                      "25.00 ms)"),
            std::string::npos)
      << w[0];
  EXPECT_NE(w[1].find("latency_budget_samples = 2 is below the 4 samples"), std::string::npos)
      << w[1];
  w = TimingWarnings("stage", 4000, 200, 150, 4);
  ASSERT_EQ(w.size(), 1u) << ::testing::PrintToString(w);
  EXPECT_NE(w[0].find("the actuator's watchdog_periods = 150 is shorter than the 200"),
            std::string::npos)
      << w[0];
  EXPECT_TRUE(TimingWarnings("stage", 4000, 200, 200, 4).empty());
  // A remeasurement replaces its bus's figure.
  fast = quiet, fast.bus = "fastdds";
  SaveTimingNeed("stage", 4000, fast);
  EXPECT_TRUE(TimingWarnings("stage", 4000, 84, 84, 2).empty());
  // A damaged file is said, not trusted.
  std::ofstream(HostTimingFile()) << "{ not json";
  w = TimingWarnings("stage", 4000, 84, 84, 2);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("host-timing.json is not a JSON object"), std::string::npos) << w[0];
}

}  // namespace
}  // namespace crest::runtime
