#include "track/voxel_frame.hpp"

#include <algorithm>
#include <cmath>

namespace hulltrack::detail {

void VoxelFrame::reserve(int voxel_count) {
  const size_t n = size_t(std::max(voxel_count, 1));
  x_.resize(n);
  y_.resize(n);
  z_.resize(n);
  cell_.resize(n);
  keep_.resize(n);
  order_.resize(n);
  // A 2.4 m cube at one-inch voxels plus a margin; larger boxes grow it once.
  occupancy_.assign(size_t(100) * 100 * 100, 0);
  bucket_.reserve(1024);
}

int VoxelFrame::prepare(const std::vector<Eigen::Vector3f>& voxels, double voxel_size) {
  for (int i = 0; i < occupied_; ++i) occupancy_[cell_[i]] = 0;  // the last frame's
  occupied_ = 0;
  dims_.setZero();
  size_ = 0;
  const int n = int(voxels.size());
  if (n == 0 || !(voxel_size > 0)) return 0;
  if (size_t(n) > x_.size()) reserve(n);
  // Integer lattice coordinates relative to the first voxel (all share one grid), after a
  // check in floating point that the box fits the occupancy grid (and an int).
  const Eigen::Vector3f origin = voxels[0];
  const float inv = float(1.0 / voxel_size);
  auto lattice = [&](const Eigen::Vector3f& v) -> Eigen::Vector3i {
    return ((v - origin) * inv).array().round().cast<int>();
  };
  Eigen::Vector3f low = origin, high = origin;
  for (const Eigen::Vector3f& v : voxels) {
    low = low.cwiseMin(v);
    high = high.cwiseMax(v);
  }
  const Eigen::Array3d extent = ((high - low).cast<double>() / voxel_size).array() + 5;
  if (!(extent.maxCoeff() <= kMaxCellsPerAxis && extent.prod() <= double(kMaxCells))) return -1;
  // The lattice box is the float box's: subtracting, scaling by a positive factor and
  // rounding all keep the order of each coordinate.
  const Eigen::Vector3i lo = lattice(low), hi = lattice(high);
  // Two empty layers around the box so every neighbour lookup is in range.
  const Eigen::Vector3i dims = hi - lo + Eigen::Vector3i::Constant(5);
  const size_t cells = size_t(dims.x()) * dims.y() * dims.z();
  if (cells > occupancy_.size()) occupancy_.assign(cells, 0);
  const int sx = 1, sy = dims.x(), sz = dims.x() * dims.y();
  dims_ = dims;
  voxel_size_ = voxel_size;
  occupied_ = n;
  int first = 0;  // the voxel of the lowest cell
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3i c = lattice(voxels[i]) - lo + Eigen::Vector3i::Constant(2);
    cell_[i] = c.x() * sx + c.y() * sy + c.z() * sz;
    occupancy_[cell_[i]] = 1;
    if (cell_[i] < cell_[first]) first = i;
  }
  // Cell centres are measured from the lowest cell's voxel, not from the first in the
  // list, so that they too do not depend on the list's order.
  const Eigen::Vector3i first_cell(cell_[first] % sy, cell_[first] % sz / sy, cell_[first] / sz);
  origin_ = voxels[first] + float(voxel_size) * (-first_cell).cast<float>();
  int kept = 0;
  for (int i = 0; i < n; ++i) {
    const int c = cell_[i];
    // Open towards a face direction = the next two cells that way are empty, so that a
    // voxel beside a single missing interior voxel (a carving hole) does not count.
    auto open = [&](int step) { return !(occupancy_[c + step] | occupancy_[c + 2 * step]); };
    if (open(sx) || open(-sx) || open(sy) || open(-sy) || open(sz) || open(-sz)) keep_[kept++] = i;
  }
  // The kept voxels in grid order of their cells, whatever order they came in (the
  // tracker's sums, and so its result, then do not depend on the sensor's list order):
  // a counting sort by z layer, then each layer sorted by cell.
  const int layers = dims.z();
  bucket_.assign(size_t(layers) + 1, 0);
  for (int k = 0; k < kept; ++k) ++bucket_[cell_[keep_[k]] / sz + 1];
  for (int l = 0; l < layers; ++l) bucket_[l + 1] += bucket_[l];
  for (int k = 0; k < kept; ++k) {
    const int i = keep_[k];
    order_[bucket_[cell_[i] / sz]++] = i;
  }
  for (int l = 0, begin = 0; l < layers; begin = bucket_[l++]) {
    std::sort(order_.begin() + begin, order_.begin() + bucket_[l],
              [&](int a, int b) { return cell_[a] < cell_[b]; });
  }
  for (int slot = 0; slot < kept; ++slot) {
    const int i = order_[slot];
    x_[slot] = voxels[i].x();
    y_[slot] = voxels[i].y();
    z_[slot] = voxels[i].z();
  }
  size_ = kept;
  return kept;
}

bool VoxelFrame::nearestOccupied(const Eigen::Vector3d& p, int reach,
                                 Eigen::Vector3d* centre) const {
  if (dims_.x() == 0) return false;
  // p's cell, and the shells that can hold a cell of the grid: none nearer than the grid's
  // box, none beyond its farthest corner (a point far off a small grid, or a tiny voxel's
  // reach of thousands of cells, then costs no more than the grid).
  const Eigen::Array3f cell = (p.cast<float>() - origin_).array() / float(voxel_size_);
  const Eigen::Array3f top = (dims_.array() - 1).cast<float>();
  if (!((cell >= -0.5f - reach).all() && (cell <= top + 0.5f + reach).all())) return false;
  const Eigen::Vector3i c = cell.round().cast<int>();
  const int inside = (-c.array()).max(c.array() - (dims_.array() - 1)).max(0).maxCoeff();
  const int farthest = c.array().max(dims_.array() - 1 - c.array()).maxCoeff();
  double best = 1e30;  // squared distance
  auto visit = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= dims_.x() || y >= dims_.y() || z >= dims_.z()) return;
    if (!occupancy_[size_t(x) + size_t(dims_.x()) * (y + size_t(dims_.y()) * z)]) return;
    const Eigen::Vector3d q = origin_.cast<double>() + voxel_size_ * Eigen::Vector3d(x, y, z);
    const double d = (q - p).squaredNorm();
    if (d < best) {
      best = d;
      *centre = q;
    }
  };
  // Shells of cells at Chebyshev distance r from p's cell, nearest first. p lies within
  // half a cell of its cell's centre, so every cell of shell r + 1 and beyond is at least
  // (r + 0.5) cells away: once the best is that near, the search is over.
  for (int r = inside; r <= std::min(reach, farthest); ++r) {
    for (int dz = -r; dz <= r; ++dz)
      for (int dy = -r; dy <= r; ++dy) {
        const bool face = std::abs(dz) == r || std::abs(dy) == r;
        for (int dx = -r; dx <= r; dx += face ? 1 : 2 * std::max(r, 1))
          visit(c.x() + dx, c.y() + dy, c.z() + dz);
      }
    const double bound = (r + 0.5) * voxel_size_;
    if (best <= bound * bound) break;
  }
  return best < 1e30;
}

void VoxelFrame::zRange(float z_lo, float z_hi, int* begin, int* end) const {
  const float* first = z_.data();
  const float* last = z_.data() + size_;
  *begin = int(std::lower_bound(first, last, z_lo) - first);
  *end = int(std::upper_bound(first, last, z_hi) - first);
}

}  // namespace hulltrack::detail
