#pragma once
// The report of a run made with crest launch (crest report): the record in run_dir/loop.csv, the
// summary in run_dir/launch.json, the identifier's raw data and plan in run_dir. Says whether the
// distributed record is crest simulate's to the bit, tabulates the tracking burst, and sets the
// stepped-sine identification of S, T and L beside the describing-function prediction of the
// controller file. Writes report.md, report.json, tracking.svg and identification.svg to out.

#include <filesystem>
#include <string>

namespace crest::experiments {

struct RunReportRequest {
  std::filesystem::path deploy;  // the deploy file of the run
  std::filesystem::path run_dir;
  std::filesystem::path out;  // empty: run_dir
  std::string update;         // the live update the run was given (crest launch --update)
};

// Returns the path of report.md. Throws InvalidSpec for a missing or empty record.
std::filesystem::path WriteRunReport(const RunReportRequest& request);

}  // namespace crest::experiments
