// The image scale (include/hulltrack/image_scale.hpp): scaled cameras project where the
// pixel-centre rule says, frames reduce by block means, the auto rule picks what the
// bench rig's footprints allow, and a sensor at s = 2 keeps its GPU path and CPU twins
// bit-identical.
#include <gtest/gtest.h>

#include <sys/mman.h>
#include <unistd.h>

#include <cstring>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

#include "hulltrack/error.hpp"
#include "hulltrack/image_scale.hpp"
#include "hulltrack/sensor.hpp"
#include "sensor/reduce_blocks.hpp"

namespace hulltrack {
namespace {

TEST(ImageScale, ScaledCameraProjectsAtTheReducedPixelCentre) {
  Rig rig = makeBenchRig(4);
  // A lens with every coefficient in use, so that the distortion is exercised too.
  rig.cameras[1].distortion = {-0.21, 0.05, 0.001, -0.0015, 0.01};
  rig.cameras[1].cx = 317.3;
  rig.cameras[1].cy = 243.9;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> xy(-1, 1), z(0, 2);
  for (const int s : {1, 2, 4}) {
    const Rig scaled = scaleRig(rig, s);
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const Camera& full = rig.cameras[c];
      const Camera& cam = scaled.cameras[c];
      EXPECT_EQ(cam.width, 640 / s);
      EXPECT_EQ(cam.height, 480 / s);
      EXPECT_EQ(cam.distortion, full.distortion);
      for (int k = 0; k < 200; ++k) {
        const Eigen::Vector3d p(xy(rng), xy(rng), z(rng));
        const auto a = full.project(p), b = cam.project(p);
        ASSERT_TRUE(a && b);
        const Eigen::Vector2d expected = (a->array() + 0.5) / s - 0.5;
        ASSERT_LT((*b - expected).norm(), 1e-9) << "scale " << s << " camera " << c;
      }
      // The reduced image's pixel centres are the full-resolution blocks' centres: the
      // ray through reduced pixel (0,0) is the one through full pixel ((s-1)/2, (s-1)/2).
      const Eigen::Vector2d centre = Eigen::Vector2d::Constant((s - 1) / 2.0);
      EXPECT_LT((cam.rayDirection({0, 0}) - full.rayDirection(centre)).norm(), 1e-9);
    }
  }
  EXPECT_THROW(scaleCamera(rig.cameras[0], 3), Error);
}

TEST(ImageScale, ReductionIsTheRoundedBlockMeanAndDropsPartialBlocks) {
  cv::Mat image(7, 9, CV_8UC3);
  std::mt19937 rng(2);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
      for (int ch = 0; ch < 3; ++ch) image.at<cv::Vec3b>(y, x)[ch] = uint8_t(rng() % 256);
  for (const int s : {2, 4}) {
    cv::Mat out;
    reduceImage(image, s, out);
    ASSERT_EQ(out.size(), cv::Size(9 / s, 7 / s));
    ASSERT_EQ(out.type(), CV_8UC3);
    for (int y = 0; y < out.rows; ++y)
      for (int x = 0; x < out.cols; ++x)
        for (int ch = 0; ch < 3; ++ch) {
          int sum = 0;
          for (int dy = 0; dy < s; ++dy)
            for (int dx = 0; dx < s; ++dx) sum += image.at<cv::Vec3b>(s * y + dy, s * x + dx)[ch];
          const double mean = double(sum) / (s * s);
          EXPECT_LE(std::abs(out.at<cv::Vec3b>(y, x)[ch] - mean), 0.5) << s << " " << x << "," << y;
        }
  }
  cv::Mat same;
  reduceImage(image, 1, same);
  EXPECT_EQ(same.data, image.data);
}

// `bytes` bytes copied to just before a page the process may not touch (two pages
// mapped, the second made inaccessible).
struct GuardedRow {
  GuardedRow(const uint8_t* from, std::size_t bytes) {
    page = std::size_t(sysconf(_SC_PAGESIZE));
    if (bytes > page) throw std::runtime_error("GuardedRow: more than a page");
    void* m = mmap(nullptr, 2 * page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) throw std::runtime_error("GuardedRow: mmap failed");
    base = static_cast<uint8_t*>(m);
    if (mprotect(base + page, page, PROT_NONE) != 0) throw std::runtime_error("mprotect failed");
    data = base + page - bytes;
    std::memcpy(data, from, bytes);
  }
  ~GuardedRow() { munmap(base, 2 * page); }
  GuardedRow(const GuardedRow&) = delete;
  GuardedRow& operator=(const GuardedRow&) = delete;
  std::size_t page = 0;
  uint8_t* base = nullptr;
  uint8_t* data = nullptr;
};

cv::Mat randomBgr(int rows, int cols, std::mt19937& rng) {
  cv::Mat image(rows, cols, CV_8UC3);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols * 3; ++x) {
      // Runs of 255 and 0 too, where a sum could overflow or a rounding go wrong.
      const unsigned r = rng() % 8;
      image.ptr<uint8_t>(y)[x] = r == 0 ? 255 : r == 1 ? 0 : uint8_t(rng() % 256);
    }
  return image;
}

