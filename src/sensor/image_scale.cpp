#include "hulltrack/image_scale.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "hulltrack/error.hpp"
#include "sensor/reduce_blocks.hpp"

namespace hulltrack {

bool isImageScale(int scale) {
  return std::find(std::begin(kImageScales), std::end(kImageScales), scale) !=
         std::end(kImageScales);
}

Camera scaleCamera(const Camera& camera, int scale) {
  if (!isImageScale(scale))
    throw Error("image scale " + std::to_string(scale) + " is not 1, 2 or 4");
  if (camera.width < scale || camera.height < scale)
    throw Error("camera '" + camera.name + "': image smaller than the image scale");
  Camera c = camera;
  c.width = camera.width / scale;
  c.height = camera.height / scale;
  c.fx = camera.fx / scale;
  c.fy = camera.fy / scale;
  c.cx = (camera.cx + 0.5) / scale - 0.5;
  c.cy = (camera.cy + 0.5) / scale - 0.5;
  return c;
}

Rig scaleRig(const Rig& rig, int scale) {
  Rig out = rig;
  for (Camera& c : out.cameras) c = scaleCamera(c, scale);
  return out;
}

void reduceImage(const cv::Mat& image, int scale, cv::Mat& out) {
  if (scale == 1) {
    out = image;
    return;
  }
  if (!isImageScale(scale))
    throw Error("image scale " + std::to_string(scale) + " is not 1, 2 or 4");
  const cv::Size size(image.cols / scale, image.rows / scale);
  if (scale == 2 && image.type() == CV_8UC3) {
    // The sensor's case, by the loop its upload uses (cv::resize's pixels).
    out.create(size, CV_8UC3);  // in place when `out` has the size already (an ROI)
    const std::size_t row_bytes = std::size_t(image.cols) * 3;
    for (int y = 0; y < size.height; ++y)
      detail::reduceBgrBlocks2(image.ptr<uint8_t>(2 * y), image.ptr<uint8_t>(2 * y + 1), row_bytes,
                               size.width, out.ptr<uint8_t>(y));
    return;
  }
  const cv::Mat whole_blocks = image(cv::Rect(0, 0, size.width * scale, size.height * scale));
  cv::resize(whole_blocks, out, size, 0, 0, cv::INTER_AREA);
}

double minVoxelFootprint(const Rig& rig, const VoxelGrid& grid) {
  // Per camera the largest depth of a voxel centre in its image; z slices in parallel.
  std::vector<double> deepest(rig.size(), 0.0);
  std::mutex merge;
  cv::parallel_for_(cv::Range(0, grid.nz), [&](const cv::Range& r) {
    std::vector<double> local(rig.size(), 0.0);
    for (int z = r.start; z < r.end; ++z)
      for (std::size_t i = std::size_t(z) * grid.nx * grid.ny;
           i < std::size_t(z + 1) * grid.nx * grid.ny; ++i) {
        const Eigen::Vector3d p = grid.centre(i);
        for (std::size_t c = 0; c < rig.size(); ++c) {
          const Camera& cam = rig.cameras[c];
          const double depth = cam.toCamera(p).z();
          if (depth <= local[c]) continue;  // projecting it could not raise the maximum
          if (const auto uv = cam.project(p); uv && cam.inImage(*uv)) local[c] = depth;
        }
      }
    std::lock_guard lock(merge);
    for (std::size_t c = 0; c < rig.size(); ++c) deepest[c] = std::max(deepest[c], local[c]);
  });
  double smallest = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < rig.size(); ++c) {
    if (deepest[c] <= 0) continue;  // sees no voxel: carves nothing
    const Camera& cam = rig.cameras[c];
    smallest = std::min(smallest, grid.voxel_size * std::min(cam.fx, cam.fy) / deepest[c]);
  }
  if (!std::isfinite(smallest)) throw Error("no camera of the rig sees a voxel of the grid");
  return smallest;
}

int chooseImageScale(const Rig& rig, const VoxelGrid& grid, double min_footprint_px,
                     double max_pitch) {
  const double footprint = minVoxelFootprint(rig, grid);
  const double pitch = grid.voxel_size / footprint;  // metres per full-resolution pixel
  int chosen = 1;
  for (const int s : kImageScales)
    if (footprint / s >= min_footprint_px && pitch * s <= max_pitch) chosen = std::max(chosen, s);
  return chosen;
}

CleanupOptions scaleCleanup(const CleanupOptions& options, int scale) {
  auto area = [&](int a) {
    return a == 0 ? 0 : std::max(1, int(std::lround(double(a) / (scale * scale))));
  };
  CleanupOptions out = options;
  out.min_blob_area = area(options.min_blob_area);
  out.max_hole_area = area(options.max_hole_area);
  return out;
}

}  // namespace hulltrack
