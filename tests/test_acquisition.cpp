// Acquisition from an initialisation T-pose sampled from a body of known measurements.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "hulltrack/tracker.hpp"
#include "test_stance.hpp"
#include "test_support.hpp"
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
  // The model's body has no feet to show its front: the facing hint tells it.
  AcquisitionOptions hinted;
  hinted.facing = Eigen::Vector3d(std::cos(0.1), std::sin(0.1), 0);
  expectTheSameBody(acquireBody(voxels, kOneInch, hinted), acquireBody(odd, kOneInch, hinted));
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
  // Arms out but feet together (the legs turned in until the ankles touch), with the
  // facing hint that this footless body needs: the refusal names the legs.
  AcquisitionOptions hinted;
  hinted.facing = Eigen::Vector3d(std::cos(0.2), std::sin(0.2), 0);
  Pose together = tPose(truth, 0.2, 0.06, -0.09);
  r = acquireBody(test::sampledVoxels(truth, together, rng), kOneInch, hinted);
  EXPECT_FALSE(r);
  EXPECT_NE(r.reason.find("legs are not apart"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("step the feet apart"), std::string::npos) << r.reason;
  // Legs parallel, a hip width apart, are apart enough.
  EXPECT_TRUE(
      acquireBody(test::sampledVoxels(truth, tPose(truth, 0.2, 0.06, 0.0), rng), kOneInch, hinted))
      << "parallel legs";
  // A walking pose.
  r = acquireBody(test::sampledVoxels(truth, test::walkingPose(truth, 0.7), rng), kOneInch);
  EXPECT_FALSE(r);
  EXPECT_FALSE(r.reason.empty());
  // Nothing at all.
  r = acquireBody({}, kOneInch);
  EXPECT_FALSE(r);
}

// ---------------------------------------------------------------------------------
// Stances as people stand them, rendered and carved (test_stance.hpp).

struct StanceOutcome {
  bool acquired = false;
  std::string reason;
  double meanError = 0, worstError = 0;  // m, Table 1 joints of the initial pose
  double lengthError = 0;                // m, worst of the four limb segments' lengths
  bool frontIsFront = false;
};

StanceOutcome acquireStance(const test::StanceCapture& c, double voxel_size,
                            const AcquisitionOptions& options = {}) {
  StanceOutcome o;
  const AcquisitionResult r = acquireBody(c.voxels, voxel_size, options);
  o.acquired = bool(r);
  o.reason = r.reason;
  if (!r) return o;
  BodyData d;
  forwardKinematics(*r.model, r.pose, d);
  for (int j = 0; j < kTableOneJointCount; ++j) {
    const double e = (d.jointCentre[j] - c.joints[j]).norm();
    o.meanError += e / kTableOneJointCount;
    o.worstError = std::max(o.worstError, e);
  }
  auto len = [&](const auto& p, Joint a, Joint b) { return (p[int(a)] - p[int(b)]).norm(); };
  for (auto [a, b] : {std::pair{Joint::RightShoulder, Joint::RightElbow},
                      {Joint::LeftElbow, Joint::LeftWrist},
                      {Joint::RightHip, Joint::RightKnee},
                      {Joint::LeftKnee, Joint::LeftAnkle}})
    o.lengthError =
        std::max(o.lengthError, std::abs(len(d.jointCentre, a, b) - len(c.joints, a, b)));
  o.frontIsFront = (r.pose.torsoRotation * Eigen::Vector3d::UnitX()).dot(c.facing) > 0.7;
  return o;
}

// The skeletons: one in metres, two in CMU units (which readBvh scales by 0.05644).
struct SweepMotion {
  const char* file;
  double scale;
};
const SweepMotion kSweepMotions[] = {
    {"cmu_131_01_metres.bvh", 1}, {"cmu_131_02.bvh", 0.05644}, {"xia/neutral_01_000.bvh", 0.05644}};

