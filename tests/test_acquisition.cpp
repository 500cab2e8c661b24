// Acquisition from an initialisation T-pose sampled from a body of known measurements.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "hulltrack/tracker.hpp"
#include "test_track_voxels.hpp"

namespace hulltrack {
namespace {

using test::kOneInch;

// A body that is not the default at any height: broader torso, longer arms, shorter
// legs, thicker limbs (the elbow and knee still split arm and leg in the standard
// proportions, which a straight limb cannot show).
BodyModel measuredBody() {
  std::array<SegmentDescription, kSegmentCount> s = defaultBodyModel(1.68).segments();
  auto scaleLimb = [&](Segment seg, double length_scale, double radius_scale) {
    SegmentDescription& d = s[int(seg)];
    d.length *= length_scale;
    d.shape.coreCentre *= length_scale;
    d.shape.coreHalfExtent *= length_scale;
    d.shape.radius *= radius_scale;
  };
  for (Segment seg :
       {Segment::RightUpperArm, Segment::LeftUpperArm, Segment::RightForearm, Segment::LeftForearm})
    scaleLimb(seg, 1.05, 1.1);
  for (Segment seg :
       {Segment::RightThigh, Segment::LeftThigh, Segment::RightShin, Segment::LeftShin})
    scaleLimb(seg, 0.96, 1.05);
  s[int(Segment::RightForearm)].placement.z() = -s[int(Segment::RightUpperArm)].length;
  s[int(Segment::LeftForearm)].placement.z() = -s[int(Segment::LeftUpperArm)].length;
  s[int(Segment::RightShin)].placement.z() = -s[int(Segment::RightThigh)].length;
  s[int(Segment::LeftShin)].placement.z() = -s[int(Segment::LeftThigh)].length;
  // A broader trunk (torso and chest), the shoulders on its sides.
  const SegmentShape& trunk = s[int(Segment::Chest)].shape;
  for (Segment seg : {Segment::Torso, Segment::Chest})
    s[int(seg)].shape.coreHalfExtent.y() += 0.012;
  for (Segment seg : {Segment::RightUpperArm, Segment::LeftUpperArm}) {
    SegmentDescription& d = s[int(seg)];
    const double side = d.placement.y() < 0 ? -1 : 1;
    d.placement.y() = side * (trunk.coreHalfExtent.y() + trunk.radius + 0.5 * d.shape.radius);
  }
  return BodyModel(s);
}

Pose tPose(const BodyModel& model, double yaw, double arm_droop, double leg_spread) {
  Pose pose;
  pose.torsoRotation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  const SegmentDescription& shin = model.segment(Segment::RightShin);
  const double leg = model.segment(Segment::RightThigh).length + shin.length;
  pose.torsoPosition = {0.1, -0.05, shin.shape.radius + leg * std::cos(leg_spread)};
  auto rx = [](double a) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()));
  };
  pose.jointRotation[int(Segment::RightUpperArm)] = rx(-M_PI / 2 + arm_droop);
  pose.jointRotation[int(Segment::LeftUpperArm)] = rx(M_PI / 2 - arm_droop);
  pose.jointRotation[int(Segment::RightThigh)] = rx(-leg_spread);
  pose.jointRotation[int(Segment::LeftThigh)] = rx(leg_spread);
  return pose;
}

TEST(Acquisition, RecoversSegmentLengthsFromSampledTPose) {
  const BodyModel truth = measuredBody();
  std::mt19937 rng(5);
  for (double yaw : {0.3, -1.2}) {
    const Pose pose = tPose(truth, yaw, 0.06, 0.14);
    const auto voxels = test::sampledVoxels(truth, pose, rng);
    AcquisitionOptions options;
    options.facing = Eigen::Vector3d(std::cos(yaw + 0.4), std::sin(yaw + 0.4), 0.3);
    const AcquisitionResult result = acquireBody(voxels, kOneInch, options);
    ASSERT_TRUE(result) << result.reason;
    const BodyModel& got = *result.model;
    for (Segment s :
         {Segment::RightUpperArm, Segment::LeftForearm, Segment::RightThigh, Segment::LeftShin}) {
      EXPECT_NEAR(got.segment(s).length, truth.segment(s).length, 0.01) << kSegmentNames[int(s)];
      EXPECT_NEAR(got.segment(s).shape.radius, truth.segment(s).shape.radius, 0.01)
          << kSegmentNames[int(s)];
    }
    const auto width = [](const BodyModel& m) {
      const SegmentShape& t = m.segment(Segment::Torso).shape;
      return t.coreHalfExtent.y() + t.radius;
    };
    EXPECT_NEAR(width(got), width(truth), 0.01);
    EXPECT_NEAR(got.stature(), truth.stature(), 0.02);
    // The fitted initial pose puts every joint near the truth.
    BodyData a, b;
    forwardKinematics(got, result.pose, a);
    forwardKinematics(truth, pose, b);
    for (int j = 0; j < kTableOneJointCount; ++j)
      EXPECT_LT((a.jointCentre[j] - b.jointCentre[j]).norm(), 0.025) << kJointNames[j];
  }
}

