#pragma once
// The topic names of a crest deployment: the one place they are spelled. Both DDS vendors match
// topics by exact name, so every endpoint takes its name from here (through a component's port
// declaration, or MessageTraits<T>::kTopic).

namespace crest::topics {

inline constexpr const char* kEncoderCounts = "encoder_counts";
inline constexpr const char* kPosition = "position";
inline constexpr const char* kControlEffort = "control_effort";
inline constexpr const char* kDriveCommand = "drive_command";
inline constexpr const char* kSetpoint = "setpoint";
inline constexpr const char* kLoopSignals = "loop_signals";
inline constexpr const char* kExcitationPlan = "excitation_plan";
inline constexpr const char* kFrequencyResponse = "frequency_response";
inline constexpr const char* kControllerConfig = "controller_config";
inline constexpr const char* kConfigStatus = "config_status";
inline constexpr const char* kComponentStatus = "component_status";

}  // namespace crest::topics
