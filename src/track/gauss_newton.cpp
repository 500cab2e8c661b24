// Levenberg-Marquardt on the point-to-surface distances, the second solver. The paper's
// torso step is already Gauss-Newton for point-to-point pulls when I is the voxels'
// inertia; here the residual is the signed distance itself (point-to-plane, as in ICP),
// whose Hessian sum J^T n n^T J does not stiffen directions the surface does not
// constrain, and all DOF are solved together so that limbs also pull on the torso.
#include <Eigen/Cholesky>

#include "track/joint_space.hpp"
#include "track/solvers.hpp"

namespace hulltrack::detail {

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
    const Eigen::Matrix<double, 6, 6> unit_floor =  // one voxel's worth
        unitSpatialInertia(shape.coreCentre, unitInertia(shape));
    // Point-to-plane sees about a third of each direction.
    const Eigen::Matrix<double, 6, 6> floor = unit_floor * (minimum_mass / 3.0);
    SegmentJacobian local;
    localJacobian(data, s, jacobians[s], local);
    // The floor acts on the segment's own DOF only: one diagonal block of the Hessian.
    const SegmentDescription& d = model.segment(s);
    int dofs[kPoseDof];
    const int n = chainDofs(model, s, dofs);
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
