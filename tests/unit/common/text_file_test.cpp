// What crest reads from a user (issue 35, finding 9 and 10): regular files only, never waiting on
// a writer, at most a cap; text as UTF-8 with its line endings and byte-order mark accepted and
// every other encoding named with the line and column of the first byte that is not UTF-8.
#include "common/text_file.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "common/errors.hpp"
#include "support/run_command.hpp"

namespace crest {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const fs::path& path, std::uintmax_t cap = kMaxTextFileBytes) {
  try {
    ReadTextFile(path, cap);
  } catch (const InvalidSpec& e) {
    EXPECT_EQ(TextFileProblem(path, cap), std::string(e.what()).substr(path.string().size() + 2))
        << "TextFileProblem says what ReadTextFile refuses with";
    return e.what();
  }
  return "";
}

std::string NormalizeError(const std::string& text) {
  try {
    NormalizedText(text, "f.yaml");
  } catch (const InvalidSpec& e) {
    return e.what();
  }
  return "";
}

TEST(ReadTextFile, ReadsARegularFileWhole) {
  const fs::path f = test::TempDir("text") + "/a.yaml";
  std::string content(200000, 'x');  // more than one read
  content[123456] = '\0';
  std::ofstream(f, std::ios::binary) << content;
  EXPECT_EQ(ReadTextFile(f), content);
  EXPECT_EQ(TextFileProblem(f), "");
}

TEST(ReadTextFile, RefusesDevicesThatNeverEndAtOnce) {
  // /dev/zero grew a parameter file to 8 GB, /dev/urandom likewise, before crest read by type.
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(ErrorOf("/dev/zero"),
            "/dev/zero: is a character device; crest reads regular files only");
  EXPECT_EQ(ErrorOf("/dev/urandom"),
            "/dev/urandom: is a character device; crest reads regular files only");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST(ReadTextFile, AFifoIsRefusedWithoutWaitingForAWriter) {
  const fs::path fifo = test::TempDir("text") + "/fifo.yaml";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  // Opened without O_NONBLOCK, this call would block until a writer came: none does.
  EXPECT_EQ(ErrorOf(fifo),
            fifo.string() + ": is a FIFO (named pipe); crest reads regular files only");
}

TEST(ReadTextFile, FoldersSocketsLoopsAndMissingFilesAreNamed) {
  const std::string dir = test::TempDir("text");
  EXPECT_EQ(ErrorOf(dir), dir + ": is a folder; crest reads regular files only");
  EXPECT_EQ(ErrorOf(dir + "/none.yaml"), dir + "/none.yaml: does not exist");
  EXPECT_EQ(ErrorOf(dir + "/none/a.yaml"), dir + "/none/a.yaml: does not exist");
  fs::create_symlink(dir + "/loop2", dir + "/loop1");
  fs::create_symlink(dir + "/loop1", dir + "/loop2");
  EXPECT_EQ(ErrorOf(dir + "/loop1"), dir + "/loop1: is a loop of symbolic links");
  const std::string sock = dir + "/s.yaml";
  const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  sock.copy(addr.sun_path, sizeof addr.sun_path - 1);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  // A socket cannot be opened at all (ENXIO): named, whatever the reason.
  EXPECT_NE(ErrorOf(sock), "");
  close(fd);
}

TEST(ReadTextFile, AFileOverTheCapIsRefusedWithItsSize) {
  const fs::path f = test::TempDir("text") + "/big.csv";
  std::ofstream(f, std::ios::binary) << std::string(1001, 'x');
  EXPECT_EQ(ErrorOf(f, 1000),
            f.string() + ": is 1001 bytes, more than the 1000 crest reads from such a file");
  EXPECT_EQ(ReadTextFile(f, 1001).size(), 1001u);
}

// The read time cap (issue 35, item 6): a read that never comes back (a hung network mount; here a
// reader that sleeps past the cap) is refused after the cap, naming the file, and the caller goes
// on; a reader's own refusal and its content come through as they are.
TEST(ReadTextFile, AReadThatDoesNotAnswerIsRefusedAfterTheTimeCap) {
  const auto start = std::chrono::steady_clock::now();
  try {
    WithinReadTime(
        [] {
          std::this_thread::sleep_for(std::chrono::seconds(2));
          return std::string("late");
        },
        "/mnt/hung/params.yaml", std::chrono::milliseconds(100));
    ADD_FAILURE() << "a read past its cap was waited for";
  } catch (const InvalidSpec& e) {
    EXPECT_EQ(std::string(e.what()),
              "/mnt/hung/params.yaml: no answer from the file system after 0.1 s (a hung network "
              "mount?); nothing of it was read");
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2))
      << "the caller waited for the reader";
  EXPECT_EQ(WithinReadTime([] { return std::string("text"); }, "f.yaml"), "text");
  EXPECT_THROW(
      WithinReadTime([]() -> std::string { throw InvalidSpec("f.yaml: refused"); }, "f.yaml"),
      InvalidSpec);
  EXPECT_EQ(kMaxReadTime, std::chrono::milliseconds(10000));
}

