#include "runtime/deployment_digest.hpp"

#include <openssl/evp.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "common/format.hpp"
#include "common/version.hpp"
#include "runtime/deploy.hpp"

namespace crest::runtime {
namespace {

namespace fs = std::filesystem;

constexpr uintmax_t kMaxDigestedFile = 64u << 20;  // a named file larger than this is not read
constexpr int kMaxDepth = 4;                       // files named by files named by ...

Digest Sha(const std::string& bytes) {
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(bytes.data(), bytes.size(), out, &n, EVP_sha256(), nullptr);
  Digest d{};
  std::memcpy(d.data(), out, d.size());
  return d;
}

std::string Content(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// "key = value": compared by key (its value is what differs); else the whole name.
std::string KeyOf(const std::string& name) {
  const size_t eq = name.find(" = ");
  return eq == std::string::npos ? name : name.substr(0, eq);
}
std::string ValueOf(const std::string& name) {
  const size_t eq = name.find(" = ");
  return eq == std::string::npos ? "" : name.substr(eq + 3);
}

class Collector {
 public:
  explicit Collector(const fs::path& root) : root_(root) {}

  void Value(const std::string& key, const std::string& value) {
    entries_[key + " = " + value] = Sha(value);
  }

  // A file by content under a name of its own (the deploy file: hosts may call it otherwise).
  void FileAs(const std::string& key, const fs::path& file) {
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(file, ec);
    if (ec || !fs::is_regular_file(canonical, ec)) return;
    visited_.insert(canonical);
    entries_[key] = Sha(Content(canonical));
  }

  // A file by content, and (YAML) the files it names. Missing files are no entries: the loaders
  // say what is missing, each where it is needed.
  void File(const fs::path& file, int depth = 0) {
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(file, ec);
    if (ec || !fs::is_regular_file(canonical, ec) || !visited_.insert(canonical).second) return;
    if (fs::file_size(canonical, ec) > kMaxDigestedFile || ec) return;
    entries_[Name(canonical)] = Sha(Content(canonical));
    const std::string ext = canonical.extension().string();
    if (depth >= kMaxDepth || (ext != ".yaml" && ext != ".yml")) return;
    try {
      Named(YAML::LoadFile(canonical.string()), canonical.parent_path(), depth + 1);
    } catch (const std::exception&) {
      // Not YAML after all: its content is in, and its loader will say what is wrong with it.
    }
  }

  DeploymentDigest Take() const {
    DeploymentDigest d;
    std::string all;
    for (const auto& [name, digest] : entries_) {  // std::map: in name order
      d.entries.push_back({name, digest});
      all += name;
      all += '\0';
      all.append(reinterpret_cast<const char*>(digest.data()), digest.size());
    }
    d.whole = Sha(all);
    return d;
  }

 private:
  // Relative to the deploy file's folder when inside it (hosts may install it anywhere).
  std::string Name(const fs::path& canonical) const {
    const fs::path relative = canonical.lexically_relative(root_);
    return !relative.empty() && *relative.begin() != ".." ? relative.generic_string()
                                                          : canonical.generic_string();
  }

  void Named(const YAML::Node& node, const fs::path& dir, int depth) {
    if (node.IsScalar()) {
      const std::string& text = node.Scalar();
      std::error_code ec;
      if (!text.empty() && text.size() < 4096 && text.find('\n') == std::string::npos &&
          fs::is_regular_file(dir / text, ec))
        File(dir / text, depth);
    } else if (node.IsSequence()) {
      for (const YAML::Node& item : node) Named(item, dir, depth);
    } else if (node.IsMap()) {
      for (const auto& item : node) Named(item.second, dir, depth);
    }
  }

  fs::path root_;
  std::map<std::string, Digest> entries_;
  std::set<fs::path> visited_;
};

std::string RunSettingsText(const DeploySpec& spec, uint64_t samples, bool allow_uncertified) {
  std::string buses;
  for (const HostSpec& h : spec.hosts)
    for (const ProcessSpec& p : h.processes)
      buses += (buses.empty() ? "" : ",") + p.name + "=" + p.bus;
  return std::string(transport::ToString(spec.mode)) + ", " + FormatNumber(spec.sample_rate_hz) +
         " Hz, " + std::to_string(samples) + " samples, D " +
         std::to_string(spec.latency_budget_samples) + ", deadline_periods " +
         std::to_string(spec.deadline_periods) + ", certify " + spec.certify_delay + ", domain " +
         std::to_string(spec.domain_id) + ", partition " + spec.partition + ", " +
         (spec.security
              ? std::string("secured (") + security::ToString(spec.security->protection) + ")"
              : std::string("unsecured")) +
         (allow_uncertified ? ", uncertified allowed" : "") + ", buses " + buses;
}

}  // namespace

DeploymentDigest DigestDeployment(const DeploySpec& spec, uint64_t samples,
                                  bool allow_uncertified) {
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(spec.file, ec).parent_path();
  Collector c(root);
  c.Value("crest", kVersion);
  c.Value("run", RunSettingsText(spec, samples, allow_uncertified));
  c.FileAs("the deploy file", spec.file);
  for (const auto& [component, params] : spec.params) c.File(params);
  if (!spec.qos_dir.empty())
    for (const char* name : {"fastdds.xml", "cyclonedds.xml"}) c.File(spec.qos_dir / name);
  if (spec.security) {
    const security::IdentityFiles f =
        security::FilesOf(spec.security->dir, security::kOperator, spec.security->protection);
    // By role: each host has a folder of its own (crest security export), wherever it is.
    c.FileAs("security: ca.pem", f.identity_ca);
    c.FileAs("security: " + f.governance.filename().string(), f.governance);
  }
  return c.Take();
}

std::string ShortHex(const Digest& d) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < 8; ++i) out += {kDigits[d[i] >> 4], kDigits[d[i] & 15]};
  return out;
}

