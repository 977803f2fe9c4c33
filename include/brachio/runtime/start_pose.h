#pragma once
/// @file How a task starts on the ladder, as the runtime, the simulated robot, the emulator and
/// the verify studies take it, with its one spelling in flags, files and logs.

#include <string>

#include "brachio/common/enum_names.h"

namespace brachio::runtime {

enum class StartPose {
  kCeiling,  ///< both hands on bars 0 and 1: arm A on bar 1 (pivot), arm B on bar 0 (rear)
  kHanging,  ///< arm A on bar 0, at rest straight down, arm B free
};
inline constexpr ChoiceName<StartPose> kStartPoseNames[] = {{"ceiling", StartPose::kCeiling},
                                                            {"hanging", StartPose::kHanging}};
constexpr NameList<StartPose> Names(StartPose) noexcept { return kStartPoseNames; }

/// The start pose as a task's options name it.
using TaskStart = StartPose;

/// The start pose named `text` ("ceiling" or "hanging"); throws InputError(source, field,
/// "'text': expected ceiling or hanging") otherwise. `source` is a flag ("--start") or a file.
inline StartPose ParseStartPose(const std::string& text, const std::string& source, const std::string& field = "") {
  return ParseChoice<StartPose>(text, source, field);
}

}  // namespace brachio::runtime
