#include "track/containment.hpp"

#include <algorithm>
#include <cmath>

namespace hulltrack::detail {

void addContainment(const BodyModel& model, const BodyData& data, const VoxelFrame& frame,
                    double weight, PosePullTerm& out) {
  const double vs = frame.voxelSize();
  if (!(vs > 0) || !(weight > 0)) return;
  const double tolerance = 0.5 * std::sqrt(3.0) * vs;
  // The search for the nearest voxel stops 15 cm out: farther, the hull has lost that
  // part (a camera's silhouette), and no pull is better than one across the body.
  const int reach = std::max(2, int(std::ceil(0.15 / vs)));
  for (int s = 0; s < kSegmentCount; ++s) {
    if (!isArmSegment(s)) continue;
    const SegmentShape& shape = model.segment(s).shape;
    const double half = shape.coreHalfExtent.z();
    // Points about a voxel apart along the core, both ends included.
    const int points = std::max(2, int(std::ceil(2 * half / vs)) + 1);
    for (int i = 0; i < points; ++i) {
      const Eigen::Vector3d local =
          shape.coreCentre + Eigen::Vector3d(0, 0, half * (2.0 * i / (points - 1) - 1));
      const Eigen::Vector3d p = toWorld(data, s, local);
      Eigen::Vector3d nearest;
      if (!frame.nearestOccupied(p, reach, &nearest)) continue;
      const Eigen::Vector3d to_voxel = nearest - p;
      const double distance = to_voxel.norm();
      const double excess = distance - tolerance;
      if (!(excess > 0)) continue;
      out.add(model, data, s, p, to_voxel / distance, excess, weight);
    }
  }
}

}  // namespace hulltrack::detail
