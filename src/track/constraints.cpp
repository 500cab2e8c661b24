#include "track/constraints.hpp"

#include <algorithm>
#include <cmath>

namespace hulltrack::detail {
namespace {

// The limb (0 right arm, 1 left arm, 2 right leg, 3 left leg) a segment belongs to.
int limbOf(int segment) {
  return segment >= kFirstLimbSegment ? (segment - kFirstLimbSegment) / 2 : -1;
}

struct GuardedPair {
  Segment moving;  // a capsule limb segment
  Segment other;
};
constexpr GuardedPair kPairs[] = {
    {Segment::RightForearm, Segment::Torso},        {Segment::LeftForearm, Segment::Torso},
    {Segment::RightForearm, Segment::Chest},        {Segment::LeftForearm, Segment::Chest},
    {Segment::RightForearm, Segment::LeftForearm},  {Segment::RightForearm, Segment::LeftUpperArm},
    {Segment::LeftForearm, Segment::RightUpperArm}, {Segment::RightShin, Segment::LeftShin},
    {Segment::RightShin, Segment::LeftThigh},       {Segment::LeftShin, Segment::RightThigh},
};

// Overlap of a capsule segment with another shape: the capsule's axis sampled at 7
// points, each point's radius minus its signed distance to the other shape.
double overlap(const BodyModel& model, const BodyData& data, Segment a, Segment b) {
  const SegmentShape& sa = model.segment(a).shape;
  const SegmentShape& sb = model.segment(b).shape;
  double worst = -1e9;
  constexpr int kSamples = 7;
  for (int k = 0; k < kSamples; ++k) {
    const double t = -1.0 + 2.0 * k / (kSamples - 1);
    const Eigen::Vector3d world = toWorld(data, int(a), sa.coreCentre + t * sa.coreHalfExtent);
    const Eigen::Vector3d local = data.rotation[int(b)].transpose() * (world - data.origin[int(b)]);
    worst = std::max(worst, sa.radius - signedDistance(sb, local));
  }
  return worst;
}

void restoreLimb(const BodyModel& model, int limb, const Pose& before, Pose* after) {
  for (int s = kFirstLimbSegment + 2 * limb; s < kFirstLimbSegment + 2 * limb + 2; ++s) {
    if (model.segment(s).joint == JointType::Ball)
      after->jointRotation[s] = before.jointRotation[s];
    else
      after->hingeAngle[s] = before.hingeAngle[s];
  }
}

}  // namespace

bool limitVelocity(const BodyModel& model, const Pose& frame_start, const TrackerOptions& options,
                   Pose* pose, double frames) {
  PoseTangent dq = difference(model, frame_start, *pose);
  bool limited = false;
  auto clampNorm = [&](int offset, int count, double limit) {
    const double norm = dq.segment(offset, count).norm();
    if (norm > limit) {
      dq.segment(offset, count) *= limit / norm;
      limited = true;
    }
  };
  clampNorm(0, 3, frames * options.maxTorsoTranslationPerFrame);
  clampNorm(3, 3, frames * options.maxTorsoRotationPerFrame);
  for (int s = 1; s < kSegmentCount; ++s) {
    const SegmentDescription& d = model.segment(s);
    clampNorm(d.dofOffset, d.dofCount, frames * options.maxJointRotationPerFrame);
  }
  if (limited) {
    *pose = integrate(model, frame_start, dq);
    clampToLimits(model, pose);
  }
  return limited;
}

double selfPenetration(const BodyModel& model, const BodyData& data) {
  double worst = -1e9;
  for (const GuardedPair& p : kPairs)
    worst = std::max(worst, overlap(model, data, p.moving, p.other));
  return worst;
}

bool preventSelfCollision(const BodyModel& model, const Pose& before, const TrackerOptions& options,
                          Pose* after, BodyData& before_data, BodyData& scratch) {
  forwardKinematics(model, *after, scratch);
  bool any = false;
  bool restored[4] = {false, false, false, false};
  bool before_known = false;
  for (const GuardedPair& p : kPairs) {
    const double now = overlap(model, scratch, p.moving, p.other);
    if (now <= options.collisionTolerance) continue;
    if (!before_known) {
      forwardKinematics(model, before, before_data);
      before_known = true;
    }
    // Only a step that deepens an overlap is refused, so a pose that starts in
    // contact (noisy initialisation) can still move out of it.
    if (now <= overlap(model, before_data, p.moving, p.other) + 1e-4) continue;
    for (int limb : {limbOf(int(p.moving)), limbOf(int(p.other))}) {
      if (limb >= 0 && !restored[limb]) {
        restoreLimb(model, limb, before, after);
        restored[limb] = true;
      }
    }
    // A pair on either side of the waist also moved apart or together by the twist.
    if (turnsWithChest(int(p.moving)) != turnsWithChest(int(p.other)))
      after->hingeAngle[int(Segment::Chest)] = before.hingeAngle[int(Segment::Chest)];
    any = true;
  }
  return any;
}

}  // namespace hulltrack::detail
