#include "io/record.hpp"

#include <cinttypes>
#include <fstream>
#include <sstream>

#include "common/errors.hpp"
#include "common/text_file.hpp"

namespace crest::io {

std::string RecordHeader() { return "k,t_s,r_m,y_m,n_m,e_m,u,reset\n"; }

std::string RecordRow(const LoopSample& s, double sample_rate_hz) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%" PRIu64 ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d\n", s.k,
                static_cast<double>(s.k) / sample_rate_hz, s.r, s.y, s.n, s.e, s.u,
                s.reset ? 1 : 0);
  return buf;
}

RecordWriter::RecordWriter(const std::filesystem::path& path, double sample_rate_hz, bool overwrite)
    : path_(path), sample_rate_hz_(sample_rate_hz) {
  if (!overwrite && std::filesystem::exists(path)) {
    throw InvalidSpec(path.string() +
                      ": a record is already there; it is kept (--force overwrites it)");
  }
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  file_ = std::fopen(partial_path().c_str(), "w");
  if (!file_) throw InvalidSpec(path.string() + ": cannot create the record file");
  std::fputs(RecordHeader().c_str(), file_);
}

RecordWriter::~RecordWriter() {
  if (file_) std::fclose(file_);
}

const std::filesystem::path& RecordWriter::Commit() {
  if (file_) {
    const bool written = std::fflush(file_) == 0 && !std::ferror(file_);
    std::fclose(file_);
    file_ = nullptr;
    if (!written)
      throw InvalidSpec(partial_path().string() +
                        ": the record could not be written (a full disk?): it is kept as it is, "
                        "not whole");
    std::error_code ec;
    std::filesystem::rename(partial_path(), path_, ec);
    if (ec) throw InvalidSpec(path_.string() + ": cannot be written: " + ec.message());
  }
  return path_;
}

void RecordWriter::Write(const LoopSample& s) {
  if (!file_) return;  // committed
  std::fputs(RecordRow(s, sample_rate_hz_).c_str(), file_);
  ++rows_;
}

void RecordWriter::Flush() {
  if (file_) std::fflush(file_);
}

std::vector<LoopSample> ReadRecord(const std::filesystem::path& path) {
  std::istringstream in(ReadTextFile(path, kMaxRecordFileBytes));
  std::string line;
  std::getline(in, line);
  if (line + "\n" != RecordHeader())
    throw InvalidSpec(path.string() + ": not a crest loop record (header '" + line + "')");
  std::vector<LoopSample> out;
  while (std::getline(in, line)) {
    LoopSample s;
    double t = 0.0;
    int reset = 0;
    if (std::sscanf(line.c_str(), "%" SCNu64 ",%lf,%lf,%lf,%lf,%lf,%lf,%d", &s.k, &t, &s.r, &s.y,
                    &s.n, &s.e, &s.u, &reset) != 8) {
      throw InvalidSpec(path.string() + ": malformed row '" + line + "'");
    }
    s.reset = reset != 0;
    out.push_back(s);
  }
  return out;
}

}  // namespace crest::io
