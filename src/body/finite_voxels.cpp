#include <algorithm>
#include <iterator>

#include "hulltrack/body.hpp"

namespace hulltrack {

const std::vector<Eigen::Vector3f>& finiteVoxels(const std::vector<Eigen::Vector3f>& voxels,
                                                 std::vector<Eigen::Vector3f>& scratch) {
  auto finite = [](const Eigen::Vector3f& v) { return v.allFinite(); };
  if (std::all_of(voxels.begin(), voxels.end(), finite)) return voxels;
  scratch.clear();
  std::copy_if(voxels.begin(), voxels.end(), std::back_inserter(scratch), finite);
  return scratch;
}

}  // namespace hulltrack
