// The sensor's choice of pixels (sensor/selection.hpp): the region's groups of 4 pixels,
// and the window that follows the last frame's silhouettes.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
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

// The bench rig at half resolution, and two of its cameras given a strong barrel and a
// strong pincushion distortion.
Rig distortedBenchRig() {
  Rig rig = scaleRig(makeBenchRig(4), 2);
  Camera barrel = rig.cameras[0], pincushion = rig.cameras[1];
  barrel.distortion = {-0.25, 0.05, 0.001, -0.001, 0};
  pincushion.distortion = {0.15, 0.02, 0, 0, 0};
  rig.cameras.push_back(barrel);
  rig.cameras.push_back(pincushion);
  return rig;
}

// The largest image motion in `camera` of 20,000 random points of `grid`'s box at least
// `depth` in front of it, each moved by `margin` in a random direction.
double largestImageMotion(const Camera& camera, const VoxelGrid& grid, double margin, double depth,
                          std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  double largest = 0;
  for (int i = 0; i < 20000;) {
    const Eigen::Vector3d p =
        grid.origin +
        Eigen::Vector3d(unit(rng) * grid.nx, unit(rng) * grid.ny, unit(rng) * grid.nz) *
            grid.voxel_size;
    if (camera.toCamera(p).z() < depth) continue;
    ++i;
    const Eigen::Vector3d d = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized() * margin;
    const auto a = camera.project(p), b = camera.project(p + d);
    if (!a || !b || !camera.inImage(*a)) continue;
    largest = std::max(largest, (*b - *a).norm());
  }
  return largest;
}

// followRadius() against the image motion of random points of the bench volume moved by
// the margin in random directions, in each camera of distortedBenchRig().
TEST(SensorSelection, RadiusBoundsTheImageMotionOfAPointMovingTheMargin) {
  const VoxelGrid grid = VoxelGrid::benchVolume(kTwoInch);
  const double margin = SensorOptions{}.follow_margin;
  std::mt19937 rng(2);
  const Rig rig = distortedBenchRig();
  for (const Camera& camera : rig.cameras) {
    const int r = detail::followRadius(camera, grid, margin);
    ASSERT_GT(r, 0) << camera.name;
    ASSERT_LT(r, 60) << camera.name;
    const double largest = largestImageMotion(camera, grid, margin, 0, rng);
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

// The radius of points farther than the box's nearest (the sensor's radius about the
// last frame's hull) bounds their motion, and is smaller.
TEST(SensorSelection, RadiusAtADepthBoundsThePointsBeyondIt) {
  const VoxelGrid grid = VoxelGrid::benchVolume(kTwoInch);
  const double margin = SensorOptions{}.follow_margin;
  std::mt19937 rng(3);
  const Rig rig = distortedBenchRig();
  for (const Camera& camera : rig.cameras) {
    const detail::ImageMotionBound bound = detail::imageMotionBound(camera);
    const double depth = detail::nearestDepth(camera, grid) + 1.0;
    const int r = detail::followRadius(bound, depth, margin);
    const double largest = largestImageMotion(camera, grid, margin, depth, rng);
    std::printf("%s: at %.2f m radius %d px (the box's %d), largest image motion %.1f px\n",
                camera.name.c_str(), depth, r, detail::followRadius(camera, grid, margin), largest);
    EXPECT_LE(largest, r - 1) << camera.name;
    EXPECT_GT(largest, 0.5 * (r - 1)) << camera.name << ": the bound is loose";
    EXPECT_LT(r, detail::followRadius(camera, grid, margin)) << camera.name;
  }
  EXPECT_EQ(detail::followRadius(detail::imageMotionBound(rig.cameras[0]), 0.3, margin), -1);
}

// nearestDepth() of a voxel list is the least depth of any point of the voxels' cubes:
// no random point of a cube is nearer, and a corner of one is as near.
TEST(SensorSelection, NearestDepthOfVoxelsIsTheirCubesNearestPoint) {
  const VoxelGrid grid = VoxelGrid::benchVolume(kTwoInch);
  const double s = grid.voxel_size;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> unit(0, 1);
  VoxelList voxels;
  for (int i = 0; i < 50; ++i)
    voxels.positions.push_back(
        (grid.origin + Eigen::Vector3d(unit(rng) * grid.nx, unit(rng) * grid.ny,
                                       unit(rng) * grid.nz) * s).cast<float>());
  voxels.indices.resize(voxels.positions.size());
  const Rig rig = distortedBenchRig();
  for (const Camera& camera : rig.cameras) {
    const double z = detail::nearestDepth(camera, voxels, s);
    double corner = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3f& p : voxels.positions) {
      for (int k = 0; k < 8; ++k)
        corner = std::min(corner, camera.toCamera(p.cast<double>() + 0.5 * s * Eigen::Vector3d(
                                                      k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1))
                                      .z());
      for (int i = 0; i < 100; ++i) {
        const Eigen::Vector3d q =
            p.cast<double>() + s * Eigen::Vector3d(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
        EXPECT_GE(camera.toCamera(q).z(), z - 1e-9) << camera.name;
      }
    }
    EXPECT_NEAR(z, corner, 1e-6) << camera.name;
  }
  EXPECT_EQ(detail::nearestDepth(makeBenchRig(4).cameras[0], VoxelList{}, s),
            std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace hulltrack
