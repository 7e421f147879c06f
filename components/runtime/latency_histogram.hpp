#pragma once
// A fixed-size histogram of durations for the real-time path: Add is a few integer operations,
// no allocation, no lock (one writer). Buckets are 1/8 octave wide from 1.024 us to about 1 s
// (2^10 .. 2^30 ns), so a quantile is known to within 12.5 %.

#include <array>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <string>

namespace crest::runtime {

class LatencyHistogram {
 public:
  static constexpr int kSubBuckets = 8;                        // per octave
  static constexpr int kOctaves = 20;                          // 1 us .. 2^20 us
  static constexpr int kBuckets = kSubBuckets * kOctaves + 2;  // + below 1 us, + above

  void Add(int64_t ns) noexcept {
    ++count_;
    if (ns > max_ns_) max_ns_ = ns;
    sum_ns_ += static_cast<double>(ns);
    counts_[static_cast<size_t>(Bucket(ns))] += 1;
  }
  uint64_t count() const { return count_; }
  int64_t max_ns() const { return max_ns_; }
  double mean_us() const { return count_ ? sum_ns_ / static_cast<double>(count_) / 1e3 : 0.0; }
  // The upper edge of the bucket holding quantile q (0..1), in us; 0 when empty.
  double QuantileUs(double q) const noexcept {
    if (count_ == 0) return 0.0;
    const double target = q * static_cast<double>(count_);
    uint64_t seen = 0;
    for (int b = 0; b < kBuckets; ++b) {
      seen += counts_[static_cast<size_t>(b)];
      if (static_cast<double>(seen) >= target) {
        const double edge = UpperEdgeUs(b);
        const double max_us = static_cast<double>(max_ns_) / 1e3;
        return edge > 0.0 && edge < max_us ? edge : max_us;
      }
    }
    return static_cast<double>(max_ns_) / 1e3;
  }
  // "n 24000, median 41.5 us, p99 88 us, p99.9 181 us, max 2103 us"
  std::string Summary() const {
    char text[160];
    std::snprintf(text, sizeof text,
                  "n %llu, median %.1f us, p99 %.1f us, p99.9 %.1f us, max %.1f us",
                  static_cast<unsigned long long>(count_), QuantileUs(0.5), QuantileUs(0.99),
                  QuantileUs(0.999), static_cast<double>(max_ns_) / 1e3);
    return text;
  }
  // Summary()'s text read back from the start of text: false when it does not start with one.
  struct Quantiles {
    unsigned long long n = 0;
    double p50_us = 0.0, p99_us = 0.0, p999_us = 0.0, max_us = 0.0;
  };
  static bool ParseSummary(const char* text, Quantiles& q) {
    return std::sscanf(text, "n %llu, median %lf us, p99 %lf us, p99.9 %lf us, max %lf us", &q.n,
                       &q.p50_us, &q.p99_us, &q.p999_us, &q.max_us) == 5;
  }

 private:
  static constexpr int kFirstOctave = 10;  // 2^10 ns
  static int Bucket(int64_t ns) noexcept {
    if (ns < (int64_t{1} << kFirstOctave)) return 0;
    const auto v = static_cast<uint64_t>(ns);
    const int msb = static_cast<int>(std::bit_width(v)) - 1;
    // The three bits after the leading one.
    const int sub = static_cast<int>((v >> (msb - 3)) & 7u);
    const int b = 1 + (msb - kFirstOctave) * kSubBuckets + sub;
    return b < kBuckets - 1 ? b : kBuckets - 1;
  }
  static double UpperEdgeUs(int b) noexcept {
    if (b == 0) return 1.024;
    if (b == kBuckets - 1) return 0.0;  // overflow: the caller uses max
    const int octave = (b - 1) / kSubBuckets + kFirstOctave, sub = (b - 1) % kSubBuckets;
    return static_cast<double>(int64_t{1} << octave) * (1.0 + (sub + 1) / 8.0) / 1e3;
  }
  std::array<uint64_t, kBuckets> counts_{};
  uint64_t count_ = 0;
  int64_t max_ns_ = 0;
  double sum_ns_ = 0.0;
};

}  // namespace crest::runtime
