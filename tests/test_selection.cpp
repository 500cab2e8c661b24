// The sensor's choice of pixels (sensor/selection.hpp): the region's groups of 4 pixels,
// and the window that follows the last frame's silhouettes.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hulltrack/image_scale.hpp"
#include "hulltrack/rig.hpp"
#include "hulltrack/sensor.hpp"
#include "sensor/selection.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

using detail::GroupRun;

// The pixels of `runs` as a mask of `size` (whole groups).
cv::Mat runMask(const std::vector<GroupRun>& runs, cv::Size size) {
  cv::Mat m = cv::Mat::zeros(size, CV_8U);
  std::vector<detail::RowSpan> spans;
  detail::runSpans(runs, size.width, m.total(), spans);
  for (const detail::RowSpan& s : spans) m(cv::Rect(s.x0, s.y, s.x1 - s.x0, 1)) = 255;
  return m;
}

// The definition, pixel by pixel: a region pixel is chosen when its group holds a pixel
// whose row is within the radius of a row with foreground, between that row window's
// first foreground pixel minus the radius and its last plus the radius.
cv::Mat referenceWindow(const cv::Mat& mask, const cv::Mat& region, int r) {
  cv::Mat chosen = cv::Mat::zeros(mask.size(), CV_8U);
  for (int y = 0; y < mask.rows; ++y) {
    int a = mask.cols, b = -1;
    for (int yy = std::max(0, y - r); yy <= std::min(mask.rows - 1, y + r); ++yy)
      for (int x = 0; x < mask.cols; ++x)
        if (mask.at<uint8_t>(yy, x)) a = std::min(a, x), b = std::max(b, x);
    if (b < 0) continue;  // no foreground within the radius
    for (int x = std::max(0, a - r); x <= std::min(mask.cols - 1, b + r); ++x)
      chosen.at<uint8_t>(y, x) = 255;
  }
  // Whole groups of the region that hold a chosen pixel.
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8U);
  const std::size_t area = mask.total();
  for (std::size_t g = 0; 4 * g < area; ++g) {
    bool in_region = false, hit = false;
    for (std::size_t p = 4 * g; p < std::min(4 * g + 4, area); ++p) {
      in_region = in_region || region.data[p];
      hit = hit || chosen.data[p];
    }
    if (in_region && hit)
      for (std::size_t p = 4 * g; p < std::min(4 * g + 4, area); ++p) out.data[p] = 255;
  }
  return out;
}

TEST(SensorSelection, FollowsTheSilhouetteAsTheDefinitionOnRandomMasks) {
  std::mt19937 rng(11);
  // Reused across trials of every size, as the sensor reuses them across frames.
  detail::FollowScratch scratch;
  std::vector<GroupRun> runs;
  for (int trial = 0; trial < 60; ++trial) {
    // Widths that are not multiples of 4 put groups across rows.
    const cv::Size size(std::uniform_int_distribution<int>(9, 70)(rng),
                        std::uniform_int_distribution<int>(5, 50)(rng));
    cv::Mat region = cv::Mat::zeros(size, CV_8U);
    cv::ellipse(region, {size.width / 2, size.height / 2}, {size.width / 2, size.height / 3}, 0, 0,
                360, 255, cv::FILLED);
    // Foreground only inside the region (as the sensor's masks), a few blobs.
    cv::Mat mask = cv::Mat::zeros(size, CV_8U);
    const int blobs = std::uniform_int_distribution<int>(0, 3)(rng);
    for (int i = 0; i < blobs; ++i)
      cv::circle(mask,
                 {std::uniform_int_distribution<int>(0, size.width - 1)(rng),
                  std::uniform_int_distribution<int>(0, size.height - 1)(rng)},
                 std::uniform_int_distribution<int>(0, 4)(rng), 255, cv::FILLED);
    mask &= region;
    const int r = std::uniform_int_distribution<int>(0, 12)(rng);
    const bool any = detail::followSilhouette(mask, detail::regionRowSpans(region, size),
                                              detail::groupRuns(region, size), r, scratch, runs);
    ASSERT_EQ(any, cv::countNonZero(mask) > 0) << "trial " << trial;
    if (!any) {
      EXPECT_TRUE(runs.empty());
      continue;
    }
    for (std::size_t i = 1; i < runs.size(); ++i)
      ASSERT_LT(runs[i - 1].end, runs[i].first) << "runs overlap or touch";
    const cv::Mat expected = referenceWindow(mask, region, r);
    ASSERT_EQ(cv::countNonZero(runMask(runs, size) != expected), 0)
        << "trial " << trial << ", " << size << ", radius " << r;
  }
}

// The radius bounds how far a point's image moves when the point moves the margin: random
// points of the bench volume moved by the margin in random directions, in each camera of
// the bench rig at half resolution, and in one given strong barrel and pincushion
// distortion.
TEST(SensorSelection, RadiusBoundsTheImageMotionOfAPointMovingTheMargin) {
  const VoxelGrid grid = VoxelGrid::benchVolume(kTwoInch);
  const double margin = SensorOptions{}.follow_margin;
  Rig rig = scaleRig(makeBenchRig(4), 2);
  Camera barrel = rig.cameras[0], pincushion = rig.cameras[1];
  barrel.distortion = {-0.25, 0.05, 0.001, -0.001, 0};
  pincushion.distortion = {0.15, 0.02, 0, 0, 0};
  rig.cameras.push_back(barrel);
  rig.cameras.push_back(pincushion);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  for (const Camera& camera : rig.cameras) {
    const int r = detail::followRadius(camera, grid, margin);
    ASSERT_GT(r, 0) << camera.name;
    ASSERT_LT(r, 60) << camera.name;
    double largest = 0;
    for (int i = 0; i < 20000; ++i) {
      const Eigen::Vector3d p =
          grid.origin +
          Eigen::Vector3d(unit(rng) * grid.nx, unit(rng) * grid.ny, unit(rng) * grid.nz) *
              grid.voxel_size;
      const Eigen::Vector3d d =
          Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized() * margin;
      const auto a = camera.project(p), b = camera.project(p + d);
      if (!a || !b || !camera.inImage(*a)) continue;
      largest = std::max(largest, (*b - *a).norm());
    }
    std::printf("%s: radius %d px, largest image motion %.1f px\n", camera.name.c_str(), r,
                largest);
    EXPECT_LE(largest, r - 1) << camera.name;
    EXPECT_GT(largest, 0.5 * (r - 1)) << camera.name << ": the bound is loose";
  }
  // A box that reaches the camera has no useful bound.
  const Camera& near = rig.cameras[0];
  const Eigen::Vector3d c = near.centre();
  EXPECT_EQ(detail::followRadius(near,
                                 VoxelGrid::fromBox(c - Eigen::Vector3d::Constant(0.5),
                                                    c + Eigen::Vector3d::Constant(0.5), kTwoInch),
                                 margin),
            -1);
}

}  // namespace
}  // namespace hulltrack
