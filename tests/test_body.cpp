// Body model identities: proportions, forward kinematics, the manifold maps and the
// analytic Jacobians against finite differences taken through integrate().
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hulltrack/body.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

PoseTangent randomTangent(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  PoseTangent dq;
  for (int i = 0; i < kPoseDof; ++i) dq[i] = u(rng);
  return dq;
}

TEST(BodyModel, DefaultStatureAndSymmetry) {
  for (double height : {1.55, 1.75, 1.95}) {
    const BodyModel model = defaultBodyModel(height);
    EXPECT_NEAR(model.stature(), height, 1e-9);
    BodyData data;
    forwardKinematics(model, Pose(), data);
    const auto& j = data.jointCentre;
    // Pelvis is the midpoint of the hips; left and right mirror in Y.
    EXPECT_LT(
        (j[int(Joint::Pelvis)] - 0.5 * (j[int(Joint::RightHip)] + j[int(Joint::LeftHip)])).norm(),
        1e-12);
    for (auto [r, l] : {std::pair{Joint::RightWrist, Joint::LeftWrist},
                        {Joint::RightAnkle, Joint::LeftAnkle},
                        {Joint::RightKnee, Joint::LeftKnee}}) {
      EXPECT_NEAR(j[int(r)].y(), -j[int(l)].y(), 1e-12);
      EXPECT_LT(j[int(r)].y(), 0);
    }
    // Arm length is the sum of its segments, and the head is above the neck.
    EXPECT_NEAR(
        (j[int(Joint::RightWrist)] - j[int(Joint::RightShoulder)]).norm(),
        model.segment(Segment::RightUpperArm).length + model.segment(Segment::RightForearm).length,
        1e-12);
    EXPECT_GT(j[int(Joint::Head)].z(), j[int(Joint::Neck)].z());
  }
  EXPECT_THROW(defaultBodyModel(-1), Error);
}

TEST(BodyModel, RejectsBrokenTree) {
  std::array<SegmentDescription, kSegmentCount> segments = defaultBodyModel().segments();
  segments[3].parent = 0;
  EXPECT_THROW(BodyModel{segments}, Error);
  segments = defaultBodyModel().segments();
  segments[5].shape.radius = 0;
  EXPECT_THROW(BodyModel{segments}, Error);
}

// The trunk in two pieces: the torso's and the chest's shapes together are the one-piece
// trunk; the chest's hinge turns the shoulders (and head) about the spine and nothing
// below the waist; a rigid split locks it.
TEST(BodyModel, ChestTurnsOnTheTorsoAboutTheSpine) {
  const BodyModel model = defaultBodyModel();
  const SegmentDescription& torso = model.segment(Segment::Torso);
  const SegmentDescription& chest = model.segment(Segment::Chest);
  SegmentShape trunk = torso.shape;
  const double bottom = torso.shape.coreCentre.z() - torso.shape.coreHalfExtent.z();
  const double top = chest.placement.z() + 2 * chest.shape.coreHalfExtent.z();
  trunk.coreCentre.z() = 0.5 * (bottom + top);
  trunk.coreHalfExtent.z() = 0.5 * (top - bottom);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), 0.3 + u(rng));  // torso frame
    const double pieces =
        std::min(signedDistance(torso.shape, p), signedDistance(chest.shape, p - chest.placement));
    EXPECT_NEAR(pieces, signedDistance(trunk, p), 1e-12);
  }

  Pose turned;
  turned.hingeAngle[int(Segment::Chest)] = 0.3;
  BodyData a, b;
  forwardKinematics(model, Pose(), a);
  forwardKinematics(model, turned, b);
  for (Joint j : {Joint::RightHip, Joint::LeftHip, Joint::Pelvis, Joint::LeftAnkle})
    EXPECT_LT((a.jointCentre[int(j)] - b.jointCentre[int(j)]).norm(), 1e-12);
  const Eigen::Vector3d axis = a.origin[int(Segment::Chest)];
  for (Joint j : {Joint::RightShoulder, Joint::LeftShoulder, Joint::LeftWrist}) {
    const Eigen::Vector3d from = a.jointCentre[int(j)] - axis, to = b.jointCentre[int(j)] - axis;
    EXPECT_NEAR(to.z(), from.z(), 1e-12);
    EXPECT_NEAR(std::atan2(to.y(), to.x()) - std::atan2(from.y(), from.x()), 0.3, 1e-9);
  }

  const int dof = chest.dofOffset;
  EXPECT_EQ(dof, 6);
  EXPECT_FALSE(lockedDof(model, dof));
  std::array<SegmentDescription, kSegmentCount> segments = defaultBodyModel().segments();
  SegmentDescription& rigid_chest = segments[int(Segment::Chest)];
  rigid_chest.lower.setZero();
  rigid_chest.upper.setZero();
  const BodyModel rigid(segments);
  EXPECT_TRUE(lockedDof(rigid, dof));
  for (int other = 0; other < kPoseDof; ++other)
    if (other != dof) EXPECT_FALSE(lockedDof(rigid, other)) << other;
  EXPECT_THROW(splitTrunk(segments, 1.2, false), Error);
}

