// A participant that is not part of any deployment, for the trust tests: it writes forged samples
// on a deployment's domain and partition (Cyclone DDS, loopback).
//
//   crest_test_attacker DOMAIN PARTITION TOPIC K VALUE COUNT
//     TOPIC drive_command or control_effort: COUNT samples with index K and value VALUE, 1 ms
//     apart;
//   crest_test_attacker DOMAIN PARTITION follow VALUE SECONDS
//     a second actuator: a drive command of VALUE for every encoder sample it hears, for SECONDS.
//   crest_test_attacker DOMAIN PARTITION controller_config K P COUNT
//     a live update p = P at sample K (gamma 0.5), COUNT times 1 ms apart;
//   crest_test_attacker DOMAIN PARTITION loop_signals K VALUE COUNT
//     COUNT blocks of loop signals from sample K on (consecutive, y = VALUE), 1 ms apart: a forged
//     record for crest launch --record;
//   crest_test_attacker DOMAIN PARTITION status STATE SECONDS
//     statuses in STATE (finished, running) with zero counters for each of the five components,
//     every 2 ms for SECONDS: a forged supervision;
//   crest_test_attacker DOMAIN PARTITION listen SECONDS
//     a reader of encoder_counts and loop_signals: prints how many samples it heard.
// PARTITION: the run's, "crest.<run id>" (an attacker who read it from the discovery traffic).
// CREST_ATTACKER_BUS=fastdds: on Fast DDS instead. CREST_ATTACKER_IDENTITY=DIR:NAME: with that
// identity of a security folder (an insider holding, say, the encoder's files); an endpoint its
// permissions do not grant is refused: "refused: ..." and exit code 3.
// CREST_ATTACKER_DEADLINE_PERIODS=N: the deployment's deadline_periods when not 100 (DDS matches a
// reader only with a writer whose deadline is no longer than the reader's: the attacker knows it).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "security/security.hpp"
#include "transport/bus.hpp"
#include "transport/topics.hpp"

using namespace crest;
using namespace std::chrono_literals;

int Attack(const transport::BusOptions& o, int argc, char** argv);

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(
        stderr,
        "usage: crest_test_attacker DOMAIN TOPIC K VALUE COUNT | DOMAIN follow VALUE SECONDS\n");
    return 2;
  }
  transport::BusOptions o;
  o.backend = "cyclonedds";
  o.domain_id = std::atoi(argv[1]);
  o.partition = argv[2];
  ++argv, --argc;  // the rest as without the partition
  o.qos_dir = CREST_SOURCE_DIR "/deploy/qos";
  o.mode = transport::Mode::kRealtime;
  o.sample_rate_hz = 4000.0;
  o.deadline_periods = 100;
  o.participant_name = "attacker";
  o.network.interface = "127.0.0.1";
  if (const char* b = std::getenv("CREST_ATTACKER_BUS")) o.backend = b;
  if (const char* d = std::getenv("CREST_ATTACKER_DEADLINE_PERIODS"))
    o.deadline_periods = std::atoi(d);
  if (const char* id = std::getenv("CREST_ATTACKER_IDENTITY")) {
    const std::string spec = id;
    const size_t colon = spec.rfind(':');
    o.security = security::FilesOf(spec.substr(0, colon), spec.substr(colon + 1),
                                   security::Protection::kEncrypt);
  }
  try {
    return Attack(o, argc, argv);
  } catch (const std::exception& e) {
    std::printf("refused: %s\n", e.what());
    return 3;
  }
}

