// Records only ever hold whole runs under their name: rows go to <name>.partial until Commit.
#include "io/record.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "common/errors.hpp"
#include "support/run_command.hpp"

namespace {

namespace fs = std::filesystem;
using crest::io::RecordWriter;

std::string Text(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Record, RowsStayPartialUntilCommitAndAnEarlierRecordSurvivesAFailure) {
  const fs::path dir = crest::test::TempDir("record_commit");
  const fs::path path = dir / "loop.csv";
  std::ofstream(path) << "precious\n";
  EXPECT_THROW(RecordWriter(path, 20000.0), crest::InvalidSpec);  // no overwrite by default
  {
    RecordWriter w(path, 20000.0, true);
    w.Write({0, 0.0, 1e-9, 0.0, 0.0, 0.5, false});
    w.Flush();
    EXPECT_EQ(Text(path), "precious\n");  // untouched while the run goes
    EXPECT_EQ(crest::io::ReadRecord(w.partial_path()).size(), 1u);
  }  // a run that fails: no Commit
  EXPECT_EQ(Text(path), "precious\n");
  EXPECT_EQ(crest::io::ReadRecord(path.string() + ".partial").size(), 1u);  // nothing lost
  RecordWriter w(path, 20000.0, true);
  for (uint64_t k = 0; k < 3; ++k) w.Write({k, 0.0, 0.0, 0.0, 0.0, 0.0, k == 1});
  EXPECT_EQ(w.Commit(), path);
  w.Write({3, 0.0, 0.0, 0.0, 0.0, 0.0, false});  // after Commit: ignored, never a torn file
  const auto rows = crest::io::ReadRecord(path);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_TRUE(rows[1].reset);
  EXPECT_FALSE(fs::exists(path.string() + ".partial"));
}

}  // namespace
