#include "sensor/selection.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace hulltrack::detail {
namespace {

// The first and last non-zero byte of [from, to) of `row`, 8 bytes at a time where it
// can (most of a mask row is background); first = to when there is none.
std::pair<int, int> nonZeroExtent(const uint8_t* row, int from, int to) {
  auto zeroWord = [&](int x) {
    uint64_t w;
    std::memcpy(&w, row + x, 8);
    return w == 0;
  };
  int first = from;
  while (first + 8 <= to && zeroWord(first)) first += 8;
  while (first < to && !row[first]) ++first;
  if (first == to) return {to, to};
  int last = to;
  while (last - 8 > first && zeroWord(last - 8)) last -= 8;
  while (!row[last - 1]) --last;
  return {first, last - 1};
}

// Each row's extent widened over the rows within `r` of it: the least first and the
// greatest last among them (an empty extent is {INT_MAX, -1}). Van Herk / Gil-Werman:
// running extremes within blocks of 2r + 1 rows, forwards and backwards, so that each
// window is one block's tail and the next block's head, whatever r is.
void widenOverRows(const std::vector<std::pair<int, int>>& extent, int r, FollowScratch& s,
                   std::vector<std::pair<int, int>>& out) {
  const int n = int(extent.size()), w = 2 * r + 1;
  const int padded = (n + 2 * r + w - 1) / w * w;  // r empty rows each side, whole blocks
  const std::pair<int, int> none{std::numeric_limits<int>::max(), -1};
  auto join = [](std::pair<int, int> a, std::pair<int, int> b) {
    return std::pair<int, int>{std::min(a.first, b.first), std::max(a.second, b.second)};
  };
  std::vector<std::pair<int, int>>&head = s.head, &tail = s.tail;
  head.assign(std::size_t(padded), none);
  tail.assign(std::size_t(padded), none);
  for (int i = 0; i < padded; ++i) {
    const int y = i - r;
    const std::pair<int, int> e = y >= 0 && y < n ? extent[std::size_t(y)] : none;
    head[std::size_t(i)] = i % w == 0 ? e : join(head[std::size_t(i - 1)], e);
  }
  for (int i = padded - 1; i >= 0; --i) {
    const int y = i - r;
    const std::pair<int, int> e = y >= 0 && y < n ? extent[std::size_t(y)] : none;
    tail[std::size_t(i)] = i % w == w - 1 ? e : join(tail[std::size_t(i + 1)], e);
  }
  // Row y's window is padded rows [y, y + 2r].
  out.resize(std::size_t(n));
  for (int y = 0; y < n; ++y)
    out[std::size_t(y)] = join(tail[std::size_t(y)], head[std::size_t(y + 2 * r)]);
}

}  // namespace

std::vector<RowSpan> regionRowSpans(const cv::Mat& region, cv::Size reduced) {
  std::vector<RowSpan> spans;
  for (int y = 0; y < reduced.height; ++y) {
    if (region.empty()) {
      spans.push_back({y, 0, reduced.width});
      continue;
    }
    const uint8_t* row = region.ptr<uint8_t>(y);
    int x0 = 0, x1 = reduced.width;
    while (x0 < x1 && !row[x0]) ++x0;
    while (x1 > x0 && !row[x1 - 1]) --x1;
    if (x0 < x1) spans.push_back({y, x0, x1});
  }
  return spans;
}

std::vector<GroupRun> groupRuns(const cv::Mat& region, cv::Size size) {
  const std::size_t area = std::size_t(size.area()), groups = (area + 3) / 4;
  if (region.empty()) return {{0, groups}};
  std::vector<GroupRun> runs;
  for (std::size_t g = 0; g < groups; ++g) {
    bool any = false;
    for (std::size_t p = 4 * g; p < std::min(4 * g + 4, area); ++p) any = any || region.data[p];
    if (!any) continue;
    if (!runs.empty() && runs.back().end == g)
      ++runs.back().end;
    else
      runs.push_back({g, g + 1});
  }
  return runs;
}

void runSpans(const std::vector<GroupRun>& runs, int width, std::size_t area,
              std::vector<RowSpan>& spans) {
  spans.clear();
  for (const GroupRun& run : runs) {
    const std::size_t p0 = 4 * run.first, p1 = std::min(4 * run.end, area);
    for (std::size_t p = p0; p < p1;) {
      const int y = int(p / std::size_t(width));
      const std::size_t row_end = std::min(p1, std::size_t(y + 1) * std::size_t(width));
      spans.push_back({y, int(p % std::size_t(width)), int(row_end - std::size_t(y) * width)});
      p = row_end;
    }
  }
}

