// The built-in standard scene: the bench rig and the carried CMU walking excerpt.
#include <cmath>
#include <sstream>

#include "hulltrack/error.hpp"
#include "hulltrack/pipeline.hpp"

namespace hulltrack {
namespace detail {
extern const char* const kStandardMotionPieces[];  // standard_motion_data.cpp
extern const int kStandardMotionPieceCount;
}  // namespace detail

const char* const kStandardMotionAttribution =
    "The data used in this project was obtained from mocap.cs.cmu.edu. The database was "
    "created with funding from NSF EIA-0196217.";

Bvh standardMotion() {
  std::string text;
  for (int i = 0; i < detail::kStandardMotionPieceCount; ++i)
    text += detail::kStandardMotionPieces[i];
  std::istringstream in(text);
  return parseBvh(in, "built-in cmu_131_01 excerpt", 1.0);  // already in metres
}

namespace {

SynthOptions standardSceneOptions(const Bvh& bvh, bool quick, const RenderOptions& render) {
  SynthOptions options;
  options.fps = 30;
  options.render = render;
  if (quick) {
    // Long enough to acquire on the T-pose, blend out of it and walk one step.
    options.hold_seconds = 0.3;
    options.blend_seconds = 0.3;
    options.end_bvh_frame = std::min(bvh.frameCount(), int(std::lround(1.0 / bvh.frame_time)) + 1);
  }
  return options;
}

}  // namespace

std::unique_ptr<SyntheticScene> makeStandardScene(
    bool quick, const RenderOptions& render, const Bvh* motion,
    const std::function<void(SynthOptions&, const Rig&)>& adjust) {
  Bvh bvh = motion ? *motion : standardMotion();
  turnMotion(bvh, kStandardSceneYaw);
  JointRoles roles = recogniseJointRoles(bvh);
  SynthOptions options = standardSceneOptions(bvh, quick, render);
  Rig rig = makeBenchRig(4);
  if (adjust) adjust(options, rig);
  return std::make_unique<SyntheticScene>(std::move(bvh), std::move(roles), std::move(rig),
                                          std::move(options));
}

Eigen::Vector3d sceneFacing(const SyntheticScene& scene) {
  const FrameTruth truth = scene.truth(0);
  const Eigen::Vector3d up = rigUp(scene.rig());
  Eigen::Vector3d left = truth.joints[int(Joint::LeftHip)] - truth.joints[int(Joint::RightHip)];
  left -= left.dot(up) * up;
  if (left.norm() < 1e-6) throw Error("scene facing: the hips of frame 0 coincide");
  // Body frame of body.hpp: facing x, left y, up z, so facing = left x up.
  return left.normalized().cross(up);
}

JointTrack sceneTruth(const SyntheticScene& scene) {
  JointTrack track;
  track.fps = scene.fps();
  for (int f = 0; f < scene.frameCount(); ++f) {
    track.frames.push_back(truthJointFrame(scene.truth(f)));
  }
  return track;
}

}  // namespace hulltrack
