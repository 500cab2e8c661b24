#pragma once
// The body lies inside its visual hull. Voxel springs pull the model's surface towards
// the voxels near it, but nothing pulls back a part of the model that has moved out of
// the hull into empty space: a forearm that the hull has merged with the torso keeps
// only a few voxels of its own (the hidden-arm hold then keeps its elbow angle), and
// one bent forward off the body is as cheap as the true one lying against it. This term
// pulls such a part back: points on each arm segment's core (its axis, a radius inside
// the body) that have no occupied voxel centre within half a voxel's diagonal of them,
// the farthest a point of an occupied cell lies from its centre, are drawn towards the
// nearest one.
//
// Arms only: legs pass each other at every step, where the nearest voxel of a shin
// that has moved out of the hull is often the other leg's, so the term would pull a
// foot into the other leg (the run that showed it: docs/benchmarks.md, "Why the
// tracker's defaults are what they are").
#include <Eigen/Core>

#include "hulltrack/body.hpp"
#include "track/pose_pull.hpp"
#include "track/voxel_frame.hpp"

namespace hulltrack::detail {

// Adds to `out` a pull for each core point outside the hull, towards its nearest voxel
// centre by the distance beyond the tolerance, as stiff as `weight` voxel springs (out.pulls
// counts the points). Needs forwardKinematics() and frame.prepare() first.
void addContainment(const BodyModel& model, const BodyData& data, const VoxelFrame& frame,
                    double weight, PosePullTerm& out);

}  // namespace hulltrack::detail