// A point at depth z and normalised image (x, y) / z moving by d moves its normalised
// image by (d_x - (x / z) d_z, d_y - (y / z) d_z) / (z + d_z), whose length is at most
// |d| sqrt(1 + t^2) / (z - |d|), t^2 the largest (x^2 + y^2) / z^2 in the image (the
// largest singular value of [1 0 -x/z; 0 1 -y/z] is sqrt(1 + (x^2 + y^2) / z^2)); the
// distortion stretches that by at most its largest singular value, sampled over the
// image (with 5 % to spare between samples).
ImageMotionBound imageMotionBound(const Camera& camera) {
  double t2 = 0, stretch = 0;
  constexpr int kSamples = 9;
  constexpr double h = 1e-5;  // normalised units, for the distortion's Jacobian
  for (int i = 0; i < kSamples; ++i)
    for (int j = 0; j < kSamples; ++j) {
      const double u = (camera.width - 1) * double(i) / (kSamples - 1);
      const double v = (camera.height - 1) * double(j) / (kSamples - 1);
      const Eigen::Vector2d n =
          camera.undistort({(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy});
      t2 = std::max(t2, n.squaredNorm());
      Eigen::Matrix2d jac;
      jac.col(0) =
          (camera.distort(n + Eigen::Vector2d(h, 0)) - camera.distort(n - Eigen::Vector2d(h, 0))) /
          (2 * h);
      jac.col(1) =
          (camera.distort(n + Eigen::Vector2d(0, h)) - camera.distort(n - Eigen::Vector2d(0, h))) /
          (2 * h);
      jac.row(0) *= camera.fx;
      jac.row(1) *= camera.fy;
      // The largest singular value of a 2 x 2 matrix, from the eigenvalues of J^T J.
      const Eigen::Matrix2d g = jac.transpose() * jac;
      const double mean = 0.5 * g.trace(),
                   gap = std::sqrt(std::max(0.0, mean * mean - g.determinant()));
      stretch = std::max(stretch, std::sqrt(mean + gap));
    }
  return {1.05 * stretch * std::sqrt(1 + t2), std::max(camera.width, camera.height)};
}

int followRadius(const ImageMotionBound& bound, double depth, double margin) {
  if (!(depth > 2 * margin)) return -1;
  const double r = bound.pixels_per_unit * margin / (depth - margin);
  if (!(r < bound.image_extent)) return -1;
  return int(std::ceil(r)) + 1;  // + 1: a pixel is where the point's image rounds to
}

double nearestDepth(const Camera& camera, const VoxelGrid& grid) {
  const Eigen::Vector3d size(grid.nx * grid.voxel_size, grid.ny * grid.voxel_size,
                             grid.nz * grid.voxel_size);
  double z_min = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner =
        grid.origin +
        Eigen::Vector3d(k & 1 ? size.x() : 0, k & 2 ? size.y() : 0, k & 4 ? size.z() : 0);
    z_min = std::min(z_min, camera.toCamera(corner).z());
  }
  return z_min;
}

double nearestDepth(const Camera& camera, const VoxelList& voxels, double voxel_size) {
  // Depth is R.row(2) p + t_z: over a cube of side s about c, at least the centre's
  // depth less s / 2 times the row's 1-norm (R's rows are unit vectors: at most
  // sqrt(3) s / 2).
  const Eigen::RowVector3d row = camera.R.row(2);
  double z_min = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3f& p : voxels.positions)
    z_min = std::min(z_min, row.dot(p.cast<double>()));
  return z_min + camera.t.z() - 0.5 * voxel_size * row.lpNorm<1>();
}

int followRadius(const Camera& camera, const VoxelGrid& grid, double margin) {
  return followRadius(imageMotionBound(camera), nearestDepth(camera, grid), margin);
}

bool followSilhouette(const cv::Mat& mask, const std::vector<RowSpan>& region_spans,
                      const std::vector<GroupRun>& region_runs, int radius, FollowScratch& scratch,
                      std::vector<GroupRun>& runs) {
  runs.clear();
  const int width = mask.cols, height = mask.rows;
  // Each row's foreground extent (first > last: none); nothing outside the region is
  // ever foreground, so the region's spans are all there is to look at.
  std::vector<std::pair<int, int>>& extent = scratch.extent;
  extent.assign(std::size_t(height), {std::numeric_limits<int>::max(), -1});
  bool any = false;
  for (const RowSpan& span : region_spans) {
    const auto e = nonZeroExtent(mask.ptr<uint8_t>(span.y), span.x0, span.x1);
    if (e.first == span.x1) continue;
    extent[std::size_t(span.y)] = e;
    any = true;
  }
  if (!any) return false;
  std::vector<std::pair<int, int>>& window = scratch.window;
  widenOverRows(extent, radius, scratch, window);
  std::size_t k = 0;  // the first region run that may meet this row's groups
  for (int y = 0; y < height; ++y) {
    const auto [a, b] = window[std::size_t(y)];
    if (a > b) continue;
    const std::size_t row = std::size_t(y) * std::size_t(width);
    const std::size_t g0 = (row + std::size_t(std::max(0, a - radius))) / 4;
    const std::size_t g1 = (row + std::size_t(std::min(width - 1, b + radius)) + 1 + 3) / 4;
    while (k < region_runs.size() && region_runs[k].end <= g0) ++k;
    for (std::size_t j = k; j < region_runs.size() && region_runs[j].first < g1; ++j) {
      const GroupRun run{std::max(region_runs[j].first, g0), std::min(region_runs[j].end, g1)};
      if (!runs.empty() && runs.back().end >= run.first)
        runs.back().end = std::max(runs.back().end, run.end);
      else
        runs.push_back(run);
    }
  }
  return true;
}

}  // namespace hulltrack::detail
