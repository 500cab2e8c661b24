// The paper's force dynamics (Luck et al. 2002, 3.2): voxel springs -> accelerations ->
// adjustments d = a t^2/2, theta = alpha t^2/2, with the virtual time folded into gain.
#include <Eigen/Cholesky>
#include <cmath>

#include "body/rotation.hpp"
#include "track/solvers.hpp"

namespace hulltrack::detail {
namespace {

constexpr int kLimbs[4][2] = {{int(Segment::RightUpperArm), int(Segment::RightForearm)},
                              {int(Segment::LeftUpperArm), int(Segment::LeftForearm)},
                              {int(Segment::RightThigh), int(Segment::RightShin)},
                              {int(Segment::LeftThigh), int(Segment::LeftShin)}};

// Limb-DOF block (3 x 4) of the Jacobian of a world point rigidly on segment s.
Eigen::Matrix<double, 3, 4> limbPointJacobian(const SegmentJacobian& twist,
                                              const Eigen::Vector3d& lever, int first_dof) {
  Eigen::Matrix<double, 3, 4> j;
  for (int c = 0; c < 4; ++c) {
    const Eigen::Vector3d w = twist.block<3, 1>(3, first_dof + c);
    j.col(c) = twist.block<3, 1>(0, first_dof + c) + w.cross(lever);
  }
  return j;
}

}  // namespace

Eigen::Vector3d unitInertia(const SegmentShape& shape) {
  const Eigen::Vector3d size = 2.0 * (shape.coreHalfExtent.array() + shape.radius).matrix();
  const Eigen::Vector3d sq = size.cwiseProduct(size);
  return Eigen::Vector3d(sq.y() + sq.z(), sq.x() + sq.z(), sq.x() + sq.y()) / 12.0;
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

  // 3.2.1 Torso: a = F / m with m the number of voxels on it; alpha = I^-1 tau with tau
  // the torques about the voxels' centroid and I the (diagonal, body-frame) inertia of
  // the torso model. The rotation turns the torso about that centroid.
  if (const SegmentSums& t = sums[0]; t.count > 0) {
    const Eigen::Matrix3d& r = data.rotation[0];
    const Eigen::Vector3d& o = data.origin[0];
    const double m = std::max(double(t.count), minimum_mass);
    const Eigen::Vector3d force = r * t.force;
    const Eigen::Vector3d centroid = o + r * (t.pointSum / t.count);
    const Eigen::Vector3d torque = r * t.moment + (o - centroid).cross(force);
    const Eigen::Vector3d inertia = m * unitInertia(model.segment(0).shape);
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
    Eigen::Vector4d tau = Eigen::Vector4d::Zero();
    Eigen::Matrix4d inertia = Eigen::Matrix4d::Zero();
    for (int s : limb) {
      const SegmentSums& seg = sums[s];
      if (seg.count == 0) continue;
      const Eigen::Matrix3d& r = data.rotation[s];
      const double m = std::max(double(seg.count), minimum_mass);
      const Eigen::Matrix<double, 3, 4> jv = jacobians[s].block<3, 4>(0, first_dof);
      const Eigen::Matrix<double, 3, 4> jw = jacobians[s].block<3, 4>(3, first_dof);
      tau += jv.transpose() * (r * seg.force) + jw.transpose() * (r * seg.moment);
      const Eigen::Matrix<double, 3, 4> jc =
          limbPointJacobian(jacobians[s], r * (seg.pointSum / seg.count), first_dof);
      const Eigen::Matrix3d rot_inertia =
          m * r * unitInertia(model.segment(s).shape).asDiagonal() * r.transpose();
      inertia += m * jc.transpose() * jc + jw.transpose() * rot_inertia * jw;
    }
    if (tau.isZero(0)) continue;
    // A segment without voxels adds no inertia; a small multiple of the identity keeps M
    // invertible, and since such a segment also adds no torque its joint stays put.
    inertia.diagonal().array() += 1e-6 * inertia.trace() + 1e-9;
    dq.segment<4>(first_dof) = gain * inertia.ldlt().solve(tau);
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