TEST(BodyPose, IntegrateDifferenceRoundTrip) {
  const BodyModel model = defaultBodyModel();
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose a = integrate(model, Pose(), randomTangent(rng, 1.5));
    const PoseTangent dq = randomTangent(rng, 1.0);
    const Pose b = integrate(model, a, dq);
    EXPECT_LT((difference(model, a, b) - dq).norm(), 1e-9);
    const Pose c = integrate(model, a, difference(model, a, b));
    BodyData db, dc;
    forwardKinematics(model, b, db);
    forwardKinematics(model, c, dc);
    for (int k = 0; k < kJointCount; ++k)
      EXPECT_LT((db.jointCentre[k] - dc.jointCentre[k]).norm(), 1e-9);
  }
}

// Rotations pass through a half turn and beyond without any blow-up: steps of 0.9 rad
// about one axis, 8 of them (over 400 degrees), composed through integrate, must equal
// the single rotation, with no NaN on the way.
TEST(BodyPose, IntegrateIsSingularityFreeThroughHalfTurns) {
  const BodyModel model = defaultBodyModel();
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  Pose pose;
  for (int step = 0; step < 8; ++step) {
    PoseTangent dq = PoseTangent::Zero();
    dq.segment<3>(3) = 0.9 * axis;                                                // torso
    dq.segment<3>(model.segment(Segment::RightUpperArm).dofOffset) = 0.9 * axis;  // shoulder
    pose = integrate(model, pose, dq);
    ASSERT_TRUE(pose.torsoRotation.coeffs().allFinite());
    BodyData data;
    forwardKinematics(model, pose, data);
    for (const auto& c : data.jointCentre) ASSERT_TRUE(c.allFinite());
  }
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(7.2, axis).toRotationMatrix();
  EXPECT_LT((pose.torsoRotation.toRotationMatrix() - expected).norm(), 1e-9);
  EXPECT_LT((pose.jointRotation[int(Segment::RightUpperArm)].toRotationMatrix() - expected).norm(),
            1e-9);
  // difference() at exactly a half turn still reproduces the rotation.
  Pose half;
  half.torsoRotation = Eigen::AngleAxisd(M_PI, axis);
  const Pose back = integrate(model, Pose(), difference(model, Pose(), half));
  EXPECT_LT((back.torsoRotation.toRotationMatrix() - half.torsoRotation.toRotationMatrix()).norm(),
            1e-9);
}