void PutEntry(const DeploymentDigest& ours, uint64_t turn, messages::ComponentStatus& s) {
  s.deployment = ours.whole;
  s.entries = static_cast<uint16_t>(ours.entries.size());
  if (ours.entries.empty()) return;
  const size_t i = turn % ours.entries.size();
  s.entry = static_cast<uint16_t>(i);
  messages::SetText(s.entry_name, ours.entries[i].name);
  s.entry_digest = ours.entries[i].digest;
}

void TakeEntry(const messages::ComponentStatus& s, PeerDigest& peer) {
  if (peer.whole != s.deployment) peer = PeerDigest{};  // another deployment than it said before
  peer.whole = s.deployment;
  peer.count = s.entries;
  if (s.entry < s.entries) peer.entries[s.entry] = {messages::Text(s.entry_name), s.entry_digest};
}

std::vector<std::string> Differences(const DeploymentDigest& ours, const PeerDigest& peer,
                                     const std::string& peer_host) {
  std::map<std::string, const DigestEntry*> here;
  for (const DigestEntry& e : ours.entries) here[KeyOf(e.name)] = &e;
  std::vector<std::string> out;
  std::set<std::string> theirs;
  for (const auto& [index, e] : peer.entries) {
    const std::string key = KeyOf(e.name);
    theirs.insert(key);
    const auto it = here.find(key);
    if (it == here.end()) {
      out.push_back(e.name + ": on host " + peer_host + " only (this host has no such file)");
    } else if (it->second->digest != e.digest) {
      out.push_back(ValueOf(e.name).empty()
                        ? key + " differs: here " + ShortHex(it->second->digest) + ", on host " +
                              peer_host + " " + ShortHex(e.digest)
                        : key + " differs: here " + ValueOf(it->second->name) + ", on host " +
                              peer_host + " " + ValueOf(e.name));
    }
  }
  if (peer.Complete())
    for (const auto& [key, e] : here)
      if (!theirs.count(key))
        out.push_back(e->name + ": on this host only (host " + peer_host + " has no such file)");
  return out;
}

}  // namespace crest::runtime
