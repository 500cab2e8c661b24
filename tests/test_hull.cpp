#include <gtest/gtest.h>

#include <cstdio>

#include <opencv2/imgproc.hpp>
#include <random>

#include "hulltrack/error.hpp"
#include "hulltrack/gpu.hpp"
#include "hulltrack/hull.hpp"
#include "hulltrack/image_scale.hpp"
#include "sensor/carve_gpu.hpp"

namespace hulltrack {
namespace {

// Silhouettes of a few spheres in every camera, drawn by projecting dense surface
// samples, plus salt noise so that the masks are not too regular.
std::vector<cv::Mat> sphereMasks(const Rig& rig, std::mt19937& rng, int salt = 2000) {
  std::uniform_real_distribution<double> u(-1, 1);
  struct Sphere {
    Eigen::Vector3d c;
    double r;
  };
  std::vector<Sphere> spheres;
  for (int i = 0; i < 4; ++i)
    spheres.push_back(
        {Eigen::Vector3d(0.5 * u(rng), 0.5 * u(rng), 1 + 0.5 * u(rng)), 0.1 + 0.1 * (u(rng) + 1)});
  std::vector<cv::Mat> masks;
  for (const Camera& cam : rig.cameras) {
    cv::Mat m(cam.height, cam.width, CV_8U, cv::Scalar(0));
    for (const Sphere& s : spheres) {
      const auto c = cam.project(s.c);
      const double radius_px = cam.fx * s.r / cam.toCamera(s.c).z();
      cv::circle(m, cv::Point(int(c->x()), int(c->y())), int(radius_px), cv::Scalar(255), -1);
    }
    for (int k = 0; k < salt; ++k) m.at<uint8_t>(rng() % cam.height, rng() % cam.width) = 255;
    masks.push_back(m);
  }
  return masks;
}

TEST(VoxelGrid, CoversTheBoxCentred) {
  const VoxelGrid g = VoxelGrid::benchVolume(kOneInch);
  EXPECT_EQ(g.nx, 79);
  EXPECT_EQ(g.nz, 79);
  EXPECT_NEAR(g.origin.x() + 0.5 * g.nx * g.voxel_size, 0.0, 1e-12);
  EXPECT_NEAR(g.centre(0).z(), g.origin.z() + 0.5 * kOneInch, 1e-12);
  const std::size_t last = g.count() - 1;
  EXPECT_NEAR(g.centre(last).x(), g.origin.x() + (g.nx - 0.5) * kOneInch, 1e-12);
  EXPECT_THROW(VoxelGrid::fromBox({0, 0, 0}, {1, -1, 1}, 0.1), Error);
  EXPECT_THROW(VoxelGrid::fromBox({0, 0, 0}, {1, 1, 1}, 0.0), Error);
}

TEST(VoxelLut, PixelsAreTheProjectionsOfVoxelCentres) {
  const Rig rig = makeBenchRig(4);
  const VoxelGrid g = VoxelGrid::benchVolume(kTwoInch);
  const VoxelLut lut(rig, g);
  ASSERT_GT(lut.candidates().size(), g.count() / 2);
  const std::size_t k = lut.candidates().size();
  for (std::size_t j = 0; j < k; j += 97) {
    const Eigen::Vector3d p = g.centre(lut.candidates()[j]);
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const auto uv = rig.cameras[c].project(p);
      ASSERT_TRUE(uv && rig.cameras[c].inImage(*uv));  // all 4 must see a candidate
      const uint32_t expected =
          uint32_t(std::lround(uv->y())) * 640u + uint32_t(std::lround(uv->x()));
      EXPECT_EQ(lut.pixels()[c * k + j], expected);
    }
  }
  // With 2 of 4 cameras required, more of the box becomes a candidate.
  EXPECT_GT(VoxelLut(rig, g, 2).candidates().size(), k);
}

TEST(Carve, CpuHullOfSpheresContainsTheirCentres) {
  const Rig rig = makeBenchRig(4);
  const VoxelGrid g = VoxelGrid::benchVolume(kTwoInch);
  const VoxelLut lut(rig, g);
  std::vector<cv::Mat> masks;
  for (const Camera& cam : rig.cameras) {
    cv::Mat m(cam.height, cam.width, CV_8U, cv::Scalar(0));
    const auto c = cam.project(Eigen::Vector3d(0, 0, 1));
    cv::circle(m, cv::Point(int(c->x()), int(c->y())), 60, cv::Scalar(255), -1);
    masks.push_back(m);
  }
  VoxelList list;
  carveHull(lut, masks, list);
  ASSERT_FALSE(list.indices.empty());
  // A 60 px disc at 4.3 m is about a 0.5 m sphere: the hull is roughly that ball.
  double nearest = 1e9, farthest = 0;
  for (const auto& p : list.positions) {
    nearest = std::min(nearest, double((p - Eigen::Vector3f(0, 0, 1)).norm()));
    farthest = std::max(farthest, double((p - Eigen::Vector3f(0, 0, 1)).norm()));
  }
  EXPECT_LT(nearest, kTwoInch);
  EXPECT_LT(farthest, 0.8);
  // In the LUT's candidate order.
  std::size_t next = 0;
  for (const uint32_t index : list.indices) {
    while (next < lut.candidates().size() && lut.candidates()[next] != index) ++next;
    ASSERT_LT(next, lut.candidates().size()) << "voxel " << index << " out of order";
  }
}

// Candidates come block by block: each block of VoxelLut::kBlock voxels contiguous, the
// blocks in grid order of the block grid, each block's voxels increasing; every voxel
// seen by enough cameras is there once.
TEST(VoxelLut, CandidatesComeBlockByBlock) {
  Rig rig = makeBenchRig(4);
  rig.cameras[3].width = 380;  // sees part of the volume only: blocks with gaps
  const VoxelGrid g = VoxelGrid::fromBox({-1, -1, 0}, {1, 1, 2}, 0.09);  // 23^3: part blocks
  const VoxelLut lut(rig, g, 3);
  const auto& c = lut.candidates();
  const auto& starts = lut.blockStarts();
  ASSERT_GE(starts.size(), 2u);
  EXPECT_EQ(starts.front(), 0u);
  EXPECT_EQ(starts.back(), c.size());
  auto block = [&](uint32_t i) {
    const int x = int(i % g.nx), y = int(i / g.nx % g.ny), z = int(i / (g.nx * g.ny));
    const int bx = (g.nx + VoxelLut::kBlock[0] - 1) / VoxelLut::kBlock[0];
    const int by = (g.ny + VoxelLut::kBlock[1] - 1) / VoxelLut::kBlock[1];
    return (z / VoxelLut::kBlock[2] * by + y / VoxelLut::kBlock[1]) * bx + x / VoxelLut::kBlock[0];
  };
  for (std::size_t b = 0; b + 1 < starts.size(); ++b) {
    ASSERT_LT(starts[b], starts[b + 1]);
    ASSERT_LE(starts[b + 1] - starts[b], 32u);
    for (uint32_t k = starts[b]; k < starts[b + 1]; ++k) {
      EXPECT_EQ(block(c[k]), block(c[starts[b]]));
      if (k > starts[b]) EXPECT_LT(c[k - 1], c[k]);
    }
    if (b > 0) EXPECT_LT(block(c[starts[b - 1]]), block(c[starts[b]]));
  }
  std::vector<uint32_t> sorted = c;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  std::size_t seen_by_three = 0;
  for (std::size_t i = 0; i < g.count(); ++i) {
    int seen = 0;
    for (const Camera& cam : rig.cameras)
      if (const auto uv = cam.project(g.centre(i)); uv && cam.inImage(*uv)) ++seen;
    seen_by_three += seen >= 3;
  }
  EXPECT_EQ(c.size(), seen_by_three);
}

TEST(Carve, GpuListEqualsCpuTwin) {
  auto ctx = GpuContext::create({"", true});
  std::mt19937 rng(3);
  // The bench rig at full resolution, and at the half resolution the sensor carves
  // two-inch and one-inch voxels at.
  for (const auto& [size, scale] : {std::pair{kTwoInch, 1}, std::pair{kOneInch, 1},
                                    std::pair{kTwoInch, 2}, std::pair{kOneInch, 2}}) {
    const Rig rig = scaleRig(makeBenchRig(4), scale);
    const VoxelLut lut(rig, VoxelGrid::benchVolume(size));
    detail::GpuCarveStage gpu(*ctx, lut);
    for (int frame = 0; frame < 3; ++frame) {
      const auto masks = sphereMasks(rig, rng);
      VoxelList cpu_list, gpu_list;
      carveHull(lut, masks, cpu_list);
      gpu.carve(masks, gpu_list);
      ASSERT_GT(cpu_list.size(), 100u);
      ASSERT_EQ(gpu_list.indices, cpu_list.indices) << "size " << size << " frame " << frame;
      for (std::size_t i = 0; i < cpu_list.size(); ++i)
        ASSERT_EQ(gpu_list.positions[i], cpu_list.positions[i]) << i;  // bit for bit
    }
  }
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

// The host runs only the invocations with a word that no camera's dilated silhouette
// culls: on clean silhouettes of a few spheres, at the resolutions the sensor carves at
// (two-inch and one-inch at half resolution, half-inch at full), 41 %, 11 % and 3.7 % of them,
// and the list is still the CPU twin's; on empty masks, none.
TEST(Carve, OnlyInvocationsNoCameraCullsRun) {
  auto ctx = GpuContext::create({"", true});
  std::mt19937 rng(5);
  for (const auto& [size, scale] : {std::pair{kTwoInch, 2}, std::pair{kOneInch, 2},
                                    std::pair{kHalfInch, 1}}) {
    const Rig rig = scaleRig(makeBenchRig(4), scale);
    const VoxelLut lut(rig, VoxelGrid::benchVolume(size));
    detail::GpuCarveStage gpu(*ctx, lut);
    const auto masks = sphereMasks(rig, rng, 0);
    VoxelList cpu_list, gpu_list;
    carveHull(lut, masks, cpu_list);
    gpu.carve(masks, gpu_list);
    ASSERT_GT(cpu_list.size(), 50u);
    EXPECT_EQ(gpu_list.indices, cpu_list.indices) << size;
    std::printf("%g m at 1/%d: %zu of %zu invocations run\n", size, scale, gpu.invocationsRun(),
                gpu.invocationCount());
    EXPECT_GT(gpu.invocationsRun(), 0u);
    EXPECT_LT(gpu.invocationsRun(), gpu.invocationCount() / 2) << size;  // 41, 11, 3.7 %
    std::vector<cv::Mat> empty;
    for (const Camera& c : rig.cameras) empty.emplace_back(c.height, c.width, CV_8U, cv::Scalar(0));
    gpu.carve(empty, gpu_list);
    EXPECT_EQ(gpu_list.size(), 0u);
    EXPECT_EQ(gpu.invocationsRun(), 0u) << size;
  }
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

// The GPU list stays the CPU twin's on a rig of odd image sizes (masks not whole words
// of pixels), a 2560x1920 camera, and one that sees only part of the volume (voxels it
// does not see), with clean silhouettes and a few specks, at half-inch.
TEST(Carve, GpuListEqualsCpuTwinOnAnOddRig) {
  Rig rig = makeBenchRig(4);
  rig.cameras[1].width = 637;  // a crop: 637 x 479, rows not whole words
  rig.cameras[1].height = 479;
  Camera& large = rig.cameras[2];  // 2560 x 1920
  large.fx *= 4, large.fy *= 4, large.cx *= 4, large.cy *= 4;
  large.width *= 4, large.height *= 4;
  rig.cameras[3].width = 380;  // sees part of the volume only
  auto ctx = GpuContext::create({"", true});
  std::mt19937 rng(11);
  const VoxelLut lut(rig, VoxelGrid::benchVolume(kHalfInch), 3);
  detail::GpuCarveStage gpu(*ctx, lut);
  for (int frame = 0; frame < 3; ++frame) {
    auto masks = sphereMasks(rig, rng);
    for (std::size_t c = 0; c < rig.size(); ++c) {  // only the spheres, and a few specks
      cv::Mat clean(masks[c].size(), CV_8U, cv::Scalar(0));
      cv::Mat discs;
      cv::morphologyEx(masks[c], discs, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U));
      discs.copyTo(clean);
      for (int k = 0; k < 20; ++k) clean.at<uint8_t>(rng() % clean.rows, rng() % clean.cols) = 255;
      masks[c] = clean;
    }
    VoxelList cpu_list, gpu_list;
    carveHull(lut, masks, cpu_list);
    gpu.carve(masks, gpu_list);
    ASSERT_GT(cpu_list.size(), 1000u);
    ASSERT_EQ(gpu_list.indices, cpu_list.indices) << "frame " << frame;
  }
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

TEST(Carve, EmptyMasksGiveAnEmptyList) {
  const Rig rig = makeBenchRig(4);
  auto ctx = GpuContext::create({"", true});
  const VoxelLut lut(rig, VoxelGrid::benchVolume(kTwoInch));
  std::vector<cv::Mat> masks;
  for (const Camera& c : rig.cameras) masks.emplace_back(c.height, c.width, CV_8U, cv::Scalar(0));
  detail::GpuCarveStage gpu(*ctx, lut);
  VoxelList list;
  gpu.carve(masks, list);
  EXPECT_EQ(list.size(), 0u);
  masks.pop_back();
  EXPECT_THROW(gpu.carve(masks, list), Error);
  EXPECT_THROW(carveHull(lut, masks, list), Error);
}

// The volume's image is drawn from its surface voxels only; it must be the image of every
// candidate voxel, on a rig where the candidates are a whole box (4 of 4 cameras) and on
// one where they are not (2 of 4: the volume is the union of pairs' views).
TEST(HullProjection, VolumeFootprintFromTheSurfaceIsTheWholeVolumesImage) {
  const Rig rig = makeBenchRig(4);
  for (const int min_cameras : {4, 2}) {
    const VoxelLut lut(rig, VoxelGrid::benchVolume(kTwoInch), min_cameras);
    VoxelList all;
    for (uint32_t index : lut.candidates())
      all.positions.push_back(lut.grid().centre(index).cast<float>());
    for (const Camera& cam : rig.cameras) {
      const cv::Mat expected = projectHull(all, kTwoInch, cam);
      const cv::Mat footprint = volumeFootprint(lut, cam);
      EXPECT_EQ(cv::countNonZero(expected != footprint), 0)
          << cam.name << ", " << min_cameras << " cameras";
      EXPECT_GT(cv::countNonZero(footprint), 0.2 * footprint.total()) << cam.name;
    }
  }
}

TEST(HullProjection, IoUOfAFullHullWithItsOwnSilhouetteIsHigh) {
  const Rig rig = makeBenchRig(4);
  const VoxelLut lut(rig, VoxelGrid::benchVolume(kOneInch));
  std::mt19937 rng(5);
  auto masks = sphereMasks(rig, rng);
  for (auto& m : masks) cv::medianBlur(m, m, 3);  // drop the salt noise for this check
  VoxelList list;
  carveHull(lut, masks, list);
  for (std::size_t c = 0; c < rig.size(); ++c) {
    const double iou = maskIoU(projectHull(list, kOneInch, rig.cameras[c]), masks[c]);
    EXPECT_GT(iou, 0.8) << rig.cameras[c].name;
  }
}

// The cull's dilation is exact: every bit is the OR of its window, as read pixel by pixel,
// on rows that are whole words (the columns' passes 4 words at a time) and rows that are
// not (a shift per pass), sparse and dense masks, and a stream that ends mid-word.
TEST(Carve, MaskDilationIsTheOrOfEachWindow) {
  std::mt19937 rng(7);
  for (const std::size_t width :
       {std::size_t(320), std::size_t(128), std::size_t(64), std::size_t(100), std::size_t(37)})
    for (const double density : {0.002, 0.05, 0.5}) {
      const std::size_t height = 53, n = width * height;
      std::vector<uint8_t> pixel(n);
      std::bernoulli_distribution on(density);
      for (uint8_t& p : pixel) p = on(rng);
      std::vector<uint32_t> bits((n + 31) / 32, 0);
      for (std::size_t p = 0; p < n; ++p) bits[p / 32] |= uint32_t(pixel[p]) << (p % 32);
      detail::dilateMaskBits(bits, width);
      for (std::size_t p = 0; p < bits.size() * 32; ++p) {
        bool any = false;
        for (std::size_t j = 0; j < detail::kCullWindow && !any; ++j)
          for (std::size_t i = 0; i < detail::kCullWindow && !any; ++i) {
            const std::size_t q = p + i + width * j;
            any = q < n && pixel[q];
          }
        ASSERT_EQ((bits[p / 32] >> (p % 32)) & 1u, uint32_t(any))
            << "width " << width << ", density " << density << ", bit " << p;
      }
    }
}

}  // namespace
}  // namespace hulltrack
