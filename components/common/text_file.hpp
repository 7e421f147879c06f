#pragma once
// Reading the files a user hands crest (parameter, design, deploy, controller, QoS and record
// files), with bounds: a FIFO, /dev/zero or a terminal given as a parameter file would block or
// never end, a multi-gigabyte file would be read whole, a hung network mount would block for ever.
// Only regular files are read, opened without waiting on a writer, at most a cap's worth of them
// and within a time cap (issue 35).

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace crest {

// The largest configuration file crest reads: far beyond any (a controller file of the paper's
// design is 6 KB, a measured FRD of 10000 lines under 1 MB).
inline constexpr std::uintmax_t kMaxTextFileBytes = std::uintmax_t{64} << 20;
// The largest loop record crest replays (an hour at 20 kHz is about 8 GB: replay a part).
inline constexpr std::uintmax_t kMaxRecordFileBytes = std::uintmax_t{2} << 30;

// How long reading one file may take: a regular file on a hung network mount (an NFS hard mount,
// a FUSE file system) blocks in the kernel with no end; ten seconds is far beyond any local read
// crest makes (a 64 MiB file from a cold disk).
inline constexpr std::chrono::milliseconds kMaxReadTime{10000};

// The whole content of a regular file of at most max_bytes, read within kMaxReadTime. Anything
// else is InvalidSpec naming the path and the reason: missing, no permission, a loop of symbolic
// links, a folder, a FIFO, a device, a socket, larger than max_bytes (with its size), no answer
// from the file system in time.
std::string ReadTextFile(const std::filesystem::path& path,
                         std::uintmax_t max_bytes = kMaxTextFileBytes);

// read() on a thread of its own, waited for at most timeout: its value, its exception, or
// InvalidSpec "<name>: no answer from the file system after N s ..." (the thread is left to end
// when the kernel lets it; it holds nothing of the caller's). ReadTextFile's time cap.
std::string WithinReadTime(const std::function<std::string()>& read, const std::string& name,
                           std::chrono::milliseconds timeout = kMaxReadTime);

// Why ReadTextFile(path, max_bytes) would refuse path ("does not exist", "is a FIFO (named
// pipe); crest reads regular files only", ...), or "" when it would read it. For the checks of a
// deploy file, which name the key before any component reads its file.
std::string TextFileProblem(const std::filesystem::path& path,
                            std::uintmax_t max_bytes = kMaxTextFileBytes);

// Text as crest's parsers read it: UTF-8 with its byte-order mark dropped and every line ending
// LF (CRLF and a lone CR are accepted). UTF-16 or UTF-32 (by byte-order mark) and bytes that are
// not UTF-8 are InvalidSpec "<name>:<line>:<column>: ..." naming the byte.
std::string NormalizedText(std::string text, const std::string& name);

}  // namespace crest
