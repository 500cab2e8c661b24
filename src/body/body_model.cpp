// BodyModel validation and the default adult proportions.
#include <cmath>
#include <string>

#include "hulltrack/body.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

// Torso; chest on the torso; head and arms on the chest; legs on the torso.
constexpr int kExpectedParent[kSegmentCount] = {-1, 0, 1, 1, 3, 1, 5, 0, 7, 0, 9};
constexpr JointType kExpectedJoint[kSegmentCount] = {
    JointType::Free,  JointType::Hinge, JointType::Ball,  JointType::Ball,
    JointType::Hinge, JointType::Ball,  JointType::Hinge, JointType::Ball,
    JointType::Hinge, JointType::Ball,  JointType::Hinge};

int dofCountOf(JointType type) {
  switch (type) {
    case JointType::Free:
      return 6;
    case JointType::Ball:
      return 3;
    case JointType::Hinge:
      return 1;
  }
  return 0;
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

BodyModel::BodyModel(const std::array<SegmentDescription, kSegmentCount>& segments)
    : segments_(segments) {
  int offset = 0;
  for (int i = 0; i < kSegmentCount; ++i) {
    SegmentDescription& s = segments_[i];
    const std::string name(kSegmentNames[i]);
    if (int(s.segment) != i) throw Error("BodyModel: segment " + name + " out of order");
    if (s.parent != kExpectedParent[i] || s.joint != kExpectedJoint[i])
      throw Error("BodyModel: segment " + name + " has the wrong parent or joint type");
    s.dofOffset = offset;
    s.dofCount = dofCountOf(s.joint);
    offset += s.dofCount;
    if (!finite(s.placement) || !finite(s.hingeAxis) || !finite(s.shape.coreCentre) ||
        !finite(s.shape.coreHalfExtent) || !std::isfinite(s.length))
      throw Error("BodyModel: segment " + name + " has a non-finite value");
    if (!(s.shape.radius > 0) || (s.shape.coreHalfExtent.array() < 0).any())
      throw Error("BodyModel: segment " + name + " needs a positive radius and extents");
    if ((s.lower.array() > s.upper.array()).any())
      throw Error("BodyModel: segment " + name + " has a lower limit above its upper one");
    if (s.joint == JointType::Hinge) {
      if (std::abs(s.hingeAxis.norm() - 1) > 1e-9)
        throw Error("BodyModel: segment " + name + " needs a unit hinge axis");
    }
    if (s.length < 0) throw Error("BodyModel: segment " + name + " has a negative length");
  }
  if (offset != kPoseDof)
    throw Error("BodyModel: DOF layout does not add up to " + std::to_string(kPoseDof));
}

bool lockedDof(const BodyModel& model, int dof) {
  for (const SegmentDescription& s : model.segments())
    if (dof >= s.dofOffset && dof < s.dofOffset + s.dofCount)
      return s.joint == JointType::Hinge && s.lower.x() == s.upper.x();
  return false;
}

void splitTrunk(std::array<SegmentDescription, kSegmentCount>& segments, double waist_fraction,
                bool rigid) {
  if (!(waist_fraction > 0 && waist_fraction < 1))
    throw Error("splitTrunk: the waist must lie inside the trunk (fraction in (0, 1))");
  SegmentDescription& torso = segments[int(Segment::Torso)];
  SegmentDescription& chest = segments[int(Segment::Chest)];
  const SegmentShape trunk = torso.shape;
  const double height = 2 * trunk.coreHalfExtent.z();
  const double bottom = trunk.coreCentre.z() - trunk.coreHalfExtent.z();
  const double lower_height = waist_fraction * height, upper_height = height - lower_height;
  // The hinge on the core's axis, so that a twist turns the chest's section in place.
  // Axial rotation of the trunk is about 35 degrees either way in the thoracic spine and
  // 5 in the lumbar (standard ranges of motion). Bending and leaning the chest on the
  // torso as well (a ball joint, 28 DOF) was tried and fitted no better: 2.29 cm against
  // 2.25 on the standard scene at two-inch, 1.80 against 1.79 at one-inch, with the
  // sideways lean wandering where the hull cannot see it.
  chest.placement = {trunk.coreCentre.x(), trunk.coreCentre.y(), bottom + lower_height};
  chest.hingeAxis = Eigen::Vector3d::UnitZ();
  chest.lower = Eigen::Vector3d::Constant(rigid ? 0.0 : -0.7);
  chest.upper = Eigen::Vector3d::Constant(rigid ? 0.0 : 0.7);
  chest.length = 0;
  chest.shape.radius = trunk.radius;
  chest.shape.coreCentre = {0, 0, upper_height / 2};
  chest.shape.coreHalfExtent = {trunk.coreHalfExtent.x(), trunk.coreHalfExtent.y(),
                                upper_height / 2};
  torso.shape.coreCentre.z() = bottom + lower_height / 2;
  torso.shape.coreHalfExtent.z() = lower_height / 2;
  for (Segment s : {Segment::Head, Segment::RightUpperArm, Segment::LeftUpperArm})
    segments[int(s)].placement -= chest.placement;
}

double BodyModel::stature() const {
  Pose neutral;
  BodyData data;
  forwardKinematics(*this, neutral, data);
  double top = -1e9, bottom = 1e9;
  for (int i = 0; i < kSegmentCount; ++i) {
    const SegmentShape& shape = segments_[i].shape;
    // Neutral frames are all axis aligned, so the z extent is the core's plus radius.
    const double centre_z = toWorld(data, i, shape.coreCentre).z();
    const double half = std::abs((data.rotation[i] * shape.coreHalfExtent).z()) + shape.radius;
    top = std::max(top, centre_z + half);
    bottom = std::min(bottom, centre_z - half);
  }
  return top - bottom;
}

BodyModel defaultBodyModel(double height) {
  if (!(height > 0.5 && height < 3.0))
    throw Error("defaultBodyModel: height " + std::to_string(height) + " m is implausible");
  const double h = height;
  std::array<SegmentDescription, kSegmentCount> s;
  for (int i = 0; i < kSegmentCount; ++i) {
    s[i].segment = Segment(i);
    s[i].parent = kExpectedParent[i];
    s[i].joint = kExpectedJoint[i];
  }
  // Fractions of stature (Winter's table of Drillis-Contini ratios, rounded): upper arm
  // 0.186, forearm 0.146, thigh 0.245, shank 0.246; shoulder width 0.259 (biacromial).
  const double upper_arm = 0.186 * h, forearm = 0.146 * h;
  const double thigh = 0.245 * h, shin = 0.246 * h;
  const double r_upper_arm = 0.0274 * h, r_forearm = 0.0229 * h;
  const double r_thigh = 0.0429 * h, r_shin = 0.0286 * h;
  const double torso_half_width = 0.0886 * h, torso_depth_radius = 0.0571 * h;
  const double torso_core_height = 0.2514 * h;
  const double hip_half_width = 0.0514 * h;
  const double shoulder_height = 0.2686 * h;  // above the pelvis
  const double r_head = 0.0543 * h;
  // The neck sits on the torso's top surface and the head's core starts half a head
  // radius above it (acquisition measures the head with the same convention).
  const double neck_height = torso_core_height + torso_depth_radius;
  // Stature = r_shin + shin + thigh + neck + head core top + r_head.
  const double head_core_top = h - (r_shin + shin + thigh + neck_height + r_head);
  const double head_core_bottom = 0.5 * r_head;

  SegmentDescription& torso = s[int(Segment::Torso)];
  torso.shape.coreCentre = {0, 0, torso_core_height / 2};
  torso.shape.coreHalfExtent = {0, torso_half_width - torso_depth_radius, torso_core_height / 2};
  torso.shape.radius = torso_depth_radius;

  SegmentDescription& head = s[int(Segment::Head)];
  head.placement = {0, 0, neck_height};
  head.shape.coreCentre = {0, 0, (head_core_top + head_core_bottom) / 2};
  head.shape.coreHalfExtent = {0, 0, (head_core_top - head_core_bottom) / 2};
  head.shape.radius = r_head;
  // Lateral bend, nod (flexion forward = negative swing about y), axial turn (of the
  // head on the chest).
  head.lower = {-0.7, -1.0, -1.3};
  head.upper = {0.7, 0.8, 1.3};

  auto limb = [&](Segment seg, double length, double radius) -> SegmentDescription& {
    SegmentDescription& d = s[int(seg)];
    d.length = length;
    d.shape.coreCentre = {0, 0, -length / 2};
    d.shape.coreHalfExtent = {0, 0, length / 2};
    d.shape.radius = radius;
    return d;
  };
  for (int side = 0; side < 2; ++side) {
    const double y = side == 0 ? -1.0 : 1.0;  // right limbs on -Y
    const Segment ua = side == 0 ? Segment::RightUpperArm : Segment::LeftUpperArm;
    const Segment fa = side == 0 ? Segment::RightForearm : Segment::LeftForearm;
    const Segment th = side == 0 ? Segment::RightThigh : Segment::LeftThigh;
    const Segment sh = side == 0 ? Segment::RightShin : Segment::LeftShin;
    // The hanging upper arm lies flush against the torso's side.
    SegmentDescription& upper = limb(ua, upper_arm, r_upper_arm);
    upper.placement = {0, y * (torso_half_width + r_upper_arm), shoulder_height};
    // Swing about x moves the arm towards +Y: abduction is -x on the right, +x on the
    // left, up to ~170 deg; flexion (forward) is -y swing up to ~170 deg, extension 60.
    upper.lower = side == 0 ? Eigen::Vector3d(-3.0, -3.0, -1.6) : Eigen::Vector3d(-0.7, -3.0, -1.6);
    upper.upper = side == 0 ? Eigen::Vector3d(0.7, 1.05, 1.6) : Eigen::Vector3d(3.0, 1.05, 1.6);
    SegmentDescription& lower_arm = limb(fa, forearm, r_forearm);
    lower_arm.placement = {0, 0, -upper_arm};
    lower_arm.hingeAxis = -Eigen::Vector3d::UnitY();  // flexion brings the hand forward
    lower_arm.lower = Eigen::Vector3d::Constant(-0.05);
    lower_arm.upper = Eigen::Vector3d::Constant(2.6);
    SegmentDescription& upper_leg = limb(th, thigh, r_thigh);
    upper_leg.placement = {0, y * hip_half_width, 0};
    // Hip: abduction 45 deg, adduction 30; flexion 125 (-y swing), extension 30; +-45 turn.
    upper_leg.lower =
        side == 0 ? Eigen::Vector3d(-0.8, -2.2, -0.8) : Eigen::Vector3d(-0.5, -2.2, -0.8);
    upper_leg.upper = side == 0 ? Eigen::Vector3d(0.5, 0.55, 0.8) : Eigen::Vector3d(0.8, 0.55, 0.8);
    SegmentDescription& lower_leg = limb(sh, shin, r_shin);
    lower_leg.placement = {0, 0, -thigh};
    lower_leg.hingeAxis = Eigen::Vector3d::UnitY();  // flexion swings the foot backwards
    lower_leg.lower = Eigen::Vector3d::Constant(-0.05);
    lower_leg.upper = Eigen::Vector3d::Constant(2.5);
  }
  splitTrunk(s, kWaistFraction, false);
  return BodyModel(s);
}

}  // namespace hulltrack
