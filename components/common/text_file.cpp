#include "common/text_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <future>
#include <memory>
#include <thread>

#include "common/errors.hpp"
#include "common/format.hpp"

namespace crest {

namespace {

std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string OpenError(int error) {
  switch (error) {
    case ENOENT:
      return "does not exist";
    case EACCES:
    case EPERM:
      return "cannot be read (no permission)";
    case ELOOP:
      return "is a loop of symbolic links";
    case ENOTDIR:
      return "does not exist (a part of its path is not a folder)";
    default:
      return std::string("cannot be opened: ") + std::strerror(error);
  }
}

// Closes a descriptor on every way out.
struct Descriptor {
  int fd;
  explicit Descriptor(int f) : fd(f) {}
  Descriptor(Descriptor&& o) noexcept : fd(o.fd) { o.fd = -1; }
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  Descriptor& operator=(Descriptor&&) = delete;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

// Opens path for reading without waiting on a writer (O_NONBLOCK: a FIFO's open would) and
// sets problem to why it is not a readable regular file of at most max_bytes, else "".
Descriptor Open(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string& problem,
                std::uintmax_t& size) {
  Descriptor file{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY)};
  struct stat st {};
  if (file.fd < 0 || ::fstat(file.fd, &st) != 0) {
    problem = OpenError(errno);
  } else if (!S_ISREG(st.st_mode)) {
    problem = "is " + KindOf(st.st_mode) + "; crest reads regular files only";
  } else if (size = static_cast<std::uintmax_t>(st.st_size); size > max_bytes) {
    problem = "is " + std::to_string(size) + " bytes, more than the " + std::to_string(max_bytes) +
              " crest reads from such a file";
  }
  return file;
}

std::string ReadWhole(const std::filesystem::path& path, std::uintmax_t max_bytes);

}  // namespace

std::string TextFileProblem(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  std::string problem;
  std::uintmax_t size = 0;
  Open(path, max_bytes, problem, size);
  return problem;
}

std::string WithinReadTime(const std::function<std::string()>& read, const std::string& name,
                           std::chrono::milliseconds timeout) {
  auto task = std::make_shared<std::packaged_task<std::string()>>(read);
  std::future<std::string> result = task->get_future();
  std::thread([task] { (*task)(); }).detach();
  if (result.wait_for(timeout) != std::future_status::ready)
    throw InvalidSpec(name + ": no answer from the file system after " +
                      FormatNumber(static_cast<double>(timeout.count()) / 1000.0) +
                      " s (a hung network mount?); nothing of it was read");
  return result.get();
}

std::string ReadTextFile(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  return WithinReadTime([path, max_bytes] { return ReadWhole(path, max_bytes); }, path.string());
}

namespace {

std::string ReadWhole(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  const std::string name = path.string();
  std::string problem;
  std::uintmax_t size = 0;
  const Descriptor file = Open(path, max_bytes, problem, size);
  if (!problem.empty()) throw InvalidSpec(name + ": " + problem);
  std::string content;
  content.reserve(size);
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(file.fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InvalidSpec(name + ": read failed: " + std::strerror(errno));
    }
    if (n == 0) break;
    content.append(buffer, static_cast<size_t>(n));
    if (content.size() > max_bytes)  // grew while being read
      throw InvalidSpec(name + ": grew past " + std::to_string(max_bytes) +
                        " bytes while being read");
  }
  return content;
}

}  // namespace

std::string NormalizedText(std::string text, const std::string& name) {
  const auto starts = [&](const char* bom, size_t n) {
    return text.size() >= n && text.compare(0, n, bom, n) == 0;
  };
  // UTF-32 first: its little-endian mark begins with UTF-16's.
  if (starts("\xff\xfe\x00\x00", 4) || starts("\x00\x00\xfe\xff", 4))
    throw InvalidSpec(name +
                      ":1: the file is UTF-32 text (by its byte-order mark): save it as UTF-8");
  if (starts("\xff\xfe", 2) || starts("\xfe\xff", 2))
    throw InvalidSpec(name +
                      ":1: the file is UTF-16 text (by its byte-order mark): save it as UTF-8");
  if (starts("\xef\xbb\xbf", 3)) text.erase(0, 3);
  std::string out;
  out.reserve(text.size());
  int line = 1, column = 1;
  for (size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\r') {  // CRLF or a lone CR: one LF
      out += '\n';
      i += (i + 1 < text.size() && text[i + 1] == '\n') ? 2 : 1;
      ++line;
      column = 1;
      continue;
    }
    // The length of a well-formed UTF-8 sequence starting here (RFC 3629: no overlong forms, no
    // surrogates, nothing past U+10FFFF), 0 when it is not one.
    size_t length = 0;
    const auto next = [&](size_t k, unsigned char lo, unsigned char hi) {
      if (i + k >= text.size()) return false;
      const auto b = static_cast<unsigned char>(text[i + k]);
      return b >= lo && b <= hi;
    };
    if (c < 0x80) {
      length = 1;
    } else if (c >= 0xc2 && c <= 0xdf) {
      length = next(1, 0x80, 0xbf) ? 2 : 0;
    } else if (c >= 0xe0 && c <= 0xef) {
      const unsigned char lo = c == 0xe0 ? 0xa0 : 0x80, hi = c == 0xed ? 0x9f : 0xbf;
      length = next(1, lo, hi) && next(2, 0x80, 0xbf) ? 3 : 0;
    } else if (c >= 0xf0 && c <= 0xf4) {
      const unsigned char lo = c == 0xf0 ? 0x90 : 0x80, hi = c == 0xf4 ? 0x8f : 0xbf;
      length = next(1, lo, hi) && next(2, 0x80, 0xbf) && next(3, 0x80, 0xbf) ? 4 : 0;
    }
    if (length == 0) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", c);
      throw InvalidSpec(name + ":" + std::to_string(line) + ":" + std::to_string(column) +
                        ": byte " + hex +
                        " is not UTF-8 (a Latin-1 or Windows-1252 file?): save it as UTF-8");
    }
    out.append(text, i, length);
    i += length;
    if (c == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return out;
}

}  // namespace crest
