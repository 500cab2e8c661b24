// The paper's force dynamics (Luck et al. 2002, 3.2): voxel springs -> accelerations ->
// adjustments d = a t^2/2, theta = alpha t^2/2, with the virtual time folded into gain.
#include <Eigen/Cholesky>
#include <array>
#include <cmath>

#include "body/rotation.hpp"
#include "track/solvers.hpp"

namespace hulltrack::detail {
namespace {

// The segments the chest's twist carries (turnsWithChest), sized by it: a fixed size
// with fewer of them would pad the list with segment 0, the torso.
constexpr int kTurningWithChestCount = [] {
  int n = 0;
  for (int s = 0; s < kSegmentCount; ++s) n += turnsWithChest(s);
  return n;
}();
constexpr std::array<int, kTurningWithChestCount> kTurningWithChest = [] {
  std::array<int, kTurningWithChestCount> out{};
  int n = 0;
  for (int s = 0; s < kSegmentCount; ++s)
    if (turnsWithChest(s)) out[n++] = s;
  return out;
}();

constexpr int kLimbs[4][2] = {{int(Segment::RightUpperArm), int(Segment::RightForearm)},
                              {int(Segment::LeftUpperArm), int(Segment::LeftForearm)},
                              {int(Segment::RightThigh), int(Segment::RightShin)},
                              {int(Segment::LeftThigh), int(Segment::LeftShin)}};

// tau = J^T f and alpha = M^-1 tau over the `count` DOF from `first_dof` that move the
// given segments (the paper's 3.2.2, see below): M the joint-space inertia of those
// segments, masses = voxel counts placed at the voxels' centroids, plus their rotational
// inertia. Returns alpha (zero when no voxel pulls).
template <int N, typename Segments>
Eigen::Matrix<double, N, 1> jointSpaceAcceleration(const BodyModel& model, const BodyData& data,
                                                   const AllSegmentSums& sums,
                                                   const AllSegmentJacobians& jacobians,
                                                   const Segments& segments, int first_dof,
                                                   double minimum_mass) {
  using Block = Eigen::Matrix<double, 3, N>;
  Eigen::Matrix<double, N, 1> tau = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, N, N> inertia = Eigen::Matrix<double, N, N>::Zero();
  for (int s : segments) {
    const SegmentSums& seg = sums[s];
    if (seg.count == 0) continue;
    const Eigen::Matrix3d& r = data.rotation[s];
    const double m = std::max(double(seg.count), minimum_mass);
    const Block jv = jacobians[s].template block<3, N>(0, first_dof);
    const Block jw = jacobians[s].template block<3, N>(3, first_dof);
    tau += jv.transpose() * (r * seg.force) + jw.transpose() * (r * seg.moment);
    // Jacobian of the voxels' centroid, rigidly on segment s.
    const Eigen::Vector3d lever = r * (seg.pointSum / seg.count);
    Block jc;
    for (int c = 0; c < N; ++c) jc.col(c) = jv.col(c) + jw.col(c).cross(lever);
    const Eigen::Matrix3d rot_inertia =
        m * r * unitInertia(model.segment(s).shape).asDiagonal() * r.transpose();
    inertia += m * jc.transpose() * jc + jw.transpose() * rot_inertia * jw;
  }
  if (tau.isZero(0)) return tau;
  // A segment without voxels adds no inertia; a small multiple of the identity keeps M
  // invertible, and since such a segment also adds no torque its joint stays put.
  inertia.diagonal().array() += 1e-6 * inertia.trace() + 1e-9;
  return inertia.ldlt().solve(tau);
}

}  // namespace

Eigen::Vector3d unitInertia(const SegmentShape& shape) {
  const Eigen::Vector3d size = 2.0 * (shape.coreHalfExtent.array() + shape.radius).matrix();
  const Eigen::Vector3d sq = size.cwiseProduct(size);
  return Eigen::Vector3d(sq.y() + sq.z(), sq.x() + sq.z(), sq.x() + sq.y()) / 12.0;
}

SegmentShape trunkShape(const BodyModel& model) {
  const SegmentShape& lower = model.segment(Segment::Torso).shape;
  const SegmentShape& upper = model.segment(Segment::Chest).shape;
  SegmentShape trunk = lower;
  const double bottom = lower.coreCentre.z() - lower.coreHalfExtent.z();
  const double top = model.segment(Segment::Chest).placement.z() + 2 * upper.coreHalfExtent.z();
  trunk.coreCentre.z() = 0.5 * (bottom + top);
  trunk.coreHalfExtent.z() = 0.5 * (top - bottom);
  return trunk;
}

double surfaceArea(const SegmentShape& shape) {
  // Box faces, a quarter cylinder along each of the 12 edges, a sphere's worth of corners.
  const Eigen::Vector3d e = 2.0 * shape.coreHalfExtent;
  const double r = shape.radius;
  return 2 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x()) + 2 * M_PI * r * e.sum() +
         4 * M_PI * r * r;
}