TEST(NormalizedText, AcceptsAByteOrderMarkAndEveryLineEnding) {
  EXPECT_EQ(NormalizedText("\xef\xbb\xbf"
                           "a: 1\n",
                           "f"),
            "a: 1\n");
  EXPECT_EQ(NormalizedText("a: 1\r\nb: 2\r\n", "f"), "a: 1\nb: 2\n");
  EXPECT_EQ(NormalizedText("a: 1\rb: 2\r", "f"), "a: 1\nb: 2\n");  // classic Mac
  EXPECT_EQ(NormalizedText("\xef\xbb\xbf"
                           "a: 1\r\n",
                           "f"),
            "a: 1\n");
  // UTF-8 beyond ASCII stays as it is: two, three and four bytes.
  const std::string text = "unit: \xc2\xb5m # \xe2\x88\x9e \xf0\x9f\x98\x80\n";
  EXPECT_EQ(NormalizedText(text, "f"), text);
}

TEST(NormalizedText, NamesOtherEncodingsAndTheFirstByteThatIsNotUtf8) {
  EXPECT_EQ(NormalizeError(std::string("\xff\xfe"
                                       "a\0:\0",
                                       6)),
            "f.yaml:1: the file is UTF-16 text (by its byte-order mark): save it as UTF-8");
  EXPECT_EQ(NormalizeError(std::string("\xfe\xff\0a", 4)),
            "f.yaml:1: the file is UTF-16 text (by its byte-order mark): save it as UTF-8");
  EXPECT_EQ(NormalizeError(std::string("\xff\xfe\0\0a\0\0\0", 8)),
            "f.yaml:1: the file is UTF-32 text (by its byte-order mark): save it as UTF-8");
  // Latin-1 "crossover" with an e acute, on line 3, column 10 (CRLF counted as one ending).
  EXPECT_EQ(NormalizeError("a: 1\r\nb: 2\r\ncrossover\xe9: 3\n"),
            "f.yaml:3:10: byte 0xE9 is not UTF-8 (a Latin-1 or Windows-1252 file?): save it as "
            "UTF-8");
  // Overlong, surrogate, past U+10FFFF, a lone continuation, a truncated sequence.
  for (const char* bad : {"\xc0\x80", "\xe0\x80\x80", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\x80",
                          "\xe2\x88", "\xf5\x80\x80\x80"}) {
    EXPECT_NE(NormalizeError(std::string("a: ") + bad), "") << "accepted " << bad;
    EXPECT_EQ(NormalizeError(std::string("a: ") + bad).rfind("f.yaml:1:4: byte 0x", 0), 0u)
        << NormalizeError(std::string("a: ") + bad);
  }
}

}  // namespace
}  // namespace crest