// A representative grid, each stance acquired without a facing hint: every heading the
// issue names (facing a wall of the ring at 0, 90, 180 and 270 degrees, a camera at 45 and
// 135), statures 1.5-1.95 m, the arms raised unequally by 0-30 degrees, the legs spread by
// 5-15 degrees each, on the 4-camera bench ring at one-inch and two-inch voxels and the
// 8-camera ring at one-inch. The initial pose's Table 1 joints lie within a few
// centimetres of the truth, the limbs' lengths within 4 cm, the front is the front.
TEST(AcquisitionStances, AcquiresEveryHeadingStatureArmAndLegSpreadWithoutAHint) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const int headings[] = {0, 30, 45, 60, 90, 135, 180, 270};
  const double statures[] = {1.5, 1.65, 1.8, 1.95};
  const double arms[][2] = {{0, 15}, {25, 5}, {10, 30}, {20, 0}};
  struct Setup {
    int cameras;
    double voxel, mean_bound, worst_bound, length_bound;
    double legs[4];  // degrees; two-inch voxels separate the legs from 8 degrees on
  };
  for (const Setup& setup : {Setup{4, kOneInch, 0.025, 0.05, 0.045, {5, 8, 12, 15}},
                             Setup{8, kOneInch, 0.02, 0.04, 0.045, {5, 8, 12, 15}},
                             Setup{4, kTwoInch, 0.035, 0.10, 0.06, {8, 10, 12, 15}}}) {
    test::StanceRenderer renderer(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh",
                                  makeBenchRig(setup.cameras), setup.voxel);
    double sum = 0;
    for (int i = 0; i < 8; ++i) {
      test::Stance s;
      s.heading = headings[i] * M_PI / 180;
      s.stature = statures[i % 4];
      s.rightArm = arms[(i + i / 4) % 4][0] * M_PI / 180;
      s.leftArm = arms[(i + i / 4) % 4][1] * M_PI / 180;
      s.leg = setup.legs[(i + 2 * (i / 4)) % 4] * M_PI / 180;
      const StanceOutcome o = acquireStance(renderer.capture(s), setup.voxel);
      const std::string where = "cameras " + std::to_string(setup.cameras) + " voxel " +
                                std::to_string(setup.voxel) + " heading " +
                                std::to_string(headings[i]);
      ASSERT_TRUE(o.acquired) << where << ": " << o.reason;
      EXPECT_TRUE(o.frontIsFront) << where;
      EXPECT_LT(o.worstError, setup.worst_bound) << where;
      EXPECT_LT(o.lengthError, setup.length_bound) << where;
      std::printf("%s: mean %.1f worst %.1f length %.1f cm\n", where.c_str(), 100 * o.meanError,
                  100 * o.worstError, 100 * o.lengthError);
      sum += o.meanError;
    }
    EXPECT_LT(sum / 8, setup.mean_bound) << setup.cameras << " cameras, voxel " << setup.voxel;
  }
}

// The stances the sweep found refused or ambiguous before: a small Xia body at two-inch on the
// 4-camera ring, whose short feet barely show which way they point, and raised arms whose
// roots fill the columns beside a small head. Each is acquired without a hint, the front
// right, the initial pose's Table 1 joints within 7 cm on average (the elbows, placed by
// Winter's proportions, sit several centimetres off this skeleton's).
TEST(AcquisitionStances, SmallBodiesAtTwoInchWithShortFeetAndRaisedArms) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  test::StanceRenderer renderer(test::dataRoot() / "mocap" / "xia" / "neutral_01_000.bvh",
                                makeBenchRig(4), kTwoInch, 0.05644);
  struct Case {
    int heading;
    double stature, right_arm, left_arm, leg;
  };
  for (const Case& c : {Case{45, 1.5, 0, 0, 8}, Case{60, 1.8, 0, 0, 8}, Case{180, 1.8, 0, 0, 8},
                        Case{210, 1.55, 18, 25, 13.6}, Case{30, 1.52, 6, 15, 5.5}}) {
    test::Stance s;
    s.heading = c.heading * M_PI / 180;
    s.stature = c.stature;
    s.rightArm = c.right_arm * M_PI / 180;
    s.leftArm = c.left_arm * M_PI / 180;
    s.leg = c.leg * M_PI / 180;
    const StanceOutcome o = acquireStance(renderer.capture(s), kTwoInch);
    const std::string where = "heading " + std::to_string(c.heading);
    ASSERT_TRUE(o.acquired) << where << ": " << o.reason;
    EXPECT_TRUE(o.frontIsFront) << where;
    EXPECT_LT(o.meanError, 0.07) << where;
  }
}

