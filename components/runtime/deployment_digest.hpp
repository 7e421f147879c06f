#pragma once
// One deployment, proven at start (issue 37, item 2): every process says, in each of its statuses,
// a digest of the deployment as its host has it, and a process whose peers' digests differ from
// its own refuses to start, naming the file that differs and both digests.
//
// Before, a far host with another parameter file (another reference amplitude) ran to "ok true"
// with a loop that was not the one the stage host's crest simulate predicts.
//
// What is digested, each entry by content (SHA-256, the first 16 bytes), named as the deploy file
// names it (relative to the deploy file's folder, so that hosts may install it in other places):
//   crest = <version>                the program's version
//   run = ...                        what the command line may change: mode, rate, samples, the
//                                    latency budget, the watchdog, the certificate's delay, the
//                                    domain, the partition, every process's bus, the protection
//                                    (a "key = value" entry is compared by key: its value is shown)
//   the deploy file                  its text
//   each component's parameters      every component of the deployment, whichever host runs it
//                                    (every host has them all: LoadDeploy checks they exist)
//   each file a parameter file names a string value that names an existing regular file, relative
//                                    to the file that names it (designs, controller files, measured
//                                    responses), and the files those name, to a depth of 4
//   the QoS files                    qos_dir's fastdds.xml and cyclonedds.xml
//   security: ca.pem, governance_*  the CA and the governance document of the run's protection,
//                                    by role (each host has its own folder); identities and
//                                    permissions differ per process, by design
// The whole digest is SHA-256 over every entry's name and digest, in name order.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "transport/messages.hpp"

namespace crest::runtime {

struct DeploySpec;

using Digest = std::array<uint8_t, messages::kSealLength>;

struct DigestEntry {
  std::string name;
  Digest digest{};
};

struct DeploymentDigest {
  Digest whole{};
  std::vector<DigestEntry> entries;  // in name order
};

// What a process of spec runs: samples is the run's length, allow_uncertified its flag.
DeploymentDigest DigestDeployment(const DeploySpec& spec, uint64_t samples, bool allow_uncertified);

// The first 8 bytes as 16 hex digits (what messages show).
std::string ShortHex(const Digest& d);

// What one peer process said of its deployment so far (one entry per status, in turn).
struct PeerDigest {
  Digest whole{};
  uint16_t count = 0;
  std::map<uint16_t, DigestEntry> entries;  // by index
  bool Complete() const { return entries.size() >= count; }
};

// Puts entry index (turn % entries) of ours into a status.
void PutEntry(const DeploymentDigest& ours, uint64_t turn, messages::ComponentStatus& s);
// Takes what a status says into peer.
void TakeEntry(const messages::ComponentStatus& s, PeerDigest& peer);

// The entries of ours and a peer's that differ ("params/frequency_identifier.yaml differs: here
// 0123456789abcdef, on host analysis fedcba9876543210"; "host analysis runs crest 0.1.1, this host
// crest 0.1.0"), from what the peer said so far; empty while none is known to differ (the peer's
// other entries have not all arrived).
std::vector<std::string> Differences(const DeploymentDigest& ours, const PeerDigest& peer,
                                     const std::string& peer_host);

}  // namespace crest::runtime
