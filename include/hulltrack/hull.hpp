#pragma once
// The visual hull on a voxel grid (the paper's Section 2): a look-up table from every
// voxel centre to its pixel in each camera, built once per rig with the full camera
// model, and carving: a voxel is occupied when its pixel is foreground in every camera
// that sees it. This header holds the grid, the table and the CPU twin of the carving;
// the GPU path is in sensor.hpp and produces exactly the same list.
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "hulltrack/rig.hpp"

namespace hulltrack {

// Common voxel sizes (metres).
inline constexpr double kTwoInch = 0.0508;
inline constexpr double kOneInch = 0.0254;
inline constexpr double kHalfInch = 0.0127;

// An axis-aligned grid: voxel (x, y, z) has centre origin + (i + 0.5) * size and linear
// index x + nx * (y + ny * z).
struct VoxelGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // min corner of the box, world metres
  double voxel_size = kOneInch;
  int nx = 0, ny = 0, nz = 0;

  // The smallest grid of `voxel_size` voxels covering [min, max] (centred on the box).
  static VoxelGrid fromBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max,
                           double voxel_size);
  // The standard capture volume of DESIGN.md, [-1,1] x [-1,1] x [0,2] m.
  static VoxelGrid benchVolume(double voxel_size);
  std::size_t count() const { return std::size_t(nx) * ny * nz; }
  Eigen::Vector3d centre(std::size_t index) const;
  // The centre in single precision as the GPU compaction computes it: per axis
  // float(origin) + (float(i) + 0.5f) * float(voxel_size), each step rounded (no fused
  // multiply-add, the shader's `precise`), so that both twins list the same positions
  // bit for bit. Within a float's rounding of centre().
  Eigen::Vector3f centreFloat(std::size_t index) const;
};

// Compacted occupied voxels: grid indices in the LUT's candidate order (VoxelLut: blocks
// of voxels, each block's in increasing order) and their world centres.
struct VoxelList {
  std::vector<uint32_t> indices;
  std::vector<Eigen::Vector3f> positions;
  std::size_t size() const { return indices.size(); }
};

// For each candidate voxel and camera, the linear pixel index (v * width + u) of the
// voxel centre's projection, or kNotSeen when it falls outside that camera's image or
// behind it. Only voxels seen by at least `min_cameras` cameras are candidates (others
// are left out of the hull: too few views to carve them).
//
// Candidates come block by block: the grid is cut into blocks of kBlock voxels (x, y, z;
// 32 in all), blocks in grid order of the block grid, each block's candidates in
// increasing index. The GPU carving tests a block's voxels as one word of bits, first
// against each camera's silhouette dilated over the block's image, which rules out most
// of the volume without reading its pixels (see sensor/carve_gpu.hpp); a block of 4x4x2
// voxels covers a few pixels, where a run of 32 along a grid row covered thousands.
class VoxelLut {
 public:
  static constexpr uint32_t kNotSeen = 0xFFFFFFFFu;
  static constexpr int kBlock[3] = {4, 4, 2};

  // min_cameras <= 0 means "all cameras of the rig". Built in parallel. Throws
  // hulltrack::Error, before allocating, when checkMemory() refuses the grid.
  VoxelLut(const Rig& rig, const VoxelGrid& grid, int min_cameras = 0);

  // Upper bound of the host bytes a table of `voxels` and `cameras` takes while it is
  // built and laid out for the GPU (every voxel a candidate).
  static std::size_t hostBytes(std::size_t voxels, std::size_t cameras);
  // Throws hulltrack::Error naming the voxel size, the grid and the memory needed when
  // hostBytes() exceeds the memory the system has available now (Linux MemAvailable;
  // unchecked where that is unknown). On a software Vulkan device (lavapipe) the device's
  // buffers are host memory too, within this bound.
  static void checkMemory(const Rig& rig, const VoxelGrid& grid);

  const VoxelGrid& grid() const { return grid_; }
  std::size_t cameraCount() const { return camera_count_; }
  int minCameras() const { return min_cameras_; }
  // Grid indices of the candidates, block by block (above).
  const std::vector<uint32_t>& candidates() const { return candidates_; }
  // Where each block with candidates starts in candidates(), and candidates().size() last.
  const std::vector<uint32_t>& blockStarts() const { return block_starts_; }
  // pixels()[c * candidates().size() + k]: pixel of candidate k in camera c.
  const std::vector<uint32_t>& pixels() const { return pixels_; }
  const std::vector<cv::Size>& imageSizes() const { return sizes_; }

 private:
  VoxelGrid grid_;
  std::size_t camera_count_;
  int min_cameras_;
  std::vector<uint32_t> candidates_;
  std::vector<uint32_t> block_starts_;
  std::vector<uint32_t> pixels_;
  std::vector<cv::Size> sizes_;
};

// The CPU twin of the GPU carving: masks[c] is CV_8U of camera c's image size, non-zero =
// foreground, or empty: camera c has no frame, and sees no voxel (it carves none, as a
// voxel outside its image). Fills `out` in the LUT's candidate order.
void carveHull(const VoxelLut& lut, const std::vector<cv::Mat>& masks, VoxelList& out);

// Projection of the hull into a camera: each voxel's cube footprint (convex hull of its 8
// projected corners) filled into a CV_8U mask (255 inside), distortion included.
cv::Mat projectHull(const VoxelList& voxels, double voxel_size, const Camera& camera);
// The image of the carvable volume in a camera: the footprints of every candidate voxel
// of `lut` (drawn from the volume's surface voxels, which cover the same pixels).
// Silhouette pixels outside it can never be explained by any hull (they look at things
// outside the capture volume), so hull-vs-silhouette agreement is measured inside.
cv::Mat volumeFootprint(const VoxelLut& lut, const Camera& camera);
// The candidate voxels of `lut` with a face on the carvable volume's surface (a neighbour
// that is no candidate, or the grid's edge): their footprints cover the whole volume's
// image, since a ray into the volume enters through one. Centres only.
VoxelList volumeSurface(const VoxelLut& lut);
// Intersection over union of two masks (non-zero = set); 1 when both are empty.
double maskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace hulltrack
