// Ground-truth voxelisation of a posed body: the cells whose centre is inside a segment.
#include <cmath>
#include <vector>

#include "hulltrack/body.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {

std::vector<Eigen::Vector3f> voxelizeBody(const BodyModel& model, const Pose& pose,
                                          double voxel_size, const Eigen::Vector3d& grid_offset) {
  if (!(voxel_size > 0)) throw Error("voxelizeBody: voxel size must be positive");
  BodyData data;
  forwardKinematics(model, pose, data);
  // Bounding box of every segment, then one dense occupancy grid over it.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (int s = 0; s < kSegmentCount; ++s) {
    const SegmentShape& shape = model.segment(s).shape;
    const Eigen::Vector3d c = toWorld(data, s, shape.coreCentre);
    const Eigen::Vector3d half = data.rotation[s].cwiseAbs() * shape.coreHalfExtent +
                                 Eigen::Vector3d::Constant(shape.radius);
    lo = lo.cwiseMin(c - half);
    hi = hi.cwiseMax(c + half);
  }
  const Eigen::Vector3d first = ((lo - grid_offset) / voxel_size).array().floor();
  const Eigen::Vector3d last = ((hi - grid_offset) / voxel_size).array().ceil();
  const Eigen::Vector3i size = (last - first).cast<int>() + Eigen::Vector3i::Ones();
  std::vector<Eigen::Vector3f> voxels;
  for (int k = 0; k < size.z(); ++k)
    for (int j = 0; j < size.y(); ++j)
      for (int i = 0; i < size.x(); ++i) {
        const Eigen::Vector3d p = grid_offset + voxel_size * (first + Eigen::Vector3d(i, j, k));
        for (int s = 0; s < kSegmentCount; ++s) {
          const Eigen::Vector3d local = data.rotation[s].transpose() * (p - data.origin[s]);
          if (signedDistance(model.segment(s).shape, local) <= 0) {
            voxels.push_back(p.cast<float>());
            break;
          }
        }
      }
  return voxels;
}

}  // namespace hulltrack
