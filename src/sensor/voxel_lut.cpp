#include <algorithm>
#include <cstdio>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <string>

#include "hulltrack/error.hpp"
#include "hulltrack/hull.hpp"

namespace hulltrack {
namespace {

// Bytes of memory the system can give now (Linux's MemAvailable), or 0 when unknown.
std::size_t availableHostBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::size_t kib = 0;
  std::string unit;
  while (in >> key >> kib >> unit)
    if (key == "MemAvailable:") return kib * 1024;
  return 0;
}

std::string gigabytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f GB", bytes / 1e9);
  return text;
}

}  // namespace

std::size_t VoxelLut::hostBytes(std::size_t voxels, std::size_t cameras) {
  // Pass 1's table of every voxel in every camera, the candidates and their pixels (at
  // most every voxel), and the GPU's slot layout of the same (CarveSlots: a copy of both).
  return voxels * (4 * cameras + 4 + 4 * cameras + 4 * cameras + 4);
}

void VoxelLut::checkMemory(const Rig& rig, const VoxelGrid& grid) {
  const std::size_t need = hostBytes(grid.count(), rig.size());
  const std::size_t have = availableHostBytes();
  if (have > 0 && need > have)
    throw Error("voxel size " + std::to_string(grid.voxel_size) + " m: the capture volume's " +
                std::to_string(grid.nx) + "x" + std::to_string(grid.ny) + "x" +
                std::to_string(grid.nz) + " voxels seen by " + std::to_string(rig.size()) +
                " cameras need up to " + gigabytes(double(need)) +
                " of memory for the voxel table, and " + gigabytes(double(have)) +
                " are available: choose a larger voxel size or a smaller volume");
}

VoxelGrid VoxelGrid::fromBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max,
                             double voxel_size) {
  if (!(voxel_size > 0) || !std::isfinite(voxel_size))
    throw Error("voxel size must be a positive number of metres");
  if (!min.allFinite() || !max.allFinite() || ((max - min).array() <= 0).any())
    throw Error("capture volume: max must exceed min on every axis");
  VoxelGrid g;
  g.voxel_size = voxel_size;
  const Eigen::Vector3d extent = max - min;
  const Eigen::Vector3i n = (extent / voxel_size).array().ceil().cast<int>();
  if (double(n.x()) * n.y() * n.z() > 2.0e9)
    throw Error("capture volume of " + std::to_string(n.x()) + "x" + std::to_string(n.y()) + "x" +
                std::to_string(n.z()) + " voxels is too large");
  g.nx = n.x();
  g.ny = n.y();
  g.nz = n.z();
  // Centre the grid on the box so that the overhang is split evenly.
  g.origin = min - 0.5 * (n.cast<double>() * voxel_size - extent);
  return g;
}

VoxelGrid VoxelGrid::benchVolume(double voxel_size) {
  return fromBox({-1, -1, 0}, {1, 1, 2}, voxel_size);
}

Eigen::Vector3d VoxelGrid::centre(std::size_t index) const {
  const std::size_t x = index % nx, y = (index / nx) % ny, z = index / (std::size_t(nx) * ny);
  return origin +
         (Eigen::Vector3d(double(x), double(y), double(z)) + Eigen::Vector3d::Constant(0.5)) *
             voxel_size;
}

Eigen::Vector3f VoxelGrid::centreFloat(std::size_t index) const {
  const std::size_t x = index % nx, y = (index / nx) % ny, z = index / (std::size_t(nx) * ny);
  const float size = float(voxel_size);
  auto axis = [&](double o, std::size_t i) {
    const float offset = float(i) + 0.5f;
    const float step = offset * size;
    return float(o) + step;
  };
  return {axis(origin.x(), x), axis(origin.y(), y), axis(origin.z(), z)};
}

