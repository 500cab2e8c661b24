// The synthetic capture through the real sensor: the visual hull of a rendered frame
// contains every ground-truth joint (issue 3's proof that renderer, rig and sensor agree).
#include <gtest/gtest.h>

#include "hulltrack/bvh.hpp"
#include "hulltrack/sensor.hpp"
#include "hulltrack/synth.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

TEST(SynthHull, HullOfRenderedFramesContainsEveryTrueJoint) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  Bvh bvh = readBvh(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh");
  JointRoles roles = recogniseJointRoles(bvh);
  SynthOptions options;
  options.end_bvh_frame = 240;
  options.render.noise_sigma = 2;
  const Rig rig = makeBenchRig(4);
  SyntheticScene scene(std::move(bvh), std::move(roles), rig, options);
  // Frames far apart: the sensor must not look for each near the last one's silhouettes.
  SensorOptions sensor_options;
  sensor_options.follow_margin = 0;
  Sensor sensor(rig, VoxelGrid::benchVolume(kOneInch), sensor_options,
                GpuContext::create({"", true}));
  std::vector<std::vector<cv::Mat>> empty(rig.size());
  std::vector<cv::Mat> images;
  for (int i = 0; i < 10; ++i) {
    scene.renderEmptyScene(i, images);
    for (std::size_t c = 0; c < rig.size(); ++c) empty[c].push_back(images[c].clone());
  }
  for (std::size_t c = 0; c < rig.size(); ++c) sensor.learnBackground(c, empty[c]);
  // A joint inside the body lies in some occupied voxel: within half a voxel diagonal of
  // an occupied centre.
  const float reach = float(kOneInch * std::sqrt(3.0) / 2 + 1e-4);
  for (int frame : {0, 40, scene.frameCount() - 1}) {
    scene.render(frame, images);
    const SensorFrame& result = sensor.process(images);
    ASSERT_GT(result.voxels.size(), 1000u);
    const FrameTruth truth = scene.truth(frame);
    for (int j = 0; j < kJointCount; ++j) {
      float nearest = 1e9f;
      for (const Eigen::Vector3f& p : result.voxels.positions)
        nearest = std::min(nearest, (p - truth.joints[j].cast<float>()).norm());
      EXPECT_LE(nearest, reach) << kJointNames[j] << " at frame " << frame;
    }
  }
}

}  // namespace
}  // namespace hulltrack
