// The rendered person's surface: capsules and ellipsoids on the skeleton's bones.
#include <Eigen/Geometry>

#include "hulltrack/error.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack {
namespace {

// Adult proportions (metres) the radii are scaled from; the leg length (hip to ankle) of
// an adult of ~1.75 m stature is ~0.84 m.
constexpr double kAdultLegLength = 0.84;
constexpr double kHeadRadius = 0.10;
constexpr double kNeckRadius = 0.05;
constexpr double kTorsoHalfWidth = 0.16;
constexpr double kTorsoHalfDepth = 0.11;
constexpr double kShoulderGirdleRadius = 0.06;
constexpr double kPelvisRadius = 0.09;
constexpr double kUpperArmRadius = 0.05;
constexpr double kForearmRadius = 0.04;
constexpr double kHandRadius = 0.04;
constexpr double kThighRadius = 0.075;
constexpr double kShinRadius = 0.055;
constexpr double kFootRadius = 0.04;


}  // namespace

BodyPart bodyPartFromName(const std::string& name) {
  std::string all;
  for (int i = 0; i < kBodyPartCount; ++i) {
    if (kBodyPartNames[i] == name) return static_cast<BodyPart>(i);
    all += (i ? ", " : "") + std::string(kBodyPartNames[i]);
  }
  throw Error("unknown body part '" + name + "' (one of: " + all + ")");
}

BodyPrimitive BodyPrimitive::capsule(BodyPart part, const Eigen::Vector3d& a,
                                     const Eigen::Vector3d& b, double radius) {
  BodyPrimitive p;
  p.shape = Shape::Capsule;
  p.part = part;
  p.a = a;
  p.b = b;
  p.radius = radius;
  return p;
}

BodyPrimitive BodyPrimitive::sphere(BodyPart part, const Eigen::Vector3d& centre, double radius) {
  BodyPrimitive p;
  p.shape = Shape::Ellipsoid;
  p.part = part;
  p.centre = centre;
  p.semi_axes = Eigen::Vector3d::Constant(radius);
  return p;
}

BodySurface::BodySurface(const Bvh& bvh, const JointRoles& roles) : roles_(roles) {
  const std::vector<Eigen::Vector3d> rest = forwardKinematics(bvh, restPose(bvh));
  auto role = [&](Joint j) { return roles.joints[static_cast<int>(j)][0]; };
  hand_end_ = {farthestDescendant(bvh, rest, role(Joint::LeftWrist)),
               farthestDescendant(bvh, rest, role(Joint::RightWrist))};
  foot_end_ = {farthestDescendant(bvh, rest, role(Joint::LeftAnkle)),
               farthestDescendant(bvh, rest, role(Joint::RightAnkle))};
  const double leg = 0.5 * ((rest[role(Joint::LeftHip)] - rest[role(Joint::LeftKnee)]).norm() +
                            (rest[role(Joint::LeftKnee)] - rest[role(Joint::LeftAnkle)]).norm() +
                            (rest[role(Joint::RightHip)] - rest[role(Joint::RightKnee)]).norm() +
                            (rest[role(Joint::RightKnee)] - rest[role(Joint::RightAnkle)]).norm());
  if (!(leg > 0.05) || !(leg < 5))
    throw Error("BVH skeleton: leg length " + std::to_string(leg) +
                " m is implausible (wrong --bvh-scale? CMU units need 0.05644)");
  scale_ = leg / kAdultLegLength;
}

