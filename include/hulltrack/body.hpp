#pragma once
// The articulated body of the paper's Section 3 (its Figure 2), with the trunk in two
// pieces: eleven rigid segments and 26 degrees of freedom, split the way Pinocchio
// splits Model and Data:
//   BodyModel  immutable description (tree, joint placements, limits, shapes, names),
//   Pose       the per-frame state (a point on the configuration manifold),
//   BodyData   the buffers forwardKinematics() fills (frames, joint centres).
// The paper's torso is one rigid body (25 DOF). Here the chest turns on the lower trunk
// about the spine (a hinge at the waist, the 26th DOF): a walking person's shoulders
// counter-rotate against the pelvis by up to 25 degrees (CMU 131_01), 7 cm at a
// shoulder. A chest whose range is empty (lower = upper = 0) is the paper's rigid
// torso: the solvers then leave its DOF alone (see lockedDof()).
// Steps are taken in the tangent space through integrate(), never by adding to angles:
// ball joints and the torso rotate by the exponential map, so no pose is a singularity
// (the paper's claim; see tests/test_body.cpp).
//
// Conventions: world frame right-handed, Z up, metres, radians. Every segment frame
// reads world = origin + rotation * local. In the neutral pose (all rotations identity,
// all hinge angles 0) the body stands erect facing +X of its torso frame, Y to its left,
// arms hanging down, legs straight. Limb frames have their origin at the proximal joint
// and the limb along local -Z (distal joint at (0,0,-length)); torso, chest and head
// point +Z.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "hulltrack/joints.hpp"

namespace hulltrack {

enum class Segment : int {
  Torso,  // the root: pelvis and lower trunk, origin midway between the hip joints
  Chest,  // the upper trunk, on the torso at the waist; carries the head and the arms
  Head,
  RightUpperArm,
  RightForearm,
  LeftUpperArm,
  LeftForearm,
  RightThigh,
  RightShin,
  LeftThigh,
  LeftShin,
};
inline constexpr int kSegmentCount = 11;
inline constexpr std::array<std::string_view, kSegmentCount> kSegmentNames = {
    "torso",         "chest",          "head",         "right_upper_arm",
    "right_forearm", "left_upper_arm", "left_forearm", "right_thigh",
    "right_shin",    "left_thigh",     "left_shin"};
// The first of the four limbs' segments (upper arm or thigh, then forearm or shin, each
// limb's two segments in a row: right arm, left arm, right leg, left leg).
inline constexpr int kFirstLimbSegment = int(Segment::RightUpperArm);
// The arms' four segments (the first two limbs).
inline constexpr bool isArmSegment(int segment) {
  return segment >= kFirstLimbSegment && segment < kFirstLimbSegment + 4;
}
// What the chest's turn carries: the chest itself, the head and both arms (not the torso
// and the legs).
inline constexpr bool turnsWithChest(int segment) {
  return segment == int(Segment::Chest) || segment == int(Segment::Head) || isArmSegment(segment);
}

// Dimension of the tangent space (the paper's 25 DOF and the chest's twist). Layout, by
// segment order:
//   [0,3)  torso translation, world frame      [3,6)  torso rotation, world frame
//   [6]    chest twist about the spine (the torso's z axis)
//   [7,10) neck (head), head-local rotation vector
//   [10,13) right shoulder, [13] right elbow, [14,17) left shoulder, [17] left elbow,
//   [18,21) right hip, [21] right knee, [22,25) left hip, [25] left knee.
// Each limb's four DOF are contiguous (shoulder then elbow, hip then knee).
inline constexpr int kPoseDof = 26;
using PoseTangent = Eigen::Matrix<double, kPoseDof, 1>;

enum class JointType { Free, Ball, Hinge };

// Segment surface: a swept-sphere box (the set of points within `radius` of an
// axis-aligned box "core" in the segment frame). A core of zero extent in x and y is a
// capsule; the torso is a rounded slab. Distance to it is closed form (clamp then
// subtract the radius), which is what makes voxel association cheap.
struct SegmentShape {
  Eigen::Vector3d coreCentre = Eigen::Vector3d::Zero();      // segment frame, m
  Eigen::Vector3d coreHalfExtent = Eigen::Vector3d::Zero();  // >= 0, m
  double radius = 0;                                         // > 0, m
};

struct SegmentDescription {
  Segment segment = Segment::Torso;
  int parent = -1;  // segment index; -1 for the torso (the root)
  JointType joint = JointType::Free;
  // Proximal joint position in the parent's frame (hips and the waist are fixed points
  // of the torso frame, shoulders and neck of the chest's; elbows and knees the
  // parents' distal joints).
  Eigen::Vector3d placement = Eigen::Vector3d::Zero();
  Eigen::Vector3d hingeAxis = Eigen::Vector3d::UnitY();  // segment frame, unit (Hinge)
  // Joint limits, radians. Ball: (swing about x, swing about y, twist about z) from the
  // swing-twist split of the joint rotation, twist about the segment's long axis, swing
  // as a rotation vector in the xy plane. Hinge: element 0 is the angle range.
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(-1e9);
  Eigen::Vector3d upper = Eigen::Vector3d::Constant(1e9);
  double length = 0;  // proximal to distal joint (limbs); 0 where there is none
  SegmentShape shape;
  int dofOffset = 0;  // first tangent index
  int dofCount = 0;   // 6, 3 or 1
};

// Immutable once built. The constructor checks the tree (parents precede children,
// DOF layout as above, shapes positive, limits ordered) and throws hulltrack::Error.
class BodyModel {
 public:
  explicit BodyModel(const std::array<SegmentDescription, kSegmentCount>& segments);
  const SegmentDescription& segment(Segment s) const { return segments_[int(s)]; }
  const SegmentDescription& segment(int s) const { return segments_[s]; }
  const std::array<SegmentDescription, kSegmentCount>& segments() const { return segments_; }
  // Height of the top of the head above the soles in the neutral pose, m.
  double stature() const;