TEST(ImageScale, HalvingEqualsOpenCvsAreaResizeAtEveryOffsetAndLength) {
  std::mt19937 rng(11);
  // Whole images, ROIs of bigger ones among them (rows with padding): reduceImage's own
  // path at s = 2 against cv::resize's INTER_AREA, pixel for pixel.
  for (const cv::Size size : {cv::Size(9, 7), cv::Size(640, 480), cv::Size(101, 33),
                              cv::Size(2, 2), cv::Size(37, 4)}) {
    const cv::Mat big = randomBgr(size.height + 3, size.width + 5, rng);
    for (const cv::Mat& image : {randomBgr(size.height, size.width, rng),
                                 big(cv::Rect(2, 1, size.width, size.height))}) {
      cv::Mat ours, theirs;
      reduceImage(image, 2, ours);
      const cv::Size half(size.width / 2, size.height / 2);
      cv::resize(image(cv::Rect(0, 0, 2 * half.width, 2 * half.height)), theirs, half, 0, 0,
                 cv::INTER_AREA);
      ASSERT_EQ(ours.size(), half);
      EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0) << size;
    }
  }
  // The sensor's spans: any first pixel and length, up to the row's end (the vector path
  // must stop short of reading past it), and nothing written outside the span.
  const int width = 48;  // reduced pixels
  const cv::Mat image = randomBgr(2, 2 * width, rng);
  cv::Mat expected;
  cv::resize(image, expected, cv::Size(width, 1), 0, 0, cv::INTER_AREA);
  const std::size_t row_bytes = std::size_t(image.cols) * 3;
  // Each row copied to end where a page with no access starts: a read past the row's end
  // crashes the test.
  GuardedRow top(image.ptr<uint8_t>(0), row_bytes), bottom(image.ptr<uint8_t>(1), row_bytes);
  for (int x0 = 0; x0 < width; ++x0)
    for (int count = 0; x0 + count <= width; ++count) {
      std::vector<uint8_t> out(std::size_t(width) * 3 + 6, 0xA5);
      detail::reduceBgrBlocks2(top.data + 6 * x0, bottom.data + 6 * x0, row_bytes - 6 * x0,
                               count, out.data() + 3 + 3 * x0);
      for (int b = 0; b < int(out.size()); ++b) {
        const int x = (b - 3) / 3;
        if (b >= 3 && x >= x0 && x < x0 + count)
          ASSERT_EQ(out[b], expected.ptr<uint8_t>(0)[b - 3]) << x0 << " " << count << " " << b;
        else
          ASSERT_EQ(out[b], 0xA5) << "written outside the span: " << x0 << " " << count << " " << b;
      }
    }
}

TEST(ImageScale, AutoPicksHalfResolutionAtTwoAndOneInchAndFullAtHalfInchOnTheBenchRig) {
  const Rig rig = makeBenchRig(4);
  // Two-inch voxels are about 5.3 px wide at the far side of the bench box, one-inch 2.6,
  // half-inch 1.3: s = 2 keeps a voxel at least a pixel wide down to one-inch, and s = 4
  // would keep two-inch at 1.3 px but with pixels of 3.8 cm, over the pitch bound.
  const double two = minVoxelFootprint(rig, VoxelGrid::benchVolume(kTwoInch));
  EXPECT_GT(two, 4 * kMinVoxelFootprintPixels);
  EXPECT_LT(two, 8 * kMinVoxelFootprintPixels);
  EXPECT_GT(4 * kTwoInch / two, kMaxPixelPitch);
  EXPECT_LT(2 * kTwoInch / two, kMaxPixelPitch);
  EXPECT_NEAR(minVoxelFootprint(rig, VoxelGrid::benchVolume(kOneInch)), two / 2, 0.1);
  EXPECT_EQ(chooseImageScale(rig, VoxelGrid::benchVolume(kTwoInch)), 2);
  EXPECT_EQ(chooseImageScale(rig, VoxelGrid::benchVolume(kOneInch)), 2);
  EXPECT_EQ(chooseImageScale(rig, VoxelGrid::benchVolume(kHalfInch)), 1);
  // Each bound alone: without the pitch bound two-inch would take s = 4; with a footprint
  // of 2 px one-inch keeps the full resolution.
  EXPECT_EQ(chooseImageScale(rig, VoxelGrid::benchVolume(kTwoInch), 1.0, 1.0), 4);
  EXPECT_EQ(chooseImageScale(rig, VoxelGrid::benchVolume(kOneInch), 2.0), 1);
  EXPECT_EQ(chooseImageScale(rig, VoxelGrid::benchVolume(0.2), 1.0, 1.0), 4);
  const Sensor sensor(
      rig, VoxelGrid::benchVolume(kTwoInch),
      [] {
        SensorOptions o;
        o.image_scale = kAutoImageScale;
        return o;
      }(),
      nullptr);
  EXPECT_EQ(sensor.imageScale(), 2);
  EXPECT_EQ(sensor.rig().cameras[0].width, 320);
  EXPECT_EQ(sensor.inputRig().cameras[0].width, 640);
  EXPECT_EQ(sensor.lut().imageSizes()[0], cv::Size(320, 240));
  // Cleanup areas follow the pixel area.
  const CleanupOptions half = scaleCleanup(CleanupOptions{}, 2);
  EXPECT_EQ(half.min_blob_area, 8);  // 30 / 4, rounded
  EXPECT_EQ(half.max_hole_area, 25);
  CleanupOptions none;
  none.min_blob_area = 0;
  EXPECT_EQ(scaleCleanup(none, 4).min_blob_area, 0);
  EXPECT_EQ(scaleCleanup(CleanupOptions{}, 4).min_blob_area, 2);
  SensorOptions bad;
  bad.image_scale = 3;
  EXPECT_FALSE(bad.isValid(nullptr));
}

}  // namespace
}  // namespace hulltrack