// A person standing with the trunk leaning back (the standard scene's subject: 7
// degrees): the acquired torso frame leans with it, and no joint lands more than 1 cm
// farther from the truth than with the trunk upright (the ankles sit 2.6 cm high on this
// body either way: the model's malleolus-height convention).
TEST(Acquisition, MeasuresTheTrunksLean) {
  const BodyModel truth = measuredBody();
  const double yaw = 0.5;
  std::array<double, kTableOneJointCount> upright{};
  for (double lean : {0.0, -0.12}) {
    std::mt19937 rng(8);
    Pose pose = tPose(truth, yaw, 0.06, 0.14);
    const Eigen::Quaterniond tilt(Eigen::AngleAxisd(lean, Eigen::Vector3d::UnitY()));
    pose.torsoRotation = pose.torsoRotation * tilt;
    // Legs and head stay as they were in the world: the trunk alone leans.
    for (Segment s : {Segment::RightThigh, Segment::LeftThigh, Segment::Head})
      pose.jointRotation[int(s)] = tilt.conjugate() * pose.jointRotation[int(s)];
    AcquisitionOptions options;
    options.facing = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
    const AcquisitionResult result =
        acquireBody(test::sampledVoxels(truth, pose, rng), kOneInch, options);
    ASSERT_TRUE(result) << result.reason;
    const Eigen::Vector3d got = result.pose.torsoRotation * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d want = pose.torsoRotation * Eigen::Vector3d::UnitZ();
    EXPECT_LT(std::acos(std::min(1.0, got.dot(want))), 0.03) << lean;
    BodyData a, b;
    forwardKinematics(*result.model, result.pose, a);
    forwardKinematics(truth, pose, b);
    for (int j = 0; j < kTableOneJointCount; ++j) {
      const double error = (a.jointCentre[j] - b.jointCentre[j]).norm();
      if (lean == 0) {
        upright[j] = error;
        EXPECT_LT(error, 0.03) << kJointNames[j];
      } else {
        EXPECT_LT(error, upright[j] + 0.01) << kJointNames[j];
      }
    }
  }
}

// The measurements do not depend on the order of the voxel list: the same voxels
// shuffled give the same body and pose, bit for bit.
// Both acquisitions found a body, and the same one bit for bit: joints and segment shapes.
void expectTheSameBody(const AcquisitionResult& a, const AcquisitionResult& b) {
  ASSERT_TRUE(a) << a.reason;
  ASSERT_TRUE(b) << b.reason;
  BodyData da, db;
  forwardKinematics(*a.model, a.pose, da);
  forwardKinematics(*b.model, b.pose, db);
  for (std::size_t j = 0; j < da.jointCentre.size(); ++j)
    ASSERT_EQ(da.jointCentre[j], db.jointCentre[j]) << "joint " << j;
  for (int s = 0; s < kSegmentCount; ++s)
    ASSERT_EQ(a.model->segment(s).shape.coreHalfExtent, b.model->segment(s).shape.coreHalfExtent)
        << "segment " << s;
}

// The measured body's T-pose turned by `yaw`, sampled and degraded (test_track_voxels.hpp).
std::vector<Eigen::Vector3f> sampledTPose(double yaw, unsigned seed) {
  const BodyModel truth = measuredBody();
  std::mt19937 rng(seed);
  return test::sampledVoxels(truth, tPose(truth, yaw, 0.06, 0.14), rng);
}

TEST(Acquisition, ResultDoesNotDependOnTheVoxelOrder) {
  const auto voxels = sampledTPose(0.3, 9);
  auto shuffled = voxels;
  std::mt19937 rng(9);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  AcquisitionOptions options;
  options.facing = Eigen::Vector3d(std::cos(0.7), std::sin(0.7), 0.3);
  expectTheSameBody(acquireBody(voxels, kOneInch, options),
                    acquireBody(shuffled, kOneInch, options));
}

// A NaN or infinite voxel, first in the list or anywhere, is left out: the body is measured
// from the others exactly as without it.
TEST(Acquisition, NonFiniteVoxelsAreLeftOut) {
  const auto voxels = sampledTPose(0.1, 4);
  auto odd = voxels;
  odd.insert(odd.begin(), Eigen::Vector3f(std::nanf(""), 0, 1));
  odd.push_back(Eigen::Vector3f(0, std::numeric_limits<float>::infinity(), 1));
  expectTheSameBody(acquireBody(voxels, kOneInch), acquireBody(odd, kOneInch));
  const std::vector<Eigen::Vector3f> all_nan(300, Eigen::Vector3f::Constant(std::nanf("")));
  const AcquisitionResult c = acquireBody(all_nan, kOneInch);
  EXPECT_FALSE(c);
  EXPECT_NE(c.reason.find("too few"), std::string::npos) << c.reason;
}

TEST(Acquisition, RefusesVoxelsNotInTheInitialisationPose) {
  const BodyModel truth = measuredBody();
  std::mt19937 rng(6);
  // Arms hanging (the neutral pose).
  Pose hanging = tPose(truth, 0.2, M_PI / 2, 0.14);
  AcquisitionResult r = acquireBody(test::sampledVoxels(truth, hanging, rng), kOneInch);
  EXPECT_FALSE(r);
  EXPECT_NE(r.reason.find("arms"), std::string::npos) << r.reason;
  // Arms out but feet together.
  Pose together = tPose(truth, 0.2, 0.06, 0.0);
  r = acquireBody(test::sampledVoxels(truth, together, rng), kOneInch);
  EXPECT_FALSE(r);
  EXPECT_NE(r.reason.find("legs"), std::string::npos) << r.reason;
  // A walking pose.
  r = acquireBody(test::sampledVoxels(truth, test::walkingPose(truth, 0.7), rng), kOneInch);
  EXPECT_FALSE(r);
  EXPECT_FALSE(r.reason.empty());
  // Nothing at all.
  r = acquireBody({}, kOneInch);
  EXPECT_FALSE(r);
}

}  // namespace
}  // namespace hulltrack
