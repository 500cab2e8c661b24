// Staging a motion in a rig (SynthOptions' stature, yaw, floor and offset; stagingWarnings)
// and the `hulltrack synth` flags that reach them.
#include <fmt/core.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "hulltrack/error.hpp"
#include "hulltrack/pipeline.hpp"
#include "hulltrack/synth.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

namespace fs = std::filesystem;

SynthOptions shortScene() {
  SynthOptions o;
  o.hold_seconds = 0.2;
  o.blend_seconds = 0.2;
  o.end_bvh_frame = 30;  // half a second of the 60 Hz excerpt
  o.empty_scene_frames = 1;
  return o;
}

SyntheticScene makeScene(const SynthOptions& options) {
  const Bvh bvh = standardMotion();
  return SyntheticScene(bvh, recogniseJointRoles(bvh), makeBenchRig(4), options);
}

// Lowest point of the body surface over every frame, along world up.
double lowestPoint(const SyntheticScene& scene) {
  double low = 1e9;
  for (int f = 0; f < scene.frameCount(); ++f)
    for (const BodyPrimitive& p : scene.body(f))
      low = std::min(low, primitiveExtent(p, Eigen::Vector3d::UnitZ()).first);
  return low;
}

Eigen::Vector2d rootMiddle(const SyntheticScene& scene) {
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (int f = 0; f < scene.frameCount(); ++f) {
    const FrameTruth t = scene.truth(f);
    if (t.phase != "motion") continue;
    lo = lo.cwiseMin(t.bvh_joints[0].head<2>());
    hi = hi.cwiseMax(t.bvh_joints[0].head<2>());
  }
  return 0.5 * (lo + hi);
}

TEST(Staging, StatureScalesTheSkeletonToThatStandingHeight) {
  Bvh bvh = standardMotion();
  const JointRoles roles = recogniseJointRoles(bvh);
  const double own = bvhStature(bvh, roles);
  EXPECT_GT(own, 1.3);
  EXPECT_LT(own, 2.1);
  scaleMotion(bvh, 1.8 / own);
  EXPECT_NEAR(bvhStature(bvh, roles), 1.8, 1e-9);
  // Through the scene: the T-pose (the rest pose's heights) stands that tall.
  SynthOptions o = shortScene();
  o.stature = 1.6;
  o.floor_motion = true;
  const SyntheticScene scene = makeScene(o);
  double low = 1e9, high = -1e9;
  for (const BodyPrimitive& p : scene.body(0)) {
    const auto [lo, hi] = primitiveExtent(p, Eigen::Vector3d::UnitZ());
    low = std::min(low, lo), high = std::max(high, hi);
  }
  // The T-pose spreads the legs by 8 degrees, so it stands a little lower than at rest.
  EXPECT_NEAR(high - low, 1.6, 0.02);
  EXPECT_LT(high - low, 1.6 + 1e-9);
  EXPECT_THROW(scaleMotion(bvh, 0), Error);
}

// Lifts a motion by `dy` (BVH up, metres) in the file: through the root's Yposition channel,
// which places the root (its OFFSET is only the rest position, as Blender reads it).
void liftInFile(Bvh& bvh, double dy) {
  const BvhJoint& root = bvh.joints[0];
  for (std::size_t c = 0; c < root.channels.size(); ++c)
    if (root.channels[c] == BvhChannel::Yposition) {
      bvh.motion.col(root.first_channel + int(c)).array() += dy;
      return;
    }
  FAIL() << "the root has no Yposition channel";
}

TEST(Staging, FloorPutsTheLowestPointOnTheFloorAndKeepHeightDoesNot) {
  SynthOptions o = shortScene();
  o.floor_motion = true;
  EXPECT_NEAR(lowestPoint(makeScene(o)), 0.0, 1e-9);
  // Lifted by 0.3 m in the file: kept without floor_motion, undone with it.
  Bvh lifted = standardMotion();
  liftInFile(lifted, 0.3);
  const JointRoles roles = recogniseJointRoles(lifted);
  o.floor_motion = false;
  const double kept = lowestPoint(SyntheticScene(lifted, roles, makeBenchRig(4), o));
  o.floor_motion = true;
  const double floored = lowestPoint(SyntheticScene(lifted, roles, makeBenchRig(4), o));
  EXPECT_NEAR(floored, 0.0, 1e-9);
  EXPECT_GT(kept, 0.25);
}

