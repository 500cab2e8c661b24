// Levenberg-Marquardt on the point-to-surface distances, the second solver. The paper's
// torso step is already Gauss-Newton for point-to-point pulls when I is the voxels'
// inertia; here the residual is the signed distance itself (point-to-plane, as in ICP),
// whose Hessian sum J^T n n^T J does not stiffen directions the surface does not
// constrain, and all DOF are solved together so that limbs also pull on the torso.
#include <Eigen/Cholesky>

#include "track/solvers.hpp"

namespace hulltrack::detail {
namespace {

// The prior of a hidden segment s: virtual voxels (stiffness `stiffness`, in the
// segment's local twist) that stay where the segment is held (where it was when the
// frame started, a forearm's elbow relaxed a step), relative to its parent. Each holds the whole
// twist (a prior on the pose, where a point-to-plane voxel sees a third of it). It acts on the
// segment's own joint and, for a hinge, also on the parent's twist (local z rotation) that sets the
// hinge's plane: a capsule's own voxels do not see it turn about its axis, only its child's do.
void holdHidden(const BodyModel& model, int s, const SegmentJacobian& local,
                const Eigen::Matrix<double, 6, 6>& stiffness, const PoseTangent& to_hold,
                Eigen::Matrix<double, kPoseDof, kPoseDof>& hessian, PoseTangent& gradient) {
  const SegmentDescription& d = model.segment(s);
  int dofs[4], n = 0;
  for (int c = 0; c < d.dofCount; ++c) dofs[n++] = d.dofOffset + c;
  if (d.joint == JointType::Hinge && model.segment(d.parent).joint == JointType::Ball)
    dofs[n++] = model.segment(d.parent).dofOffset + 2;
  Eigen::Matrix<double, 6, 4> j = Eigen::Matrix<double, 6, 4>::Zero();
  Eigen::Vector4d offset = Eigen::Vector4d::Zero();
  for (int c = 0; c < n; ++c) {
    j.col(c) = local.col(dofs[c]);
    offset(c) = to_hold(dofs[c]);
  }
  const Eigen::Matrix4d p = j.transpose() * stiffness * j;
  const Eigen::Vector4d pull = p * offset;
  for (int a = 0; a < n; ++a) {
    gradient(dofs[a]) += pull(a);
    for (int b = 0; b < n; ++b) hessian(dofs[a], dofs[b]) += p(a, b);
  }
}

// hessian += local^T m local over the DOF `dofs` (n of them): the rows and columns of the
// others are untouched. Each entry is summed as Eigen's dense products sum it (the rows
// of local^T m one by one, then over the 6 twist components in order), so the tracking is
// the same to the bit; Eigen ran these products, whose sizes it does not know at compile
// time, through its general matrix product, a fifth of a two-inch frame's tracking.
void addQuadratic(const int* dofs, int n, const SegmentJacobian& local,
                  const Eigen::Matrix<double, 6, 6>& m,
                  Eigen::Matrix<double, kPoseDof, kPoseDof>& hessian) {
  Eigen::Matrix<double, 6, kPoseDof> chosen;  // columns 0..n-1: local's at dofs
  for (int i = 0; i < n; ++i) chosen.col(i) = local.col(dofs[i]);
  Eigen::Matrix<double, kPoseDof, 6> left;  // rows 0..n-1: local^T m
  for (int i = 0; i < n; ++i) left.row(i) = chosen.col(i).transpose() * m;
  // Only the first n rows of `left` hold a DOF: the columns are summed over those alone
  // (each entry in the same order as over all 26, so the same to the bit).
  Eigen::Matrix<double, kPoseDof, 1> column;
  for (int j = 0; j < n; ++j) {
    column.head(n) = left.col(0).head(n) * chosen(0, j);
    for (int k = 1; k < 6; ++k) column.head(n) += left.col(k).head(n) * chosen(k, j);
    for (int i = 0; i < n; ++i) hessian(dofs[i], dofs[j]) += column(i);
  }
}

}  // namespace

PoseTangent gaussNewtonStep(const BodyModel& model, const BodyData& data,
                            const AllSegmentSums& sums, const AllSegmentJacobians& jacobians,
                            double damping, double minimum_mass,
                            const std::array<double, kSegmentCount>& hidden_mass,
                            const PoseTangent& to_hold, const PosePullTerm* pulls) {
  Eigen::Matrix<double, kPoseDof, kPoseDof> hessian =
      Eigen::Matrix<double, kPoseDof, kPoseDof>::Zero();
  PoseTangent gradient = PoseTangent::Zero();
  for (int s = 0; s < kSegmentCount; ++s) {
    // The floor: minimum_mass voxels spread over the shape resist a twist about the
    // shape's centre like a point cloud of that inertia would. It resists the segment's
    // motion relative to its parent (its own joint's DOF), not its motion in the world:
    // a world-space floor on a forearm without voxels holds the forearm still while the
    // upper arm swings, and the elbow folds up frame after frame; relative to the parent
    // the forearm keeps its elbow angle and goes where the upper arm takes it.
    if (sums[s].count == 0 && minimum_mass <= 0 && hidden_mass[s] <= 0) continue;
    const SegmentShape& shape = model.segment(s).shape;
    Eigen::Matrix<double, 6, 6> floor = Eigen::Matrix<double, 6, 6>::Zero();
    const Eigen::Vector3d c = shape.coreCentre;
    const Eigen::Matrix3d cx =
        (Eigen::Matrix3d() << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0).finished();
    floor.topLeftCorner<3, 3>().setIdentity();
    floor.topRightCorner<3, 3>() = -cx;
    floor.bottomLeftCorner<3, 3>() = cx;
    floor.bottomRightCorner<3, 3>() = Eigen::Matrix3d(unitInertia(shape).asDiagonal()) - cx * cx;
    const Eigen::Matrix<double, 6, 6> unit_floor = floor;  // one voxel's worth
    floor *= minimum_mass / 3.0;  // point-to-plane sees about a third of each direction
    // Local twist of the segment = blockdiag(R^T, R^T) * world twist.
    SegmentJacobian local;
    local.topRows<3>() = data.rotation[s].transpose() * jacobians[s].topRows<3>();
    local.bottomRows<3>() = data.rotation[s].transpose() * jacobians[s].bottomRows<3>();
    // The floor acts on the segment's own DOF only: one diagonal block of the Hessian.
    const SegmentDescription& d = model.segment(s);
    // The segment's own DOF, then its ancestors': the columns of its Jacobian that
    // segmentJacobian can make non-zero (the others' terms are zero).
    int dofs[kPoseDof], n = 0;
    for (int a = s; a >= 0; a = model.segment(a).parent)
      for (int c = 0; c < model.segment(a).dofCount; ++c)
        dofs[n++] = model.segment(a).dofOffset + c;
    addQuadratic(dofs, n, local, sums[s].hessian, hessian);
    addQuadratic(dofs, d.dofCount, local, floor, hessian);
    gradient.noalias() += local.transpose() * sums[s].gradient;
    if (s > 0 && hidden_mass[s] > 0)
      holdHidden(model, s, local, hidden_mass[s] * unit_floor, to_hold, hessian, gradient);
  }
  if (pulls) {
    hessian += pulls->hessian;
    gradient += pulls->gradient;
  }
  // A locked joint (the paper's rigid torso: a chest without range) takes no step.
  for (int dof = 0; dof < kPoseDof; ++dof) {
    if (!lockedDof(model, dof)) continue;
    hessian.row(dof).setZero();
    hessian.col(dof).setZero();
    gradient(dof) = 0;
  }
  const double scale = hessian.trace() / kPoseDof;
  if (!(scale > 0)) return PoseTangent::Zero();
  // Unobservable directions (the twist of a straight capsule) get a tiny ridge.
  hessian.diagonal() = hessian.diagonal() * (1 + damping) + PoseTangent::Constant(1e-6 * scale);
  return hessian.ldlt().solve(gradient);
}

}  // namespace hulltrack::detail