std::vector<BodyPrimitive> BodySurface::primitives(
    const std::vector<Eigen::Vector3d>& world) const {
  const std::array<Eigen::Vector3d, kJointCount> j = roles_.positions(world);
  auto at = [&](Joint joint) { return j[static_cast<int>(joint)]; };
  const double s = scale_;
  std::vector<BodyPrimitive> out;
  out.reserve(20);

  // Torso: an ellipsoid from just below the hip centres to the shoulder line, as wide as
  // the chest and as deep as the ribcage, plus a pelvis and a shoulder-girdle capsule that
  // join the limbs to it.
  const Eigen::Vector3d hip_mid = 0.5 * (at(Joint::LeftHip) + at(Joint::RightHip));
  const Eigen::Vector3d shoulder_mid = 0.5 * (at(Joint::LeftShoulder) + at(Joint::RightShoulder));
  const Eigen::Vector3d bottom = hip_mid - 0.06 * s * (shoulder_mid - hip_mid).normalized();
  const Eigen::Vector3d top = shoulder_mid + 0.02 * s * (shoulder_mid - hip_mid).normalized();
  BodyPrimitive torso;
  torso.shape = BodyPrimitive::Shape::Ellipsoid;
  torso.part = BodyPart::Torso;
  torso.centre = 0.5 * (bottom + top);
  const Eigen::Vector3d up = (top - bottom).normalized();
  Eigen::Vector3d lateral = at(Joint::LeftShoulder) - at(Joint::RightShoulder);
  lateral = (lateral - lateral.dot(up) * up).normalized();
  torso.axes.col(0) = lateral;
  torso.axes.col(1) = up.cross(lateral);
  torso.axes.col(2) = up;
  torso.semi_axes = {kTorsoHalfWidth * s, kTorsoHalfDepth * s, 0.5 * (top - bottom).norm()};
  out.push_back(torso);
  out.push_back(BodyPrimitive::capsule(BodyPart::Pelvis, at(Joint::LeftHip), at(Joint::RightHip),
                                       kPelvisRadius * s));
  out.push_back(BodyPrimitive::capsule(BodyPart::Torso, at(Joint::LeftShoulder),
                                       at(Joint::RightShoulder), kShoulderGirdleRadius * s));

  // Neck from the shoulder line to the base of the skull, head a sphere at its centre.
  const Eigen::Vector3d skull_base = world.at(roles_.joints[static_cast<int>(Joint::Head)][0]);
  out.push_back(BodyPrimitive::capsule(BodyPart::Neck, shoulder_mid, skull_base, kNeckRadius * s));
  out.push_back(BodyPrimitive::sphere(BodyPart::Head, at(Joint::Head), kHeadRadius * s));

  for (int side = 0; side < 2; ++side) {
    const bool left = side == 0;
    auto pick = [&](Joint l, Joint r) { return at(left ? l : r); };
    auto part = [&](BodyPart l, BodyPart r) { return left ? l : r; };
    const Eigen::Vector3d shoulder = pick(Joint::LeftShoulder, Joint::RightShoulder);
    const Eigen::Vector3d elbow = pick(Joint::LeftElbow, Joint::RightElbow);
    const Eigen::Vector3d wrist = pick(Joint::LeftWrist, Joint::RightWrist);
    const Eigen::Vector3d hip = pick(Joint::LeftHip, Joint::RightHip);
    const Eigen::Vector3d knee = pick(Joint::LeftKnee, Joint::RightKnee);
    const Eigen::Vector3d ankle = pick(Joint::LeftAnkle, Joint::RightAnkle);
    out.push_back(BodyPrimitive::capsule(part(BodyPart::LeftUpperArm, BodyPart::RightUpperArm),
                                         shoulder, elbow, kUpperArmRadius * s));
    out.push_back(BodyPrimitive::capsule(part(BodyPart::LeftForearm, BodyPart::RightForearm), elbow,
                                         wrist, kForearmRadius * s));
    // The hand ends a radius short of the fingertips so that its rounded end is the tip.
    const Eigen::Vector3d finger_tip = world.at(hand_end_[side]);
    const Eigen::Vector3d hand_end =
        (finger_tip - wrist).norm() > kHandRadius * s
            ? Eigen::Vector3d(finger_tip - kHandRadius * s * (finger_tip - wrist).normalized())
            : wrist;
    out.push_back(BodyPrimitive::capsule(part(BodyPart::LeftHand, BodyPart::RightHand), wrist,
                                         hand_end, kHandRadius * s));
    out.push_back(BodyPrimitive::capsule(part(BodyPart::LeftThigh, BodyPart::RightThigh), hip, knee,
                                         kThighRadius * s));
    out.push_back(BodyPrimitive::capsule(part(BodyPart::LeftShin, BodyPart::RightShin), knee, ankle,
                                         kShinRadius * s));
    out.push_back(BodyPrimitive::capsule(part(BodyPart::LeftFoot, BodyPart::RightFoot), ankle,
                                         world.at(foot_end_[side]), kFootRadius * s));
  }
  return out;
}

}  // namespace hulltrack