// The feet outvote a facing hint that points the other way, and the result says so; a
// stance out of range is refused with what to change.
TEST(AcquisitionStances, FeetOutvoteAContraryHintAndRefusalsSayWhatToChange) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  test::StanceRenderer renderer(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh",
                                makeBenchRig(4), kOneInch);
  test::Stance s;
  s.heading = 0.5;
  const test::StanceCapture c = renderer.capture(s);
  AcquisitionOptions contrary;
  contrary.facing = -c.facing;
  const AcquisitionResult r = acquireBody(c.voxels, kOneInch, contrary);
  ASSERT_TRUE(r) << r.reason;
  EXPECT_GT((r.pose.torsoRotation * Eigen::Vector3d::UnitX()).dot(c.facing), 0.7);
  EXPECT_NE(r.note.find("facing hint"), std::string::npos) << r.note;
  EXPECT_TRUE(acquireBody(c.voxels, kOneInch).note.empty());
  // The right arm raised 50 degrees.
  s.rightArm = 50 * M_PI / 180;
  AcquisitionResult raised = acquireBody(renderer.capture(s).voxels, kOneInch);
  EXPECT_FALSE(raised);
  EXPECT_NE(raised.reason.find("lower the right arm"), std::string::npos) << raised.reason;
  // Legs turned in until the feet meet.
  s.rightArm = 0;
  s.leg = -4 * M_PI / 180;
  AcquisitionResult together = acquireBody(renderer.capture(s).voxels, kOneInch);
  EXPECT_FALSE(together);
  EXPECT_NE(together.reason.find("step the feet"), std::string::npos) << together.reason;
}

// The wide sweep, run by hand (--gtest_also_run_disabled_tests): every heading in 15 degree
// steps, statures, unequal arm elevations, leg spreads, three skeletons, two rigs, two voxel
// sizes; prints the success rate and the mean initial-pose joint error.
TEST(AcquisitionStances, DISABLED_WideSweep) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const bool hinted = std::getenv("HULLTRACK_SWEEP_HINT") != nullptr;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> unit(0, 1);
  int total = 0, acquired = 0, front = 0;
  double error_sum = 0;
  std::map<std::string, int> reasons;
  for (int cameras : {4, 8})
    for (double vs : {kTwoInch, kOneInch})
      for (const SweepMotion& m : kSweepMotions) {
        const char* motion = m.file;
        test::StanceRenderer renderer(test::dataRoot() / "mocap" / motion, makeBenchRig(cameras),
                                      vs, m.scale);
        for (int heading = 0; heading < 360; heading += 15) {
          test::Stance s;
          s.heading = heading * M_PI / 180;
          s.stature = 1.5 + 0.45 * unit(rng);
          s.rightArm = 30 * M_PI / 180 * unit(rng);
          s.leftArm = 30 * M_PI / 180 * unit(rng);
          s.leg = (2 + 13 * unit(rng)) * M_PI / 180;
          s.position = {0.2 * unit(rng) - 0.1, 0.2 * unit(rng) - 0.1};
          AcquisitionOptions options;
          if (hinted) options.facing = Eigen::Vector3d(std::cos(s.heading), std::sin(s.heading), 0);
          const StanceOutcome o = acquireStance(renderer.capture(s), vs, options);
          ++total;
          if (!o.acquired) {
            ++reasons[o.reason];
            std::printf(
                "REFUSED cams %d vs %.4f %s heading %d stature %.2f arms %.0f %.0f leg %.1f: %s\n",
                cameras, vs, motion, heading, s.stature, s.rightArm * 180 / M_PI,
                s.leftArm * 180 / M_PI, s.leg * 180 / M_PI, o.reason.c_str());
            continue;
          }
          ++acquired;
          front += o.frontIsFront;
          error_sum += o.meanError;
          std::printf(
              "ok cams %d vs %.4f %s heading %d stature %.2f arms %.0f %.0f leg %.1f: "
              "mean %.1f worst %.1f length %.1f cm front %d\n",
              cameras, vs, motion, heading, s.stature, s.rightArm * 180 / M_PI,
              s.leftArm * 180 / M_PI, s.leg * 180 / M_PI, 100 * o.meanError, 100 * o.worstError,
              100 * o.lengthError, int(o.frontIsFront));
        }
      }
  std::printf("acquired %d of %d, front right in %d, mean initial-pose joint error %.2f cm\n",
              acquired, total, front, acquired ? 100 * error_sum / acquired : 0.0);
  for (const auto& [reason, n] : reasons) std::printf("  %4d  %s\n", n, reason.c_str());
}

}  // namespace
}  // namespace hulltrack