TEST(BodyPose, SwingTwistRoundTripAndLimits) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.4, 1.4);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d st(u(rng), u(rng), 2 * u(rng));
    const Eigen::Vector3d back = swingTwist(fromSwingTwist(st));
    EXPECT_LT((back - st).norm(), 1e-9);
  }
  const BodyModel model = defaultBodyModel();
  for (int trial = 0; trial < 50; ++trial) {
    Pose pose = integrate(model, Pose(), randomTangent(rng, 3.0));
    clampToLimits(model, &pose);
    EXPECT_TRUE(withinLimits(model, pose, 1e-9));
    EXPECT_FALSE(clampToLimits(model, &pose)) << "clamping must be idempotent";
  }
  Pose bent;
  bent.hingeAngle[int(Segment::LeftShin)] = -1.0;  // a knee bent forwards
  EXPECT_FALSE(withinLimits(model, bent));
  EXPECT_TRUE(clampToLimits(model, &bent));
  EXPECT_DOUBLE_EQ(bent.hingeAngle[int(Segment::LeftShin)],
                   model.segment(Segment::LeftShin).lower.x());
}

TEST(BodyJacobian, MatchesFiniteDifferencesThroughIntegrate) {
  const BodyModel model = defaultBodyModel();
  std::mt19937 rng(11);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Pose pose = integrate(model, Pose(), randomTangent(rng, 1.2));
    BodyData data;
    forwardKinematics(model, pose, data);
    for (int seg = 0; seg < kSegmentCount; ++seg) {
      const Eigen::Vector3d local(0.03, -0.05, -0.1);  // a point rigidly on the segment
      const Eigen::Vector3d x = toWorld(data, seg, local);
      PointJacobian analytic;
      pointJacobian(model, data, seg, x, analytic);
      SegmentJacobian twist;
      segmentJacobian(model, data, seg, twist);
      for (int c = 0; c < kPoseDof; ++c) {
        PoseTangent dq = PoseTangent::Zero();
        dq[c] = h;
        BodyData plus, minus;
        forwardKinematics(model, integrate(model, pose, dq), plus);
        forwardKinematics(model, integrate(model, pose, -dq), minus);
        const Eigen::Vector3d numeric =
            (toWorld(plus, seg, local) - toWorld(minus, seg, local)) / (2 * h);
        EXPECT_LT((numeric - analytic.col(c)).norm(), 1e-6) << "segment " << seg << " dof " << c;
        // Angular rows: R+ R-^T = exp(2h w).
        const Eigen::Quaterniond dr(plus.rotation[seg] * minus.rotation[seg].transpose());
        const Eigen::Vector3d w = Eigen::AngleAxisd(dr).axis() * Eigen::AngleAxisd(dr).angle();
        EXPECT_LT((w / (2 * h) - twist.block<3, 1>(3, c)).norm(), 1e-5);
      }
    }
  }
}

TEST(BodyShape, SignedDistanceOfCapsuleAndSlab) {
  SegmentShape capsule;
  capsule.coreCentre = {0, 0, -0.2};
  capsule.coreHalfExtent = {0, 0, 0.2};
  capsule.radius = 0.05;
  Eigen::Vector3d surface, normal;
  EXPECT_NEAR(signedDistance(capsule, {0.1, 0, -0.1}, &surface, &normal), 0.05, 1e-12);
  EXPECT_LT((surface - Eigen::Vector3d(0.05, 0, -0.1)).norm(), 1e-12);
  EXPECT_LT((normal - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_NEAR(signedDistance(capsule, {0, 0.02, -0.3}), -0.03, 1e-12);  // inside
  EXPECT_NEAR(signedDistance(capsule, {0, 0, 0.1}), 0.05, 1e-12);       // beyond the cap
  SegmentShape slab = defaultBodyModel().segment(Segment::Torso).shape;
  const double front = slab.radius + 0.02;
  EXPECT_NEAR(signedDistance(slab, {front, 0, slab.coreCentre.z()}), 0.02, 1e-12);
}

}  // namespace
}  // namespace hulltrack
