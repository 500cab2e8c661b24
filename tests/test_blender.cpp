// The BVH that `hulltrack run` writes, imported headless by Blender's own importer (Debian
// packages Blender): the frame count, the frame rate and the tracks of two joints must be
// the tracked ones. Without Blender the test is skipped, unless HULLTRACK_REQUIRE_BLENDER=1
// (as in CI, which installs it), where it fails. HULLTRACK_BLENDER names another binary.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hulltrack/evaluation.hpp"
#include "hulltrack/joints.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

namespace fs = std::filesystem;

TEST(BlenderImport, MotionBvhHasTheTrackedFramesAndJoints) {
  HULLTRACK_BLENDER_OR_SKIP(blender);
  const fs::path out = test::tempDir();
  std::string log;
  ASSERT_EQ(test::runCli("run --quick --quiet --out " + out.string(), &log), 0) << log;
  const JointTrack tracked = readJointFile(out / "joints.json");

  const fs::path tracks = out / "blender.json";
  const std::string command = "\"" + blender + "\" -b --factory-startup --python \"" +
                              HULLTRACK_SOURCE_DIR + "/tests/blender_bvh_track.py\" -- \"" +
                              (out / "motion.bvh").string() + "\" \"" + tracks.string() +
                              "\" LeftWrist RightAnkle";
  ASSERT_EQ(test::runCommand(command, &log), 0) << log;
  ASSERT_TRUE(fs::exists(tracks)) << log;
  const auto imported = nlohmann::json::parse(std::ifstream(tracks));

  // One BVH frame per tracked frame, the first the initialisation pose, at the run's rate.
  std::vector<const JointFrame*> frames;
  for (const JointFrame& f : tracked.frames)
    if (f.joints[int(Joint::LeftWrist)]) frames.push_back(&f);
  ASSERT_GT(frames.size(), 30u);
  EXPECT_EQ(imported["first_frame"].get<int>(), 1);
  EXPECT_EQ(imported["last_frame"].get<int>(), int(frames.size()));
  EXPECT_NEAR(imported["fps"].get<double>(), tracked.fps, 1e-6);

  // Blender's world is Z up, as hulltrack's: the importer's default axes undo the BVH's
  // Y up, so each joint lands where it was tracked, to the file's printed precision.
  for (const auto& [bone, joint] :
       {std::pair{"LeftWrist", Joint::LeftWrist}, std::pair{"RightAnkle", Joint::RightAnkle}}) {
    const auto& track = imported["tracks"][bone];
    ASSERT_EQ(track.size(), frames.size()) << bone;
    double worst = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const Eigen::Vector3d blender_pos(track[k][0].get<double>(), track[k][1].get<double>(),
                                        track[k][2].get<double>());
      worst = std::max(worst, (blender_pos - *frames[k]->joints[int(joint)]).norm());
    }
    EXPECT_LT(worst, 1e-3) << bone << ": the imported track is off by up to " << worst << " m";
  }
}

}  // namespace
}  // namespace hulltrack
