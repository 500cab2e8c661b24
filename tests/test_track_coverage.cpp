// The silhouette coverage (track/coverage.hpp) on a real visual hull: the body's
// silhouettes in the four bench cameras, carved at two-inch voxels, phantom wedges and all.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "hulltrack/error.hpp"
#include "hulltrack/hull.hpp"
#include "hulltrack/tracker.hpp"
#include "test_track_voxels.hpp"

namespace hulltrack {
namespace {

// The visual hull of `pose` at two-inch voxels: each camera's silhouette is the image of
// the body voxelized at half-inch, as the synthetic scenes draw it.
std::vector<Eigen::Vector3f> carvedHull(const BodyModel& model, const Pose& pose, const Rig& rig) {
  const std::vector<Eigen::Vector3f> body = voxelizeBody(model, pose, kHalfInch);
  VoxelList list;
  for (const Eigen::Vector3f& v : body) list.positions.push_back(v);
  std::vector<cv::Mat> masks;
  for (const Camera& camera : rig.cameras) masks.push_back(projectHull(list, kHalfInch, camera));
  const VoxelLut lut(rig, VoxelGrid::benchVolume(kTwoInch));
  VoxelList hull;
  carveHull(lut, masks, hull);
  return hull.positions;
}

// A right arm bent at the elbow, the start pose's upper arm turned about its own axis:
// the forearm then bends in another plane. The voxel springs alone leave it near there (the
// hull's wedges about the arm explain both); with the cameras, the bare silhouette the true
// forearm fills pulls it back.
TEST(TrackCoverage, BringsAForearmBentInTheWrongPlaneBack) {
  const BodyModel model = defaultBodyModel(1.75);
  Pose truth = test::walkingPose(model, 0.3);
  const int upper = int(Segment::RightUpperArm), forearm = int(Segment::RightForearm);
  truth.hingeAngle[forearm] = 1.3;
  const Rig rig = makeBenchRig(4);
  const std::vector<Eigen::Vector3f> hull = carvedHull(model, truth, rig);
  ASSERT_GT(hull.size(), 500u);

  Pose start = truth;
  start.jointRotation[upper] = start.jointRotation[upper] *
                               Eigen::Quaterniond(Eigen::AngleAxisd(0.9, Eigen::Vector3d::UnitZ()));
  TrackerOptions options;
  options.solver = TrackerOptions::Solver::GaussNewton;
  auto wristError = [&](bool cameras, int* bare) {
    Tracker tracker(model, start, options);
    if (cameras) tracker.setCameras(rig.cameras);
    TrackSummary summary;
    for (int frame = 0; frame < 8; ++frame) {
      summary = tracker.track(hull, kTwoInch);
      if (frame == 0) *bare = summary.bareCells;
    }
    return test::jointError(model, tracker.pose(), truth, Joint::RightWrist);
  };
  int bare_without = 0, bare_with = 0;
  const double before = test::jointError(model, start, truth, Joint::RightWrist);
  const double without = wristError(false, &bare_without);
  const double with = wristError(true, &bare_with);
  std::printf(
      "right wrist %.1f mm at the start; after 8 frames %.1f mm without the cameras, %.1f with "
      "(%d bare cells in the first frame)\n",
      1e3 * before, 1e3 * without, 1e3 * with, bare_with);
  EXPECT_EQ(bare_without, 0);  // no cameras, no term
  EXPECT_GT(bare_with, 0);
  EXPECT_LT(with, 0.5 * without);
  EXPECT_LT(with, 0.03);
}

// Started on the truth, the term keeps the pose: the cells the model leaves bare are few
// (the model's rigid shapes against the hull's), and the joints stay within half a voxel,
// hardly farther than without it.
TEST(TrackCoverage, LeavesTheTruePoseWhereItIs) {
  const BodyModel model = defaultBodyModel(1.75);
  const Pose truth = test::walkingPose(model, 1.1);
  const Rig rig = makeBenchRig(4);
  const std::vector<Eigen::Vector3f> hull = carvedHull(model, truth, rig);
  TrackerOptions options;
  options.solver = TrackerOptions::Solver::GaussNewton;
  Tracker with(model, truth, options), without(model, truth, options);
  with.setCameras(rig.cameras);
  TrackSummary summary;
  for (int frame = 0; frame < 4; ++frame) {
    summary = with.track(hull, kTwoInch);
    without.track(hull, kTwoInch);
  }
  const double error_with = test::meanJointError(model, with.pose(), truth);
  const double error_without = test::meanJointError(model, without.pose(), truth);
  std::printf(
      "true start: mean joint error %.1f mm with the cameras, %.1f without; %d bare cells\n",
      1e3 * error_with, 1e3 * error_without, summary.bareCells);
  EXPECT_LT(error_with, 0.5 * kTwoInch);
  EXPECT_LT(error_with, error_without + 0.005);
}

// Input the term must survive without a crash or a NaN: a non-finite voxel (left out and
// flagged), voxels at and behind a camera's centre, voxels spread over a kilometre (flagged,
// the frame not used), one voxel alone, voxels far smaller than a pixel.
TEST(TrackCoverage, DegenerateFramesGiveFinitePoses) {
  const BodyModel model = defaultBodyModel(1.75);
  const Pose truth = test::walkingPose(model, 0.7);
  const Rig rig = makeBenchRig(4);
  TrackerOptions options;
  options.solver = TrackerOptions::Solver::GaussNewton;
  Tracker tracker(model, truth, options);
  tracker.setCameras(rig.cameras);
  const std::vector<Eigen::Vector3f> body = voxelizeBody(model, truth, kTwoInch);
  const Eigen::Vector3f centre = rig.cameras[0].centre().cast<float>();
  struct Case {
    std::vector<Eigen::Vector3f> voxels;
    double voxel_size;
    unsigned flags;  // that must be set
  };
  std::vector<Case> cases(5, Case{body, kTwoInch, 0u});
  cases[0].voxels.push_back(Eigen::Vector3f(std::nanf(""), 0, 1));
  cases[0].flags = kTrackNonFiniteVoxels;
  cases[1].voxels.push_back(centre);
  cases[1].voxels.push_back(2 * centre);  // behind camera 0
  cases[2].voxels.push_back(Eigen::Vector3f(1000, 0, 1));
  cases[2].flags = kTrackVoxelsTooSpread;
  cases[3].voxels = {Eigen::Vector3f(0, 0, 1)};
  cases[4].voxels = {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(1e-5f, 0, 1)};
  cases[4].voxel_size = 1e-5;
  for (size_t c = 0; c < cases.size(); ++c) {
    const TrackSummary summary = tracker.track(cases[c].voxels, cases[c].voxel_size);
    EXPECT_EQ(summary.flags & cases[c].flags, cases[c].flags) << "case " << c;
    BodyData data;
    forwardKinematics(model, tracker.pose(), data);
    for (const Eigen::Vector3d& joint : data.jointCentre)
      ASSERT_TRUE(joint.allFinite()) << "case " << c << ": " << summary.report();
    if (cases[c].flags & kTrackVoxelsTooSpread)
      EXPECT_EQ(test::meanJointError(model, tracker.pose(), truth), 0.0) << "case " << c;
    tracker.setPose(truth);
  }
}

TEST(TrackCoverage, InvalidCamerasAndWeightsAreRefused) {
  const BodyModel model = defaultBodyModel(1.75);
  Tracker tracker(model, test::walkingPose(model, 0), {});
  std::vector<Camera> cameras = makeBenchRig(4).cameras;
  cameras[2].fx = std::nan("");
  EXPECT_THROW(tracker.setCameras(cameras), Error);
  TrackerOptions options;
  std::string why;
  options.silhouetteCoverageLegWeight = -1;
  EXPECT_FALSE(options.isValid(&why));
  EXPECT_NE(why.find("coverage"), std::string::npos) << why;
  options = {};
  options.coverageTolerance = std::nan("");
  EXPECT_FALSE(options.isValid(&why));
  options = {};
  options.coverageMinCell = -0.01;
  EXPECT_FALSE(options.isValid(&why));
}

}  // namespace
}  // namespace hulltrack
