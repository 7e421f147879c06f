#pragma once
// Statuses that a participant outside the run cannot forge (issue 35, item 2; findings 3 and 4).
//
// The start barrier, the launcher's judgement of the run and the scope all go by component_status:
// a process starts the clock once every component reports running, and a launcher ends the run when
// its components report finished. A name in a status proves nothing (anyone on the domain can
// write one), so every status is sealed by the process that says it and taken only from there:
//
//   seal = the first 16 bytes of HMAC-SHA-256(key:  "crest status key" NUL run-id,
//                                             text: "crest status" NUL process NUL fields)
//
// with the fields in the IDL's order, the seal left out: each integer (the state too) as 8 bytes
// little-endian, each double as its 8 bytes, each array whole (tests/unit/runtime/
// status_seal_test.cpp recomputes it with Python's hmac from these words).
//
// The run id is the run's secret: crest launch makes a fresh one for a one-host run and hands it to
// its processes in their environment (CREST_RUN_ID, never on a command line, where `ps` shows it);
// the hosts of a multi-host run are given the same one (crest run-id makes one). The run's DDS
// partition carries only its tag (RunTag), so the discovery traffic does not give it away. A status
// counts only when its seal is that of the process the deployment places the component in (any
// host's launcher for "launcher"), and only when it is newer than every status taken from that
// process (a status replayed later is not): indices start at the wall clock's nanoseconds when the
// process starts (StatusIndexBase), so a process restarted within the run is newer than the one it
// replaces. Processes started without a run id (systemd units without CREST_RUN_ID) seal under an
// empty id, which protects nothing: their log says so.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "transport/messages.hpp"

namespace crest::runtime {

struct DeploySpec;

// The environment variable a run id is taken from (after --run-id, which `ps` shows to everyone).
inline constexpr const char* kRunIdVariable = "CREST_RUN_ID";

// The public tag of a run id: "r" and 15 hex digits of its SHA-256. The run's DDS partition is
// "<partition>.<tag>"; summaries, launch.json and the scope show the tag, never the id.
std::string RunTag(const std::string& run_id);

// A fresh run id: 32 hex digits (128 bits) from the kernel's random source.
std::string NewRunId();

// A run id given by the user (from `where`: "--run-id", "CREST_RUN_ID"): 16 to 64 of
// [A-Za-z0-9_-], else InvalidSpec naming where it came from. (Not shown back: it is a secret.)
void CheckRunId(const std::string& run_id, const std::string& where);

// The name a host's launcher seals its statuses under.
std::string LauncherProcess(const std::string& host);

// The first status index of a process: the wall clock in ns (a later start says higher indices).
uint64_t StatusIndexBase();

class StatusSeal {
 public:
  StatusSeal() = default;
  // The processes of spec (and its hosts' launchers), keyed by spec.run_id.
  explicit StatusSeal(const DeploySpec& spec);

  // s sealed as said by process (a process of the deployment, or LauncherProcess(host)).
  void Seal(messages::ComponentStatus& s, const std::string& process) const;
  // True: s is sealed by the process its component is in and newer than every status taken from
  // that process; else it is counted (refused) and must not be believed.
  bool Admit(const messages::ComponentStatus& s);

  uint64_t refused() const noexcept { return refused_; }
  // The process that sealed the status Admit last took (a process's name, or a launcher's).
  const std::string& last_speaker() const noexcept { return last_speaker_; }
  // The component names the refused statuses claimed (up to 8), for the failure's words.
  const std::vector<std::string>& refused_names() const noexcept { return refused_names_; }

 private:
  std::array<uint8_t, messages::kSealLength> SealOf(const messages::ComponentStatus& s,
                                                    const std::string& process) const;

  std::string key_;
  std::map<std::string, std::vector<std::string>> speakers_;  // status name -> who may say it
  std::map<std::string, uint64_t> newest_;                    // process -> newest index taken
  uint64_t refused_ = 0;
  std::vector<std::string> refused_names_;
  std::string last_speaker_;
};

}  // namespace crest::runtime
