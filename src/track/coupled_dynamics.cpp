// The paper's force dynamics (Luck et al. 2002, 3.2) over the whole body at once: the
// voxel springs' forces become joint torques through the Jacobian transpose, tau = J^T F,
// and tau = M theta'' is solved over all 26 DOF with the torso as a floating base, M the
// joint-space inertia of the voxels' masses at their segments. One solve couples what the
// paper splits into torso, limbs and head: a limb's pull moves the torso as far as the
// limb's and the body's masses share it, and the torso's motion carries the limbs.
#include <Eigen/Cholesky>
#include <algorithm>

#include "track/joint_space.hpp"
#include "track/solvers.hpp"

namespace hulltrack::detail {

double springEnergy(const float* distance, int count, double reach) {
  const float r = float(reach);
  double sum = 0;
  for (int i = 0; i < count; ++i) {
    const double d = std::min(distance[i], r);
    sum += d * d;
  }
  return 0.5 * sum;
}

PoseTangent coupledForceStep(const BodyModel& model, const BodyData& data,
                             const AllSegmentSums& sums, const AllSegmentJacobians& jacobians,
                             double minimum_mass,
                             const std::array<double, kSegmentCount>& hidden_mass,
                             const PoseTangent& to_hold, const PosePullTerm* pulls,
                             double* prior_energy) {
  PoseMatrix inertia = PoseMatrix::Zero();
  PoseTangent tau = PoseTangent::Zero();
  double energy = 0;
  for (int s = 0; s < kSegmentCount; ++s) {
    const SegmentSums& seg = sums[s];
    const double mass = std::max(double(seg.count), minimum_mass);
    if (!(mass > 0) && hidden_mass[s] <= 0 && seg.hessian.isZero(0)) continue;
    const SegmentShape& shape = model.segment(s).shape;
    SegmentJacobian local;
    localJacobian(data, s, jacobians[s], local);
    int dofs[kPoseDof];
    const int n = chainDofs(model, s, dofs);
    // The segment's mass: its voxels at their centroid (the shape's centre when it has
    // none), turning with the inertia of the shape taken as a solid box.
    const Eigen::Vector3d centre =
        seg.count > 0 ? Eigen::Vector3d(seg.pointSum / seg.count) : shape.coreCentre;
    if (mass > 0)
      addQuadratic(dofs, n, local, mass * unitSpatialInertia(centre, unitInertia(shape)), inertia);
    // The voxels' wrench on the segment (force, moment about its origin, segment frame), and
    // the silhouette coverage's pulls, which the association leaves in the Gauss-Newton sums:
    // their virtual voxels carry mass along their pull.
    Eigen::Matrix<double, 6, 1> wrench;
    wrench << seg.force, seg.moment;
    wrench += seg.gradient;
    tau.noalias() += local.transpose() * wrench;
    if (!seg.hessian.isZero(0)) addQuadratic(dofs, n, local, seg.hessian, inertia);
    // A hidden segment's hold: virtual voxels with their mass, as for Levenberg-Marquardt.
    if (s > 0 && hidden_mass[s] > 0)
      energy +=
          holdHidden(model, s, local,
                     hidden_mass[s] * unitSpatialInertia(shape.coreCentre, unitInertia(shape)),
                     to_hold, inertia, tau);
  }
  if (pulls) {
    inertia += pulls->hessian;
    tau += pulls->gradient;
    energy += pulls->energy;
  }
  if (prior_energy) *prior_energy = energy;
  // A locked joint (the paper's rigid torso: a chest without range) takes no step.
  for (int dof = 0; dof < kPoseDof; ++dof) {
    if (!lockedDof(model, dof)) continue;
    inertia.row(dof).setZero();
    inertia.col(dof).setZero();
    tau(dof) = 0;
  }
  const double scale = inertia.trace() / kPoseDof;
  if (!(scale > 0) || tau.isZero(0)) return PoseTangent::Zero();
  // A tiny ridge keeps M invertible where no mass moves a DOF (a locked joint).
  inertia.diagonal().array() += 1e-6 * scale;
  return inertia.ldlt().solve(tau);
}

}  // namespace hulltrack::detail
