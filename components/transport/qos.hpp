#pragma once
// Topic classes and their QoS semantics (../DESIGN.md section 4), as both vendors' QoS files
// express them (deploy/qos/fastdds.xml, deploy/qos/cyclonedds.xml).
//
// | class         | reliability              | history                       | durability      |
// | samples       | BEST_EFFORT rt, RELIABLE lockstep | KEEP_LAST 1 rt, bounded KEEP_ALL lockstep |
// VOLATILE | | configuration | RELIABLE                 | KEEP_LAST 1                   |
// TRANSIENT_LOCAL | | telemetry     | RELIABLE                 | KEEP_LAST N                   |
// VOLATILE        | | health        | BEST_EFFORT              | KEEP_LAST 1                   |
// VOLATILE, liveliness lease >> period |
//
// The samples deadline is a watchdog of a few periods, set from the deploy file's rate.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

#include "transport/messages.hpp"
#include "transport/topics.hpp"

namespace crest::transport {

enum class TopicClass { kSamples, kConfiguration, kTelemetry, kHealth };
enum class Mode { kLockstep, kRealtime };

std::string_view ToString(TopicClass c);
std::string_view ToString(Mode m);

struct QosPolicy {
  bool reliable = false;
  bool keep_all = false;
  int depth = 1;         // KEEP_LAST depth
  int max_samples = -1;  // resource limit (-1: unlimited); bounds KEEP_ALL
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

// Each message type: its type tag and name, its default topic, its QoS class and how receivers
// check its sample indices.
template <typename T>
struct MessageTraits;

template <>
struct MessageTraits<messages::EncoderCounts> {
  static constexpr messages::MessageType kType = messages::MessageType::kEncoderCounts;
  static constexpr const char* kTypeName = "EncoderCounts";
  static constexpr const char* kTopic = topics::kEncoderCounts;
  static constexpr TopicClass kClass = TopicClass::kSamples;
  static constexpr SequenceRule kSequence = SequenceRule::kPerSample;
};

template <>
struct MessageTraits<messages::Position> {
  static constexpr messages::MessageType kType = messages::MessageType::kPosition;
  static constexpr const char* kTypeName = "Position";
  static constexpr const char* kTopic = topics::kPosition;
  static constexpr TopicClass kClass = TopicClass::kSamples;
  static constexpr SequenceRule kSequence = SequenceRule::kPerSample;
};

template <>
struct MessageTraits<messages::ControlEffort> {
  static constexpr messages::MessageType kType = messages::MessageType::kControlEffort;
  static constexpr const char* kTypeName = "ControlEffort";
  static constexpr const char* kTopic = topics::kControlEffort;
  static constexpr TopicClass kClass = TopicClass::kSamples;
  static constexpr SequenceRule kSequence = SequenceRule::kPerSample;
};

template <>
struct MessageTraits<messages::DriveCommand> {
  static constexpr messages::MessageType kType = messages::MessageType::kDriveCommand;
  static constexpr const char* kTypeName = "DriveCommand";
  static constexpr const char* kTopic = topics::kDriveCommand;
  static constexpr TopicClass kClass = TopicClass::kSamples;
  static constexpr SequenceRule kSequence = SequenceRule::kPerSample;
};

template <>
struct MessageTraits<messages::Setpoint> {
  static constexpr messages::MessageType kType = messages::MessageType::kSetpoint;
  static constexpr const char* kTypeName = "Setpoint";
  static constexpr const char* kTopic = topics::kSetpoint;
  static constexpr TopicClass kClass = TopicClass::kSamples;
  static constexpr SequenceRule kSequence = SequenceRule::kPerSample;
};

template <>
struct MessageTraits<messages::LoopSignals> {
  static constexpr messages::MessageType kType = messages::MessageType::kLoopSignals;
  static constexpr const char* kTypeName = "LoopSignals";
  static constexpr const char* kTopic = topics::kLoopSignals;
  static constexpr TopicClass kClass = TopicClass::kTelemetry;
  static constexpr SequenceRule kSequence = SequenceRule::kBlock;
};

template <>
struct MessageTraits<messages::ExcitationPlan> {
  static constexpr messages::MessageType kType = messages::MessageType::kExcitationPlan;
  static constexpr const char* kTypeName = "ExcitationPlan";
  static constexpr const char* kTopic = topics::kExcitationPlan;
  static constexpr TopicClass kClass = TopicClass::kConfiguration;
  static constexpr SequenceRule kSequence = SequenceRule::kIncreasing;
};

template <>
struct MessageTraits<messages::FrequencyResponse> {
  static constexpr messages::MessageType kType = messages::MessageType::kFrequencyResponse;
  static constexpr const char* kTypeName = "FrequencyResponse";
  static constexpr const char* kTopic = topics::kFrequencyResponse;
  static constexpr TopicClass kClass = TopicClass::kTelemetry;
  static constexpr SequenceRule kSequence = SequenceRule::kIncreasing;
};

template <>
struct MessageTraits<messages::ControllerConfig> {
  static constexpr messages::MessageType kType = messages::MessageType::kControllerConfig;
  static constexpr const char* kTypeName = "ControllerConfig";
  static constexpr const char* kTopic = topics::kControllerConfig;
  static constexpr TopicClass kClass = TopicClass::kConfiguration;
  static constexpr SequenceRule kSequence = SequenceRule::kIncreasing;
};

template <>
struct MessageTraits<messages::ConfigStatus> {
  static constexpr messages::MessageType kType = messages::MessageType::kConfigStatus;
  static constexpr const char* kTypeName = "ConfigStatus";
  static constexpr const char* kTopic = topics::kConfigStatus;
  static constexpr TopicClass kClass = TopicClass::kConfiguration;
  static constexpr SequenceRule kSequence = SequenceRule::kIncreasing;
};

template <>
struct MessageTraits<messages::ComponentStatus> {
  static constexpr messages::MessageType kType = messages::MessageType::kComponentStatus;
  static constexpr const char* kTypeName = "ComponentStatus";
  static constexpr const char* kTopic = topics::kComponentStatus;
  static constexpr TopicClass kClass = TopicClass::kHealth;
  static constexpr SequenceRule kSequence = SequenceRule::kNone;
};

}  // namespace crest::transport
