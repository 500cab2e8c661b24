#pragma once
// One iteration's adjustment of the pose from the per-segment voxel sums: the paper's
// force dynamics (3.2.1-3.2.3) as written, the same dynamics coupled over the whole body,
// and Levenberg-Marquardt.
#include <array>

#include "hulltrack/body.hpp"
#include "track/association.hpp"
#include "track/pose_pull.hpp"

namespace hulltrack::detail {

using AllSegmentJacobians = std::array<SegmentJacobian, kSegmentCount>;

// Rotational inertia per unit mass of a segment shape about its core centre, in the
// segment frame (the shape taken as a solid box of its outer dimensions).
Eigen::Vector3d unitInertia(const SegmentShape& shape);

// The one-piece trunk that splitTrunk() cut into torso and chest, in the torso frame.
SegmentShape trunkShape(const BodyModel& model);

// Area of a segment's surface (swept-sphere box), m^2.
double surfaceArea(const SegmentShape& shape);

// The paper's force dynamics as written (torso, limbs and head apart); gain = k t^2 / 2.
PoseTangent forceDynamicsStep(const BodyModel& model, const BodyData& data,
                              const AllSegmentSums& sums, const AllSegmentJacobians& jacobians,
                              double gain, double minimum_mass);

// argmin of the sum of squared signed distances, linearised, with damping
// `damping` * diag(H): all DOF coupled; locked DOF (lockedDof()) stay at zero. Each segment also
// gets the stiffness of minimum_mass voxels spread over it, the counterpart of the force dynamics'
// floor. hidden_mass[s] > 0 adds as many virtual voxels that pull segment s (s > 0) towards
// where it is held relative to its parent, `to_hold` being the tangent from the current pose
// to the hold's pose (the frame's first pose, a hidden elbow relaxed a step). `pulls` adds
// further point pulls (the hull containment; the silhouette coverage adds to `sums`).
PoseTangent gaussNewtonStep(const BodyModel& model, const BodyData& data,
                            const AllSegmentSums& sums, const AllSegmentJacobians& jacobians,
                            double damping, double minimum_mass,
                            const std::array<double, kSegmentCount>& hidden_mass,
                            const PoseTangent& to_hold, const PosePullTerm* pulls = nullptr);

// Half the sum of squared signed distances (m^2) over `count` voxels, each capped at
// `reach`: the energy of the voxel springs, whose pull (force = d n) is its negative
// gradient for a fixed association; a voxel beyond the reach adds reach^2 / 2 and no pull.
double springEnergy(const float* distance, int count, double reach);

// The coupled force dynamics: theta'' = M^-1 tau over all DOF, tau = J^T F the torques of
// the voxel springs (first-order sums), of the silhouette coverage's pulls (left in the
// sums' gradient and Hessian) and of the priors (hidden-segment holds as in
// gaussNewtonStep, `pulls`: the hull containment), and M the joint-space inertia: each
// segment's mass, max(voxel count, minimum_mass), at its voxels' centroid with the
// rotational inertia of its shape, plus the priors' virtual voxels' mass along their pulls.
// Returns theta'' for a unit spring constant, the adjustment for k t^2 / 2 = 1 (zero when
// nothing pulls); `prior_energy` gets the priors' energy (m^2; the coverage's comes from
// CoverageTerm::accumulate).
PoseTangent coupledForceStep(const BodyModel& model, const BodyData& data,
                             const AllSegmentSums& sums, const AllSegmentJacobians& jacobians,
                             double minimum_mass,
                             const std::array<double, kSegmentCount>& hidden_mass,
                             const PoseTangent& to_hold, const PosePullTerm* pulls,
                             double* prior_energy);

// Upper bound on how far any surface point moves under a tangent step dq.
double motionBound(const BodyModel& model, const AllSegmentJacobians& jacobians,
                   const PoseTangent& dq);

}  // namespace hulltrack::detail
