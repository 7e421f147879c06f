#pragma once
// What drives the stage on its own sample clock, under logical execution time: the plant
// emulator's rate loop, and an actuator device that is a DAC updated on the stage's hardware
// clock (ActuatorDevice::Clocked). Commands arrive on one thread (the middleware's, or the
// actuator's step) and are handed to the tick's thread; at each tick StageInput picks the value
// (the command of sample s - D, the value before on a deadline miss, the safe drive once latched)
// and the tick goes to the stage record in the run folder (stage/stage_input.hpp says the
// columns; crest simulate --replay reads it). One class for both, so that an emulated and a real
// stage keep the same rules and the same record.
//
// Threads: Arrive from one thread, Tick from one other (the stage clock's), Flush from the host
// thread, counters and last_error from any. Arrive and Tick are noexcept and allocation-free.

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "runtime/component.hpp"
#include "runtime/spsc_queue.hpp"
#include "stage/stage_input.hpp"

namespace crest::components {

class StageOutput {
 public:
  // D and deadline_periods from the run; the record created at record_file.partial (InvalidSpec
  // when it cannot be), renamed by Commit (the emulator's, whose ticks end before it stops) or
  // CommitRun (a clocked DAC's, whose clock may tick on while its component stops) once it is
  // whole. sample_rate_hz sizes the hand-over and the record's buffer (a second of each).
  StageOutput(const runtime::RunSettings& run, double safe_drive, double drive_range,
              const std::filesystem::path& record_file);
  ~StageOutput();
  StageOutput(const StageOutput&) = delete;
  StageOutput& operator=(const StageOutput&) = delete;

  // A drive command for sample k. false when the hand-over is full (counted, not applied).
  bool Arrive(uint64_t k, double command) noexcept;
  // The actuator went safe (its watchdog, a supervisor, or its stop, when stop): the stage's
  // safe drive from the next tick on, until the run ends.
  bool ArriveSafe(bool stop) noexcept;
  // The value for tick s (s increasing by one per call), recorded with how late the tick was.
  StageInput::Choice Tick(uint64_t s, int64_t late_ns) noexcept;
  // The tick's thread, after its last tick (or any thread once it has stopped): the record's last
  // row, the stage left at its safe drive at tick s.
  void Stop(uint64_t s) noexcept;
  // Writes the rows recorded so far to the record file.
  void Flush() noexcept;
  // After the last Flush: closes the record and, when every row was written (one per tick and the
  // stop's, none dropped, no write error), renames it to its name. Otherwise it stays .partial and
  // the reason is returned (also by commit_error()): a write error (a full disk), rows dropped. ""
  // when committed. Once.
  std::string Commit() noexcept;
  // A clocked DAC's record at its component's stop, on the host thread (the clock may still tick):
  // renamed when its first run_ticks rows (the run's ticks) are written, none dropped, no write
  // error; rows of ticks after them that are already written stay in it, later ones are not
  // written. A run stopped before its clock served run_ticks leaves the record .partial, and
  // "" is returned (not whole, but no fault of the record's: the run says why it stopped); a write
  // error or dropped rows are returned as Commit returns them.
  std::string CommitRun(uint64_t run_ticks) noexcept;
  const std::string& commit_error() const noexcept { return commit_error_; }

  uint64_t ticks() const noexcept { return ticks_.load(std::memory_order_relaxed); }
  // The stage latched its safe drive at a watchdog's or supervisor's word (not at the stop).
  bool tripped() const noexcept {
    return input_.tripped_at() >= 0 || safe_at_.load(std::memory_order_relaxed) >= 0;
  }
  // Misses in late, indices beyond the stage clock in window_dropped, values beyond the drive
  // range in bounds_dropped, second commands for a sample and full hand-overs in invalid_dropped,
  // a trip in trips.
  void AddTo(runtime::Counters& c) const noexcept;
  // Why the stage latched its safe drive ("" when it did not); who: "stage", "DAC".
  std::string last_error(const std::string& who) const;
  // The run's figures for the log.
  std::string Summary() const;

 private:
  struct Arrival {
    uint64_t k = 0;
    double command = 0.0;
    enum : uint8_t { kCommand, kSafe, kStop } what = kCommand;
  };
  struct Row {
    uint64_t k = 0;
    int64_t late_ns = 0;
    double command = 0.0;
    int64_t command_k = -1;
    StageInput::Kind kind = StageInput::Kind::kBeforeFirst;
  };
  void Record(const Row& row) noexcept;
  // Closes the record, renamed when whole (rows written: exactly want, or with at_least want or
  // more); else the reason.
  std::string Close(uint64_t want, bool at_least) noexcept;

  StageInput input_;
  int budget_, deadline_periods_;
  double safe_drive_;
  runtime::SpscQueue<Arrival> arrived_;
  runtime::SpscQueue<Row> rows_;
  FILE* file_ = nullptr;
  std::filesystem::path record_file_;
  uint64_t rows_written_ = 0;
  int write_errno_ = 0;  // the first write error (errno), 0: none
  bool stopped_ = false;
  std::string commit_error_;
  std::atomic<int64_t> safe_at_{-1};  // the tick the actuator's safe value came
  std::atomic<uint64_t> ticks_{0}, handover_dropped_{0}, record_dropped_{0};
};

}  // namespace crest::components
