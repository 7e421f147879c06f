#include "runtime/status_seal.hpp"

#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstring>
#include <random>
#include <string_view>

#include "common/errors.hpp"
#include "runtime/deploy.hpp"
#include "transport/wire_fields.hpp"

namespace crest::runtime {
namespace {

constexpr size_t kMinRunId = 16, kMaxRunId = 64;

std::string Hex(const unsigned char* bytes, size_t n) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < n; ++i) out += {kDigits[bytes[i] >> 4], kDigits[bytes[i] & 15]};
  return out;
}

// The bytes a seal covers: every field but the seal, integers little-endian, each array whole (a
// fixed array travels whole, so both ends see the same bytes after a text's end).
class SealText {
 public:
  explicit SealText(const std::string& process) {
    Append(std::string_view("crest status"));
    Append(std::string_view(process));
  }
  void Field(const char* name, const auto& value) {
    if (std::string_view(name) != "seal") Value(transport::wire::WireValue(value));
  }
  const std::string& bytes() const { return bytes_; }

 private:
  void Append(std::string_view text) {
    bytes_ += text;
    bytes_ += '\0';
  }
  template <typename T>
  void Value(const T& v) {
    if constexpr (std::is_floating_point_v<T>) {
      uint64_t bits = 0;
      static_assert(sizeof(T) == sizeof bits);
      std::memcpy(&bits, &v, sizeof bits);
      Value(bits);
    } else if constexpr (std::is_integral_v<T>) {
      const auto u = static_cast<uint64_t>(v);
      for (int i = 0; i < 8; ++i) bytes_ += static_cast<char>((u >> (8 * i)) & 0xff);
    } else {  // std::array of char or uint8_t
      bytes_.append(reinterpret_cast<const char*>(v.data()), v.size());
    }
  }
  std::string bytes_;
};

}  // namespace

std::string RunTag(const std::string& run_id) {
  const std::string text = std::string("crest run tag") + '\0' + run_id;
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(text.data(), text.size(), digest, &n, EVP_sha256(), nullptr);
  return "r" + Hex(digest, 8).substr(0, 15);
}

std::string NewRunId() {
  std::random_device device;  // /dev/urandom
  unsigned char bytes[16];
  for (unsigned char& b : bytes) b = static_cast<unsigned char>(device());
  return Hex(bytes, sizeof bytes);
}

void CheckRunId(const std::string& run_id, const std::string& where) {
  const bool characters = std::all_of(run_id.begin(), run_id.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-';
  });
  if (run_id.size() < kMinRunId || run_id.size() > kMaxRunId || !characters)
    throw InvalidSpec(where + ": a run id is 16 to 64 of [A-Za-z0-9_-] (this one has " +
                      std::to_string(run_id.size()) + " characters" +
                      (characters ? "" : ", some outside that set") +
                      "); it is the run's secret: make one with crest run-id");
}

std::string LauncherProcess(const std::string& host) { return "launcher@" + host; }

uint64_t StatusIndexBase() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

StatusSeal::StatusSeal(const DeploySpec& spec)
    : key_(std::string("crest status key") + '\0' + spec.run_id) {
  for (const HostSpec& h : spec.hosts) {
    speakers_["launcher"].push_back(LauncherProcess(h.name));
    for (const ProcessSpec& p : h.processes)
      for (const std::string& c : p.components) speakers_[c].push_back(p.name);
  }
}

std::array<uint8_t, messages::kSealLength> StatusSeal::SealOf(const messages::ComponentStatus& s,
                                                              const std::string& process) const {
  SealText text(process);
#define CREST_SEAL_FIELD(name) text.Field(#name, s.name);
  CREST_WIRE_FIELDS_ComponentStatus(CREST_SEAL_FIELD)
#undef CREST_SEAL_FIELD
      unsigned char mac[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  HMAC(EVP_sha256(), key_.data(), static_cast<int>(key_.size()),
       reinterpret_cast<const unsigned char*>(text.bytes().data()), text.bytes().size(), mac, &n);
  std::array<uint8_t, messages::kSealLength> seal{};
  std::memcpy(seal.data(), mac, seal.size());
  return seal;
}

void StatusSeal::Seal(messages::ComponentStatus& s, const std::string& process) const {
  s.seal = SealOf(s, process);
}

bool StatusSeal::Admit(const messages::ComponentStatus& s) {
  std::string name = messages::Text(s.name);
  const auto it = speakers_.find(name);
  if (it != speakers_.end()) {
    for (const std::string& process : it->second) {
      if (SealOf(s, process) != s.seal) continue;
      uint64_t& newest = newest_[process];
      if (s.k <= newest) break;  // sealed by it, but not new: a replay
      newest = s.k;
      last_speaker_ = process;
      return true;
    }
  }
  ++refused_;
  // (Words for a failure message: whatever a forger wrote, only printable characters.)
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') c = '?';
  if (refused_names_.size() < 8 &&
      std::find(refused_names_.begin(), refused_names_.end(), name) == refused_names_.end())
    refused_names_.push_back(name);
  return false;
}

}  // namespace crest::runtime
