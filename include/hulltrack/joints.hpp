#pragma once
// The joint centres hulltrack evaluates and reports: the paper's twelve Table-1 joints
// (shoulders, elbows, hands = wrists, hips, knees, feet = ankles) plus pelvis, neck and
// head. Both the synthetic ground truth and the tracker's output use these names.
#include <array>
#include <string_view>

namespace hulltrack {

enum class Joint : int {
  RightShoulder, LeftShoulder, RightElbow, LeftElbow, RightWrist, LeftWrist,
  RightHip, LeftHip, RightKnee, LeftKnee, RightAnkle, LeftAnkle,
  Pelvis, Neck, Head,
};
inline constexpr int kJointCount = 15;
// The first twelve are the paper's Table 1, in its row order.
inline constexpr int kTableOneJointCount = 12;

// Stable names used in every file format ("right_shoulder", ...).
inline constexpr std::array<std::string_view, kJointCount> kJointNames = {
    "right_shoulder", "left_shoulder", "right_elbow", "left_elbow", "right_wrist",
    "left_wrist",     "right_hip",     "left_hip",    "right_knee", "left_knee",
    "right_ankle",    "left_ankle",    "pelvis",      "neck",       "head"};
// The paper's row labels ("Right Shoulder", ..., "Right Hand", ..., "Right Foot").
inline constexpr std::array<std::string_view, kJointCount> kJointLabels = {
    "Right Shoulder", "Left Shoulder", "Right Elbow", "Left Elbow", "Right Hand",
    "Left Hand",      "Right Hip",     "Left Hip",    "Right Knee", "Left Knee",
    "Right Foot",     "Left Foot",     "Pelvis",      "Neck",       "Head"};

inline constexpr std::string_view jointName(Joint j) { return kJointNames[int(j)]; }

}  // namespace hulltrack
