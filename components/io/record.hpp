#pragma once
// The loop-signal record: CSV with one row per sample, written identically by crest launch and
// crest simulate so that records can be compared byte for byte.
//   k,t_s,r_m,y_m,n_m,e_m,u,reset
// Doubles are written with 17 significant digits (they read back exactly).

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "crone/sim/loop_sample.hpp"

namespace crest::io {

using crone::LoopSample;

std::string RecordHeader();
std::string RecordRow(const LoopSample& s, double sample_rate_hz);

// Appends rows to a CSV file as they come and flushes every block, so that a run that dies keeps
// everything recorded up to then. Throws InvalidSpec when the file cannot be created.
// Writes to "<path>.partial" and renames it to path on Commit, so that path only ever holds a
// whole record: a run that fails leaves its rows in the .partial file and any earlier record at
// path as it was. An existing path is refused (InvalidSpec naming it) unless overwrite.
class RecordWriter {
 public:
  RecordWriter(const std::filesystem::path& path, double sample_rate_hz, bool overwrite = false);
  ~RecordWriter();  // without Commit: flushed and closed, the rows kept in partial_path()
  void Write(const LoopSample& s);
  void Flush();
  // Flushes, closes and renames the record to its path; returns the path.
  const std::filesystem::path& Commit();
  uint64_t rows() const { return rows_; }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path partial_path() const { return path_.string() + ".partial"; }

 private:
  std::filesystem::path path_;
  FILE* file_ = nullptr;
  double sample_rate_hz_;
  uint64_t rows_ = 0;
};

// Reads a record back (for tests and reports).
std::vector<LoopSample> ReadRecord(const std::filesystem::path& path);

}  // namespace crest::io