TEST(Staging, YawTurnsTheFacingAndOffsetMovesThePathFromTheFocus) {
  SynthOptions o = shortScene();
  const SyntheticScene plain = makeScene(o);
  o.yaw = M_PI / 2;
  o.offset = Eigen::Vector2d(0.5, -0.25);
  const SyntheticScene staged = makeScene(o);
  const Eigen::Vector3d a = sceneFacing(plain), b = sceneFacing(staged);
  EXPECT_NEAR(std::remainder(std::atan2(b.y(), b.x()) - std::atan2(a.y(), a.x()), 2 * M_PI),
              M_PI / 2, 1e-6);
  // The bench rig's focus is (0, 0, 1): the middle of the root's path (of the BVH frames;
  // the 30 fps output samples them) is there, or the offset from there.
  EXPECT_LT(rootMiddle(plain).norm(), 0.02);
  o.yaw = 0;
  EXPECT_NEAR((rootMiddle(makeScene(o)) - rootMiddle(plain) - o.offset).norm(), 0.0, 1e-9);
  // Bad staging is refused up front.
  SynthOptions bad = shortScene();
  bad.stature = 0.3;
  EXPECT_THROW(makeScene(bad), Error);
  bad = shortScene();
  bad.centre_motion = false;
  bad.offset = Eigen::Vector2d(1, 0);
  EXPECT_THROW(makeScene(bad), Error);
  bad = shortScene();
  bad.yaw = NAN;
  EXPECT_THROW(makeScene(bad), Error);
}

TEST(Staging, WarningsNameTheVolumeAndTheCamerasTheBodyLeaves) {
  SynthOptions o = shortScene();
  o.floor_motion = true;
  const Eigen::Vector3d lo(-1.6, -1.6, 0), hi(1.6, 1.6, 2.2);
  EXPECT_TRUE(stagingWarnings(makeScene(o), lo, hi).empty());
  // 1.5 m towards +x: past the volume's face at 1.6 m with the arms out, and too close
  // to cam1 and cam4 (at 45 and 315 degrees, 3.5 m out) to be seen whole.
  o.offset = Eigen::Vector2d(1.5, 0);
  const std::vector<std::string> w = stagingWarnings(makeScene(o), lo, hi);
  ASSERT_FALSE(w.empty());
  EXPECT_NE(w[0].find("capture volume"), std::string::npos) << w[0];
  bool cam1 = false;
  for (const std::string& line : w)
    cam1 = cam1 || line.find("camera cam1's view") != std::string::npos;
  EXPECT_TRUE(cam1) << fmt::format("{}", fmt::join(w, "\n"));
}

TEST(Staging, SynthFlagsStageTheMotionAndWarn) {
  const fs::path dir = test::tempDir();
  const fs::path bvh = dir / "walk.bvh";
  Bvh motion = standardMotion();
  // A short clip, lifted 0.5 m off the floor in the file.
  motion.motion.conservativeResize(30, Eigen::NoChange);
  liftInFile(motion, 0.5);
  writeBvh(motion, bvh);
  std::string log;
  const std::string common = fmt::format(
      "synth --quiet --motion {} --hold 0.2 --blend 0.2 --empty-frames 1 ", bvh.string());
  ASSERT_EQ(
      test::runCli(common + "--stature 1.7 --yaw 90 --offset 0,0 --out " + (dir / "a").string(),
                   &log),
      0)
      << log;
  EXPECT_EQ(log.find("warning"), std::string::npos) << log;
  const JointTrack truth = readTruth(dir / "a");
  double low = 1e9;
  for (const JointFrame& f : truth.frames)
    for (const auto& j : f.joints) low = std::min(low, (*j).z());
  EXPECT_LT(low, 0.15);  // the ankles near the floor
  // --keep-height keeps the 0.5 m; the bench box then has the head out of its top, and
  // the far offset takes the body out of the volume: warnings, exit 0.
  ASSERT_EQ(
      test::runCli(common + "--keep-height --offset 1.2,0 --out " + (dir / "b").string(), &log), 0)
      << log;
  EXPECT_NE(log.find("warning: the body leaves the capture volume"), std::string::npos) << log;
  double low_kept = 1e9;
  for (const JointFrame& f : readTruth(dir / "b").frames)
    for (const auto& j : f.joints) low_kept = std::min(low_kept, (*j).z());
  EXPECT_GT(low_kept, 0.4);
  // Bad values, each named.
  test::expectRefused(common + "--yaw 400 --out " + (dir / "c").string(), "--yaw");
  test::expectRefused(common + "--stature 0.2 --out " + (dir / "c").string(), "--stature");
  test::expectRefused(common + "--offset 1 --out " + (dir / "c").string(), "--offset");
  test::expectRefused(common + "--offset 1,x --out " + (dir / "c").string(), "--offset");
  test::expectRefused(common + "--offset 1,0 --no-centre --out " + (dir / "c").string(),
                      "--offset");
}

}  // namespace
}  // namespace hulltrack
