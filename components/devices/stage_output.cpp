#include "devices/stage_output.hpp"

#include <cerrno>
#include <cstring>

#include "common/errors.hpp"
#include "common/format.hpp"

namespace crest::components {

StageOutput::StageOutput(const runtime::RunSettings& run, double safe_drive, double drive_range,
                         const std::filesystem::path& record_file)
    : input_(run.latency_budget_samples, run.deadline_periods, safe_drive, drive_range),
      budget_(run.latency_budget_samples),
      deadline_periods_(run.deadline_periods),
      safe_drive_(safe_drive),
      // A second between two flushes (10 ms apart) is plenty.
      arrived_(static_cast<size_t>(run.sample_rate_hz) + 1024),
      rows_(static_cast<size_t>(run.sample_rate_hz) + 1024) {
  std::error_code ec;
  std::filesystem::create_directories(record_file.parent_path(), ec);
  record_file_ = record_file;
  const std::string name = record_file.string() + ".partial";
  file_ = std::fopen(name.c_str(), "w");
  if (!file_) throw InvalidSpec(name + ": cannot be created: " + std::strerror(errno));
  if (std::fprintf(file_, "%s\n", kStageRecordHeader) < 0) write_errno_ = errno;
}

StageOutput::~StageOutput() {
  if (file_) std::fclose(file_);  // not committed: the rows stay in the .partial file
}

bool StageOutput::Arrive(uint64_t k, double command) noexcept {
  if (arrived_.Push({k, command, Arrival::kCommand})) return true;
  handover_dropped_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

bool StageOutput::ArriveSafe(bool stop) noexcept {
  if (arrived_.Push({0, safe_drive_, stop ? Arrival::kStop : Arrival::kSafe})) return true;
  handover_dropped_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

StageInput::Choice StageOutput::Tick(uint64_t s, int64_t late_ns) noexcept {
  Arrival a;
  while (arrived_.Pop(a)) {
    if (a.what == Arrival::kCommand) {
      input_.Offer(a.k, a.command, s);
      continue;
    }
    if (!input_.latched() && a.what == Arrival::kSafe)
      safe_at_.store(static_cast<int64_t>(s), std::memory_order_relaxed);
    input_.Latch(a.what == Arrival::kStop ? StageInput::Kind::kStop : StageInput::Kind::kSafe);
  }
  const StageInput::Choice c = input_.Select(s);
  Record({s, late_ns, c.value, c.command_k, c.kind});
  ticks_.fetch_add(1, std::memory_order_relaxed);
  return c;
}

void StageOutput::Stop(uint64_t s) noexcept {
  input_.Latch(StageInput::Kind::kStop);
  Record({s, 0, safe_drive_, -1, input_.latched_kind()});
  stopped_ = true;
}

void StageOutput::Record(const Row& row) noexcept {
  if (!rows_.Push(row)) record_dropped_.fetch_add(1, std::memory_order_relaxed);
}

void StageOutput::Flush() noexcept {
  if (!file_) return;  // committed
  Row r;
  while (rows_.Pop(r)) {
    const int n = std::fprintf(
        file_, "%llu,%.3f,%.17g,%lld,%d,%d\n", static_cast<unsigned long long>(r.k),
        static_cast<double>(r.late_ns) / 1e3, r.command, static_cast<long long>(r.command_k),
        SafeColumn(r.kind), r.kind == StageInput::Kind::kMiss ? 1 : 0);
    if (n < 0 && write_errno_ == 0) write_errno_ = errno;
    ++rows_written_;
  }
  if (std::fflush(file_) != 0 && write_errno_ == 0) write_errno_ = errno;
}

std::string StageOutput::Commit() noexcept {
  if (!file_) return commit_error_;
  Flush();
  // A whole record: every tick's row and the stop's (Stop adds one beyond the ticks).
  return Close(ticks() + (stopped_ ? 1 : 0), false);
}

std::string StageOutput::CommitRun(uint64_t run_ticks) noexcept {
  if (!file_) return commit_error_;
  Flush();
  if (rows_written_ < run_ticks && write_errno_ == 0 && record_dropped_.load() == 0)
    return "";  // the file stays open, .partial: the clock may tick on into it
  return Close(run_ticks, true);
}

std::string StageOutput::Close(uint64_t want, bool at_least) noexcept {
  const bool closed = std::fclose(file_) == 0;
  if (!closed && write_errno_ == 0) write_errno_ = errno;
  file_ = nullptr;
  const std::string partial = record_file_.string() + ".partial";
  const uint64_t dropped = record_dropped_.load();
  const bool rows_ok = at_least ? rows_written_ >= want : rows_written_ == want;
  try {
    if (write_errno_ != 0) {
      commit_error_ = partial + ": the stage record could not be written (" +
                      std::strerror(write_errno_) + "): it is kept as it is, not whole";
    } else if (dropped > 0 || !rows_ok) {
      commit_error_ = partial + ": the stage record holds " + std::to_string(rows_written_) +
                      " rows of the " + std::to_string(want) + " ticks (" +
                      std::to_string(dropped) + " dropped): it is kept as it is, not whole";
    } else {
      std::error_code ec;
      std::filesystem::rename(partial, record_file_, ec);
      if (ec) commit_error_ = record_file_.string() + ": cannot be written: " + ec.message();
    }
  } catch (...) {  // a string that cannot be made: say so as a failure all the same
    commit_error_ = "the stage record could not be committed";
  }
  return commit_error_;
}

void StageOutput::AddTo(runtime::Counters& c) const noexcept {
  const StageInput::Counts n = input_.counts();
  c.late += n.misses;
  c.window_dropped += n.future;
  c.bounds_dropped += n.out_of_range;
  c.invalid_dropped += n.duplicates + handover_dropped_.load(std::memory_order_relaxed);
  c.trips += tripped() ? 1 : 0;
}

std::string StageOutput::last_error(const std::string& who) const {
  if (const int64_t at = input_.tripped_at(); at >= 0 && input_.tripped_by_window()) {
    return who + " watchdog: no drive command for " + std::to_string(2 * deadline_periods_) +
           " of the last " + std::to_string(input_.window_ticks()) +
           " ticks, not in a row, up to tick " + std::to_string(at) + " (latency budget " +
           std::to_string(budget_) + " samples): the safe drive " + FormatNumber(safe_drive_) +
           " is latched until the run ends";
  }
  if (const int64_t at = input_.tripped_at(); at >= 0) {
    return who + " watchdog: no drive command for its tick " + std::to_string(deadline_periods_) +
           " ticks in a row up to tick " + std::to_string(at) + " (latency budget " +
           std::to_string(budget_) + " samples): the safe drive " + FormatNumber(safe_drive_) +
           " is latched until the run ends";
  }
  if (const int64_t at = safe_at_.load(); at >= 0) {
    return "the actuator sent its safe value at tick " + std::to_string(at) + ": the " + who +
           "'s safe drive " + FormatNumber(safe_drive_) + " is latched until the run ends";
  }
  return {};
}

std::string StageOutput::Summary() const {
  const StageInput::Counts n = input_.counts();
  std::string s =
      std::to_string(ticks()) + " ticks at a latency budget of " + std::to_string(budget_) +
      " samples: " + std::to_string(n.misses) + " deadline misses (the value before held), " +
      std::to_string(n.late) + " commands after their tick, " + std::to_string(n.future) +
      " beyond the stage clock, " + std::to_string(n.out_of_range) + " beyond the drive range, " +
      std::to_string(n.duplicates) + " second commands for a sample (none applied)";
  if (const uint64_t d = handover_dropped_.load(); d > 0)
    s += ", " + std::to_string(d) + " commands lost in the hand-over (never applied)";
  if (const uint64_t d = record_dropped_.load(); d > 0)
    s += ", " + std::to_string(d) + " record rows dropped";
  return s;
}

}  // namespace crest::components