PoseTangent forceDynamicsStep(const BodyModel& model, const BodyData& data,
                              const AllSegmentSums& sums, const AllSegmentJacobians& jacobians,
                              double gain, double minimum_mass) {
  PoseTangent dq = PoseTangent::Zero();

  // 3.2.1 Torso: the trunk (torso and chest) as the paper's one rigid body: a = F / m with
  // m the number of voxels on it; alpha = I^-1 tau with tau the torques about the
  // voxels' centroid and I the (diagonal, body-frame) inertia of the trunk. The rotation
  // turns the trunk about that centroid. Sums are taken in the world frame about the
  // torso's origin.
  const SegmentSums& t = sums[int(Segment::Torso)];
  const SegmentSums& c = sums[int(Segment::Chest)];
  if (const int count = t.count + c.count; count > 0) {
    const Eigen::Matrix3d& r = data.rotation[0];
    const Eigen::Vector3d& o = data.origin[0];
    Eigen::Vector3d force = r * t.force, moment = r * t.moment, points = r * t.pointSum;
    if (c.count > 0) {
      const Eigen::Matrix3d& rc = data.rotation[int(Segment::Chest)];
      const Eigen::Vector3d lever = data.origin[int(Segment::Chest)] - o;
      const Eigen::Vector3d chest_force = rc * c.force;
      force += chest_force;
      moment += rc * c.moment + lever.cross(chest_force);
      points += rc * c.pointSum + c.count * lever;
    }
    const double m = std::max(double(count), minimum_mass);
    const Eigen::Vector3d centroid = o + points / count;
    const Eigen::Vector3d torque = moment + (o - centroid).cross(force);
    const Eigen::Vector3d inertia = m * unitInertia(trunkShape(model));
    const Eigen::Vector3d alpha = r * (r.transpose() * torque).cwiseQuotient(inertia);
    const Eigen::Vector3d theta = gain * alpha;
    const Eigen::Vector3d d = gain * force / m;
    dq.segment<3>(0) = d + (expMap(theta) * (o - centroid) + centroid - o);
    dq.segment<3>(3) = theta;
  }
  // 3.2.2 Limbs: tau = J^T f over the limb's 4 DOF and alpha = M^-1 tau, with M the
  // joint-space inertia of the limb (segment masses = voxel counts placed at the voxels'
  // centroids, plus their rotational inertia); Coriolis, centrifugal and gravity terms
  // are dropped as in the paper. The paper combines each segment's pulls into one
  // resultant F = sum f_i at L = sum f_i l_i / F along the limb so that the torques at
  // this and every preceding joint are kept. That scalar rule is exact in the plane of
  // the limb only; in 3D a single force cannot keep them when the pulls form a couple
  // (F = 0, torque != 0: a forearm turned about its middle). The resultant here is the
  // equivalent wrench (F, M_o) at the segment's joint, M_o = sum (a_i - o) x f_i, which
  // keeps the torque about every joint exactly: tau = J_v(o)^T F + J_w^T M_o.
  for (const auto& limb : kLimbs) {
    const int first_dof = model.segment(limb[0]).dofOffset;
    dq.segment<4>(first_dof) = gain * jointSpaceAcceleration<4>(model, data, sums, jacobians, limb,
                                                                first_dof, minimum_mass);
  }
  // The chest's twist likewise, the hinge carrying the chest, the head and both arms.
  if (const int dof = model.segment(Segment::Chest).dofOffset; !lockedDof(model, dof)) {
    dq[dof] = gain * jointSpaceAcceleration<1>(model, data, sums, jacobians, kTurningWithChest, dof,
                                               minimum_mass)[0];
  }

  // 3.2.3 Head: alpha = I^-1 tau with torques and inertia about the base of the head.
  if (const SegmentSums& h = sums[int(Segment::Head)]; h.count > 0) {
    const SegmentShape& shape = model.segment(Segment::Head).shape;
    const double m = std::max(double(h.count), minimum_mass);
    const Eigen::Vector3d c = shape.coreCentre;
    const Eigen::Matrix3d inertia =
        m * (Eigen::Matrix3d(unitInertia(shape).asDiagonal()) +
             c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
    // Head-local torque and inertia give the head-local increment integrate() takes.
    dq.segment<3>(model.segment(Segment::Head).dofOffset) = gain * inertia.ldlt().solve(h.moment);
  }
  return dq;
}

double motionBound(const BodyModel& model, const AllSegmentJacobians& jacobians,
                   const PoseTangent& dq) {
  double bound = 0;
  for (int s = 0; s < kSegmentCount; ++s) {
    const SegmentShape& shape = model.segment(s).shape;
    const Eigen::Matrix<double, 6, 1> twist = jacobians[s] * dq;
    const double reach = shape.coreCentre.norm() + shape.coreHalfExtent.norm() + shape.radius;
    bound = std::max(bound, twist.head<3>().norm() + twist.tail<3>().norm() * reach);
  }
  return bound;
}

}  // namespace hulltrack::detail
