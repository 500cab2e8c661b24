#pragma once
// Association of voxels to the nearest segment surface (the paper's 3.2) and the
// per-segment sums both solvers need. Everything here is in float on contiguous arrays
// so that Eigen's packet math vectorises it; sums are returned in double.
#include <Eigen/Core>
#include <array>

#include "hulltrack/body.hpp"
#include "track/voxel_frame.hpp"

namespace hulltrack::detail {

// Sums over the voxels associated with one segment, in that segment's frame (points
// relative to its origin). The force of a voxel p on its nearest surface point a is the
// spring f = (p - a) = -d n, with d the signed distance and n the outward normal.
struct SegmentSums {
  int count = 0;                                       // the segment's "mass"
  Eigen::Vector3d pointSum = Eigen::Vector3d::Zero();  // sum of voxel positions
  Eigen::Vector3d force = Eigen::Vector3d::Zero();     // sum f
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();    // sum a x f (about the origin)
  double squaredDistance = 0;                          // sum d^2
  // Gauss-Newton: g_i = (n, a x n) is minus the derivative of d by the segment's local
  // twist (velocity of the origin, angular velocity); hessian = sum g g^T,
  // gradient = sum d g.
  Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> gradient = Eigen::Matrix<double, 6, 1>::Zero();
};
using AllSegmentSums = std::array<SegmentSums, kSegmentCount>;

class Associator {
 public:
  void reserve(int voxel_count);
  // surface_inset: how far inside the surface the boundary voxel centres lie on
  // average (half a voxel); distances are measured to the surface moved in by it.
  void run(const BodyModel& model, const BodyData& data, const VoxelFrame& frame,
           float max_distance, float surface_inset, bool second_order, AllSegmentSums& sums);
  // Per voxel of the frame (its order), after run(): the segment it pulls (-1: none within
  // max_distance) and its signed distance to that segment's inset surface.
  const int* owner() const { return owner_.data(); }
  const float* distance() const { return best_.data(); }

 private:
  void accumulate(int segment, const SegmentShape& shape, float inset, int begin, int count,
                  bool second_order, SegmentSums& out);
  int capacity_ = 0;
  Eigen::ArrayXf best_;
  Eigen::ArrayXi owner_;
  Eigen::ArrayXf gx_, gy_, gz_;  // voxels grouped by owner, then segment-local
  Eigen::ArrayXf t0_, t1_, t2_, t3_, t4_, t5_, t6_, t7_, t8_, t9_;  // scratch
  std::array<Eigen::Matrix3f, kSegmentCount> rotation_;
  std::array<Eigen::Vector3f, kSegmentCount> origin_;
};

}  // namespace hulltrack::detail
