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
      const Eigen::Vector3d c = p.cast<double>() + Eigen::Vector3d(k & 1 ? h : -h, k & 2 ? h : -h,
                                                                   k & 4 ? h : -h);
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

cv::Mat volumeFootprint(const VoxelLut& lut, const Camera& camera) {
  VoxelList all;
  all.positions.reserve(lut.candidates().size());
  for (uint32_t index : lut.candidates())
    all.positions.push_back(lut.grid().centre(index).cast<float>());
  return projectHull(all, lut.grid().voxel_size, camera);
}

double maskIoU(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size() && a.type() == CV_8U && b.type() == CV_8U);
  const int inter = cv::countNonZero(a & b);
  const int uni = cv::countNonZero(a | b);
  return uni == 0 ? 1.0 : double(inter) / uni;
}

}  // namespace hulltrack