VoxelLut::VoxelLut(const Rig& rig, const VoxelGrid& grid, int min_cameras)
    : grid_(grid), camera_count_(rig.size()) {
  rig.validate();
  if (grid.count() == 0) throw Error("voxel grid is empty");
  if (min_cameras > int(rig.size()))
    throw Error("min_cameras = " + std::to_string(min_cameras) + " exceeds the rig's " +
                std::to_string(rig.size()) + " cameras");
  min_cameras_ = min_cameras <= 0 ? int(rig.size()) : min_cameras;
  checkMemory(rig, grid);  // before anything is allocated
  for (const Camera& c : rig.cameras) sizes_.emplace_back(c.width, c.height);

  // Pass 1, in parallel over z slices: every voxel's pixel in every camera.
  const std::size_t n = grid.count();
  std::vector<uint32_t> all(n * camera_count_);
  cv::parallel_for_(cv::Range(0, grid.nz), [&](const cv::Range& r) {
    for (int z = r.start; z < r.end; ++z)
      for (std::size_t i = std::size_t(z) * grid.nx * grid.ny;
           i < std::size_t(z + 1) * grid.nx * grid.ny; ++i) {
        const Eigen::Vector3d p = grid.centre(i);
        for (std::size_t c = 0; c < camera_count_; ++c) {
          const Camera& cam = rig.cameras[c];
          uint32_t pixel = kNotSeen;
          if (const auto uv = cam.project(p); uv && cam.inImage(*uv))
            pixel = uint32_t(std::lround(uv->y())) * uint32_t(cam.width) +
                    uint32_t(std::lround(uv->x()));
          all[i * camera_count_ + c] = pixel;
        }
      }
  });
  // Pass 2: keep the candidates, block by block, camera-major so that carving reads each
  // camera's entries contiguously.
  auto candidate = [&](std::size_t i) {
    int seen = 0;
    for (std::size_t c = 0; c < camera_count_; ++c) seen += all[i * camera_count_ + c] != kNotSeen;
    return seen >= min_cameras_;
  };
  const int bx = kBlock[0], by = kBlock[1], bz = kBlock[2];
  for (int z0 = 0; z0 < grid.nz; z0 += bz)
    for (int y0 = 0; y0 < grid.ny; y0 += by)
      for (int x0 = 0; x0 < grid.nx; x0 += bx) {
        const std::size_t start = candidates_.size();
        for (int z = z0; z < std::min(z0 + bz, grid.nz); ++z)
          for (int y = y0; y < std::min(y0 + by, grid.ny); ++y)
            for (int x = x0; x < std::min(x0 + bx, grid.nx); ++x) {
              const std::size_t i =
                  std::size_t(x) + std::size_t(grid.nx) * (y + std::size_t(grid.ny) * z);
              if (candidate(i)) candidates_.push_back(uint32_t(i));
            }
        if (candidates_.size() > start) block_starts_.push_back(uint32_t(start));
      }
  block_starts_.push_back(uint32_t(candidates_.size()));
  const std::size_t k = candidates_.size();
  if (k == 0)
    throw Error("no voxel of the capture volume is seen by " + std::to_string(min_cameras_) +
                " cameras: check the rig and volume");
  pixels_.resize(k * camera_count_);
  for (std::size_t j = 0; j < k; ++j)
    for (std::size_t c = 0; c < camera_count_; ++c)
      pixels_[c * k + j] = all[std::size_t(candidates_[j]) * camera_count_ + c];
}

void carveHull(const VoxelLut& lut, const std::vector<cv::Mat>& masks, VoxelList& out) {
  if (masks.size() != lut.cameraCount())
    throw Error("carveHull: " + std::to_string(masks.size()) + " masks for " +
                std::to_string(lut.cameraCount()) + " cameras");
  for (std::size_t c = 0; c < masks.size(); ++c)
    if (!masks[c].empty() && (masks[c].type() != CV_8UC1 ||
                              masks[c].size() != lut.imageSizes()[c] || !masks[c].isContinuous()))
      throw Error("carveHull: mask of camera " + std::to_string(c) +
                  " is not a continuous 8-bit image of the camera's size");
  out.indices.clear();
  out.positions.clear();
  const std::size_t k = lut.candidates().size();
  // The cameras that carve (a camera without a mask sees no voxel): each one's LUT column
  // and mask pixels.
  struct View {
    const uint32_t* pixels;
    const uint8_t* mask;
  };
  std::vector<View> views;
  views.reserve(masks.size());
  for (std::size_t c = 0; c < masks.size(); ++c)
    if (!masks[c].empty()) views.push_back({lut.pixels().data() + c * k, masks[c].data});
  for (std::size_t j = 0; j < k; ++j) {
    bool occupied = true;
    for (const View& view : views) {
      const uint32_t p = view.pixels[j];
      if (p != VoxelLut::kNotSeen && view.mask[p] == 0) {
        occupied = false;
        break;
      }
    }
    if (!occupied) continue;
    const uint32_t index = lut.candidates()[j];
    out.indices.push_back(index);
    out.positions.push_back(lut.grid().centreFloat(index));
  }
}

}  // namespace hulltrack