 private:
  std::array<SegmentDescription, kSegmentCount> segments_;
};

// Cuts a one-piece trunk in two: `segments` describe the trunk as the torso's shape and
// the head's and arms' placements in the torso frame (the chest's entries are
// ignored). The chest gets the part of the torso's core above the waist, a fraction
// `waist_fraction` of the core's height up from its bottom, and its hinge there on the
// core's axis; the head and the arms are re-based onto it. The union of the two shapes
// is the one-piece trunk, so in the neutral pose the body is unchanged. A `rigid` trunk
// gets a chest without range: the paper's torso.
void splitTrunk(std::array<SegmentDescription, kSegmentCount>& segments, double waist_fraction,
                bool rigid);
// The waist, as a fraction of the trunk's core height up from its bottom: about the
// navel (L3), below which the lumbar spine turns little.
inline constexpr double kWaistFraction = 1.0 / 3.0;

// True for a tangent coordinate whose joint cannot move (a hinge with an empty range):
// solvers leave it at zero.
bool lockedDof(const BodyModel& model, int dof);

// Plausible adult proportions (Drillis-Contini segment ratios as tabulated by Winter,
// "Biomechanics and Motor Control of Human Movement") scaled to `height` metres, with
// limits from standard ranges of motion. Used by tests and the synthetic renderer.
BodyModel defaultBodyModel(double height = 1.75);

// Per-frame state. Ball joints hold the rotation of the segment relative to its parent
// (parent_from_segment); hinge angles are about the segment's hingeAxis. Entries not
// used by a segment's joint type stay identity / zero.
struct Pose {
  Eigen::Vector3d torsoPosition = Eigen::Vector3d::Zero();            // pelvis, world, m
  Eigen::Quaterniond torsoRotation = Eigen::Quaterniond::Identity();  // world_from_torso
  std::array<Eigen::Quaterniond, kSegmentCount> jointRotation;
  std::array<double, kSegmentCount> hingeAngle{};
  Pose();
};

// Moves along the manifold: torso p' = p + v, R' = exp(w) R (world-frame increments);
// ball joints R' = R exp(w) (segment-local increment); hinge theta' = theta + d.
Pose integrate(const BodyModel& model, const Pose& pose, const PoseTangent& dq);
// The tangent that integrate() maps `from` to `to` with (rotation angles within pi).
PoseTangent difference(const BodyModel& model, const Pose& from, const Pose& to);
// Projects every joint into its limits (swing-twist clamping for ball joints).
// Returns true when something had to move.
bool clampToLimits(const BodyModel& model, Pose* pose);
// True when every joint is within its limits (to `tolerance` radians).
bool withinLimits(const BodyModel& model, const Pose& pose, double tolerance = 1e-9);
// Swing (x, y) and twist (z) coordinates of a ball-joint rotation, as limited above.
Eigen::Vector3d swingTwist(const Eigen::Quaterniond& rotation);
Eigen::Quaterniond fromSwingTwist(const Eigen::Vector3d& swing_twist);

// Buffers filled by forwardKinematics(); build once per model and reuse.
struct BodyData {
  std::array<Eigen::Matrix3d, kSegmentCount> rotation;  // world_from_segment
  std::array<Eigen::Vector3d, kSegmentCount> origin;    // proximal joint, world
  // Joint centres of joints.hpp. Head = the centre of the head shape's core; pelvis =
  // the torso origin (the midpoint of the hips); neck = the head segment's origin.
  std::array<Eigen::Vector3d, kJointCount> jointCentre;
  BodyData();
};

void forwardKinematics(const BodyModel& model, const Pose& pose, BodyData& data);

// World-frame point of a segment-frame point (after forwardKinematics).
inline Eigen::Vector3d toWorld(const BodyData& data, int segment, const Eigen::Vector3d& local) {
  return data.origin[segment] + data.rotation[segment] * local;
}

// Segment twist Jacobian: rows 0..2 the world velocity of the segment's origin, rows
// 3..5 its world angular velocity, per unit of each tangent coordinate. Columns of DOF
// that do not move the segment are zero. Needs forwardKinematics() first.
using SegmentJacobian = Eigen::Matrix<double, 6, kPoseDof>;
void segmentJacobian(const BodyModel& model, const BodyData& data, int segment,
                     SegmentJacobian& jacobian);
// d(world point rigidly attached to `segment`) / d(tangent): J = top - [x - o]_x bottom.
using PointJacobian = Eigen::Matrix<double, 3, kPoseDof>;
void pointJacobian(const BodyModel& model, const BodyData& data, int segment,
                   const Eigen::Vector3d& world_point, PointJacobian& jacobian);

// Signed distance (negative inside) from a segment-frame point to a shape, with the
// nearest surface point and the outward normal there (zero on the core itself).
double signedDistance(const SegmentShape& shape, const Eigen::Vector3d& local,
                      Eigen::Vector3d* surface_point = nullptr, Eigen::Vector3d* normal = nullptr);

// The voxels with finite coordinates: `voxels` itself when all are, otherwise `scratch`,
// filled with the finite ones (a NaN or infinite voxel says nothing about the body; the
// tracker and the acquisition leave such voxels out).
const std::vector<Eigen::Vector3f>& finiteVoxels(const std::vector<Eigen::Vector3f>& voxels,
                                                 std::vector<Eigen::Vector3f>& scratch);

// Voxel centres of the grid cells (side voxel_size, centres at integer multiples of it
// plus grid_offset) whose centre lies inside the posed body. Ground truth for tests,
// benchmarks and the synthetic pipeline.
std::vector<Eigen::Vector3f> voxelizeBody(
    const BodyModel& model, const Pose& pose, double voxel_size,
    const Eigen::Vector3d& grid_offset = Eigen::Vector3d::Zero());

}  // namespace hulltrack
