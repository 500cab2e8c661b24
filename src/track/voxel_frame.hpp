#pragma once
// Per-frame preparation of the voxel list for the tracker: keep the boundary voxels of
// the grid (those open to the outside along a face direction) and lay them out by height.
//
// Why only the boundary: the paper pulls the nearest surface point of the model towards
// each voxel. For voxels inside a segment these pulls cancel the restoring force: for a
// disc of radius r filled with points, the second derivative of sum (|p - c| - r)^2 in
// the centre c integrates to pi * int_0^r (2 rho - r) d rho = 0, so a limb's cross
// section would feel no pull back to the data. Boundary voxels sit on the visual hull's
// surface, where nearest-surface springs are well posed (as in ICP).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace hulltrack::detail {

class VoxelFrame {
 public:
  // The largest box of cells the occupancy grid takes: 4096 cells a side (52 m at half-inch
  // voxels) and 2^27 cells in all (128 MiB).
  static constexpr int kMaxCellsPerAxis = 4096;
  static constexpr long kMaxCells = 1L << 27;

  void reserve(int voxel_count);
  // Returns the number of boundary voxels kept, or -1 when the voxels spread over a larger
  // box than the grid takes (the frame is then empty). The voxels must be finite.
  int prepare(const std::vector<Eigen::Vector3f>& voxels, double voxel_size);
  int size() const { return size_; }
  // Structure of arrays, sorted by z (ascending). Only the first size() entries count.
  const float* x() const { return x_.data(); }
  const float* y() const { return y_.data(); }
  const float* z() const { return z_.data(); }
  // Index range [begin, end) of voxels with z in [z_lo, z_hi].
  void zRange(float z_lo, float z_hi, int* begin, int* end) const;
  // Occupancy of the whole frame (every voxel, not only the boundary): the centre of an
  // occupied cell nearest to `p` among the cells at most `reach` cells away along each
  // axis from p's cell; false when there is none.
  bool nearestOccupied(const Eigen::Vector3d& p, int reach, Eigen::Vector3d* centre) const;
  double voxelSize() const { return voxel_size_; }

 private:
  int size_ = 0;
  std::vector<float> x_, y_, z_;
  std::vector<int> cell_;    // per input voxel: its linear grid cell
  std::vector<int> keep_;    // boundary voxel indices (into the input)
  std::vector<int> order_;   // the kept voxels in cell order (indices into the input)
  std::vector<int> bucket_;  // counting sort by z layer
  // Dense grid over the voxels' box plus two empty layers, 1 = occupied; this frame's
  // cells are cleared at the next prepare().
  std::vector<std::uint8_t> occupancy_;
  int occupied_ = 0;                                  // entries of cell_ set in occupancy_
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();  // world centre of cell (0, 0, 0)
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  double voxel_size_ = 0;
};

}  // namespace hulltrack::detail