int Attack(const transport::BusOptions& o, int argc, char** argv) {
  const auto bus = transport::Bus::Create(o);
  const std::string topic = argv[2];
  if (topic == "listen") {
    auto counts = bus->CreateSubscriber<messages::EncoderCounts>(topics::kEncoderCounts);
    auto signals = bus->CreateSubscriber<messages::LoopSignals>(topics::kLoopSignals);
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(std::atof(argv[3]));
    uint64_t heard = 0;
    while (std::chrono::steady_clock::now() < until) {
      messages::EncoderCounts c;
      messages::LoopSignals l;
      while (counts.Take(c) == transport::ReadStatus::kNew) ++heard;
      while (signals.Take(l) == transport::ReadStatus::kNew) ++heard;
      std::this_thread::sleep_for(1ms);
    }
    std::printf("heard %llu\n", static_cast<unsigned long long>(heard));
    return 0;
  }
  if (topic == "status") {
    auto status = bus->CreatePublisher<messages::ComponentStatus>(topics::kComponentStatus);
    const std::string state = argv[3];
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(std::atof(argv[4]));
    uint64_t sent = 0;
    while (std::chrono::steady_clock::now() < until) {
      for (const char* name : {"plant_emulator", "encoder_acquisition", "reset_controller",
                               "actuator_output", "frequency_identifier"}) {
        messages::ComponentStatus st;
        st.k = (uint64_t{1} << 40) + sent;  // beyond any real status index
        std::snprintf(st.name.data(), st.name.size(), "%s", name);
        st.state = state == "finished" ? messages::ComponentState::kFinished
                                       : messages::ComponentState::kRunning;
        sent += status.Write(st) ? 1 : 0;
      }
      std::this_thread::sleep_for(2ms);
    }
    std::printf("statuses sent: %llu\n", static_cast<unsigned long long>(sent));
    return 0;
  }
  if (topic == "follow") {
    auto counts = bus->CreateSubscriber<messages::EncoderCounts>(topics::kEncoderCounts);
    auto drive = bus->CreatePublisher<messages::DriveCommand>(topics::kDriveCommand);
    const double value = std::atof(argv[3]);
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(std::atof(argv[4]));
    uint64_t sent = 0;
    while (std::chrono::steady_clock::now() < until) {
      messages::EncoderCounts c;
      if (counts.Wait(c, 10ms) != transport::ReadStatus::kNew) continue;
      messages::DriveCommand d;
      d.k = c.k;
      d.command = value;
      d.flags = messages::DriveFlag::kValid;
      sent += drive.Write(d) ? 1 : 0;
    }
    std::printf("followed: %llu drive commands sent\n", static_cast<unsigned long long>(sent));
    return 0;
  }
  if (argc < 6) return 2;  // DOMAIN TOPIC K VALUE COUNT after the shift
  const uint64_t k = std::strtoull(argv[3], nullptr, 10);
  const double value = std::atof(argv[4]);
  const int count = std::atoi(argv[5]);
  if (topic == "loop_signals") {
    auto signals = bus->CreatePublisher<messages::LoopSignals>(topics::kLoopSignals);
    std::printf("publishing %s\n", topic.c_str());
    int sent = 0;
    for (int i = 0; i < count; ++i, std::this_thread::sleep_for(1ms)) {
      messages::LoopSignals b;
      b.k = k + static_cast<uint64_t>(i) * messages::kLoopBlockSamples;
      b.count = messages::kLoopBlockSamples;
      b.y.fill(value);
      sent += signals.Write(b) ? 1 : 0;
    }
    std::printf("sent %d\n", sent);
    return 0;
  }
  if (topic == "controller_config") {
    // A live update p = VALUE at sample K, as crest launch --update sends it.
    auto config = bus->CreatePublisher<messages::ControllerConfig>(topics::kControllerConfig);
    std::printf("publishing %s\n", topic.c_str());
    messages::ControllerConfig c;
    c.k = k;
    c.config_id = 7;
    c.kind = messages::ConfigKind::kFractions;
    c.gamma = 0.5;
    c.p = value;
    int sent = 0;
    for (int i = 0; i < count; ++i, std::this_thread::sleep_for(1ms))
      sent += config.Write(c) ? 1 : 0;
    std::printf("sent %d\n", sent);
    return 0;
  }
  auto drive = bus->CreatePublisher<messages::DriveCommand>(topics::kDriveCommand);
  auto effort = bus->CreatePublisher<messages::ControlEffort>(topics::kControlEffort);
  std::printf("publishing %s\n", topic.c_str());
  std::fflush(stdout);
  int sent = 0;
  for (int i = 0; i < count; ++i) {
    if (topic == "drive_command") {
      messages::DriveCommand d;
      d.k = k;
      d.command = value;
      d.flags = messages::DriveFlag::kValid;
      sent += drive.Write(d) ? 1 : 0;
    } else {
      messages::ControlEffort e;
      e.k = k;
      e.effort = value;
      e.flags = messages::EffortFlag::kValid;
      sent += effort.Write(e) ? 1 : 0;
    }
    std::this_thread::sleep_for(1ms);
  }
  std::printf("sent %d\n", sent);
  return 0;
}
