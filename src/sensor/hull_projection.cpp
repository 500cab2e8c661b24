#include <opencv2/imgproc.hpp>

#include "hulltrack/hull.hpp"

namespace hulltrack {

cv::Mat projectHull(const VoxelList& voxels, double voxel_size, const Camera& camera) {
  cv::Mat mask(camera.height, camera.width, CV_8U, cv::Scalar(0));
  const double h = 0.5 * voxel_size;
  std::vector<cv::Point> corners, hull;
  for (const Eigen::Vector3f& p : voxels.positions) {
    corners.clear();
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d c =
          p.cast<double>() + Eigen::Vector3d(k & 1 ? h : -h, k & 2 ? h : -h, k & 4 ? h : -h);
      const auto uv = camera.project(c);
      if (!uv) break;
      corners.emplace_back(int(std::lround(uv->x())), int(std::lround(uv->y())));
    }
    if (corners.size() != 8) continue;
    cv::convexHull(corners, hull);
    cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  }
  return mask;
}

VoxelList volumeSurface(const VoxelLut& lut) {
  // A ray that meets the carvable volume enters it through a voxel with a face on the
  // volume's surface (a neighbour that is no candidate, or the grid's edge), so the
  // footprints of those surface voxels cover the image of the whole volume. They are a
  // few per cent of the candidates at half-inch, where projecting all of them (8 corners
  // each, per camera) took most of a 26 s start.
  const VoxelGrid& g = lut.grid();
  std::vector<uint8_t> member(g.count(), 0);
  for (uint32_t index : lut.candidates()) member[index] = 1;
  const long nx = g.nx, ny = g.ny, nz = g.nz;
  auto candidate = [&](long x, long y, long z) {
    return x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz &&
           member[std::size_t((z * ny + y) * nx + x)];
  };
  VoxelList surface;
  for (uint32_t index : lut.candidates()) {
    const long x = long(index % nx), y = long((index / nx) % ny), z = long(index / (nx * ny));
    if (candidate(x - 1, y, z) && candidate(x + 1, y, z) && candidate(x, y - 1, z) &&
        candidate(x, y + 1, z) && candidate(x, y, z - 1) && candidate(x, y, z + 1))
      continue;
    surface.positions.push_back(g.centre(index).cast<float>());
  }
  return surface;
}

cv::Mat volumeFootprint(const VoxelLut& lut, const Camera& camera) {
  return projectHull(volumeSurface(lut), lut.grid().voxel_size, camera);
}

double maskIoU(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size() && a.type() == CV_8U && b.type() == CV_8U);
  const int inter = cv::countNonZero(a & b);
  const int uni = cv::countNonZero(a | b);
  return uni == 0 ? 1.0 : double(inter) / uni;
}

}  // namespace hulltrack
