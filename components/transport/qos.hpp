#pragma once
// Topic classes and their QoS semantics (../DESIGN.md section 4), as both vendors' QoS files
// express them (deploy/qos/fastdds.xml, deploy/qos/cyclonedds.xml).
//
// | class         | reliability              | history                       | durability      |
// | samples       | BEST_EFFORT rt, RELIABLE lockstep | KEEP_LAST 1 rt, bounded KEEP_ALL lockstep | VOLATILE |
// | configuration | RELIABLE                 | KEEP_LAST 1                   | TRANSIENT_LOCAL |
// | telemetry     | RELIABLE                 | KEEP_LAST N                   | VOLATILE        |
// | health        | BEST_EFFORT              | KEEP_LAST 1                   | VOLATILE, liveliness lease >> period |
//
// The samples deadline is a watchdog of a few periods, set from the deploy file's rate.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

#include "transport/messages.hpp"

namespace crest::transport {

enum class TopicClass { kSamples, kConfiguration, kTelemetry, kHealth };
enum class Mode { kLockstep, kRealtime };

std::string_view ToString(TopicClass c);
std::string_view ToString(Mode m);

struct QosPolicy {
  bool reliable = false;
  bool keep_all = false;
  int depth = 1;            // KEEP_LAST depth
  int max_samples = -1;     // resource limit (-1: unlimited); bounds KEEP_ALL
  bool transient_local = false;
  std::optional<std::chrono::nanoseconds> deadline;          // none: infinite
  std::optional<std::chrono::nanoseconds> liveliness_lease;  // automatic liveliness; none: infinite

  bool operator==(const QosPolicy&) const = default;
  std::string Describe() const;
};

// The profile name in both QoS files for a class in a mode: "samples.lockstep",
// "samples.realtime", "configuration", "telemetry", "health".
std::string ProfileName(TopicClass c, Mode m);

// How the receiving side checks sample indices.
enum class SequenceRule {
  kPerSample,   // one message per sample: k must grow by one (gaps counted, regressions dropped)
  kBlock,       // blocks of count samples: next k = k + count
  kIncreasing,  // any increase; repeats and regressions dropped
  kNone,        // several writers: no ordering check
};

template <typename T>
struct MessageTraits;

#define CREST_TRAITS(Name, topic_name, topic_class, rule)                  \
  template <>                                                              \
  struct MessageTraits<messages::Name> {                                   \
    static constexpr messages::MessageType kType = messages::MessageType::k##Name; \
    static constexpr const char* kTypeName = #Name;                        \
    static constexpr const char* kTopic = topic_name;                      \
    static constexpr TopicClass kClass = topic_class;                      \
    static constexpr SequenceRule kSequence = rule;                        \
  };
CREST_TRAITS(EncoderCounts, "encoder_counts", TopicClass::kSamples, SequenceRule::kPerSample)
CREST_TRAITS(Position, "position", TopicClass::kSamples, SequenceRule::kPerSample)
CREST_TRAITS(ControlEffort, "control_effort", TopicClass::kSamples, SequenceRule::kPerSample)
CREST_TRAITS(DriveCommand, "drive_command", TopicClass::kSamples, SequenceRule::kPerSample)
CREST_TRAITS(Setpoint, "setpoint", TopicClass::kSamples, SequenceRule::kPerSample)
CREST_TRAITS(LoopSignals, "loop_signals", TopicClass::kTelemetry, SequenceRule::kBlock)
CREST_TRAITS(ExcitationPlan, "excitation_plan", TopicClass::kConfiguration, SequenceRule::kIncreasing)
CREST_TRAITS(FrequencyResponse, "frequency_response", TopicClass::kTelemetry, SequenceRule::kIncreasing)
CREST_TRAITS(ControllerConfig, "controller_config", TopicClass::kConfiguration, SequenceRule::kIncreasing)
CREST_TRAITS(ConfigStatus, "config_status", TopicClass::kConfiguration, SequenceRule::kIncreasing)
CREST_TRAITS(ComponentStatus, "component_status", TopicClass::kHealth, SequenceRule::kNone)
#undef CREST_TRAITS

}  // namespace crest::transport
