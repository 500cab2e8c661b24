#pragma once
// Joint-space building blocks both second-order solvers (Levenberg-Marquardt and the
// coupled force dynamics) assemble their 26 x 26 systems from: a segment's local twist
// Jacobian, the DOF that move it, a 6 x 6 segment matrix carried into joint space, and the
// hidden-segment hold.
#include <Eigen/Core>

#include "hulltrack/body.hpp"

namespace hulltrack::detail {

using PoseMatrix = Eigen::Matrix<double, kPoseDof, kPoseDof>;

// The segment's Jacobian in its own frame: blockdiag(R^T, R^T) * world twist Jacobian.
void localJacobian(const BodyData& data, int segment, const SegmentJacobian& world,
                   SegmentJacobian& local);

// The segment's own DOF, then its ancestors': the columns of its Jacobian that
// segmentJacobian can make non-zero. Returns their number (at most kPoseDof).
int chainDofs(const BodyModel& model, int segment, int* dofs);

// The spatial inertia of a unit mass at `centre` (segment frame) whose rotational inertia
// about that centre is diag(unit_inertia), as a 6 x 6 matrix on the segment's local twist
// (velocity of the origin, angular velocity).
Eigen::Matrix<double, 6, 6> unitSpatialInertia(const Eigen::Vector3d& centre,
                                               const Eigen::Vector3d& unit_inertia);

// out += local^T m local over the DOF `dofs` (n of them): the rows and columns of the
// others are untouched. Each entry is summed as Eigen's dense products sum it (the rows
// of local^T m one by one, then over the 6 twist components in order), so that a caller
// that replaces a dense product by it gets the same result to the bit.
void addQuadratic(const int* dofs, int n, const SegmentJacobian& local,
                  const Eigen::Matrix<double, 6, 6>& m, PoseMatrix& out);

// The prior of a hidden segment s (s > 0): virtual voxels (stiffness `stiffness`, on the
// segment's local twist) that stay where the segment is held relative to its parent,
// `to_hold` being the tangent from the current pose to the held pose. Each holds the whole
// twist (a prior on the pose, where a point-to-plane voxel sees a third of it). It acts on
// the segment's own joint and, for a hinge on a ball joint, also on the parent's twist (local
// z rotation) that sets the hinge's plane: a capsule's own voxels do not see it turn about
// its axis, only its child's do. Adds the stiffness P to `matrix` and the pull P * offset to
// `force`; returns the hold's energy offset^T P offset / 2 (m^2, as a voxel's d^2 / 2).
double holdHidden(const BodyModel& model, int s, const SegmentJacobian& local,
                  const Eigen::Matrix<double, 6, 6>& stiffness, const PoseTangent& to_hold,
                  PoseMatrix& matrix, PoseTangent& force);

}  // namespace hulltrack::detail
