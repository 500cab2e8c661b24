// The GPU background stage against its CPU twin: identical masks on every frame and
// identical models after the adaptive updates, on synthetic scenes (several cameras of
// different sizes, odd pixel counts, shadows, moving objects) and on real video.
#include <fmt/core.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hulltrack/background.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/gpu.hpp"
#include "sensor/background_gpu.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

// A textured, noisy scene of `size`: a colour gradient, per-region noise, and (for
// frame >= 0) a moving disc and a moving shadow band.
cv::Mat scene(cv::Size size, int frame, cv::RNG& rng) {
  cv::Mat f(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const double noise = x < size.width / 3 ? 1.5 : (y < size.height / 2 ? 6.0 : 20.0);
      const double base[3] = {60.0 + 120.0 * x / size.width, 90.0 + 80.0 * y / size.height,
                              140.0 - 60.0 * x / size.width};
      for (int c = 0; c < 3; ++c)
        f.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uint8_t>(base[c] + rng.gaussian(noise));
    }
  if (frame >= 0) {
    const int cx = (frame * 7) % size.width, cy = size.height / 2 + (frame % 5) - 2;
    cv::circle(f, {cx, cy}, std::max(3, size.height / 5), cv::Scalar(200, 40, 220), cv::FILLED);
    // A shadow: 65 % of the scene's brightness, chromaticity kept.
    const cv::Rect band((frame * 5 + size.width / 2) % size.width, 0, size.width / 6, size.height);
    cv::Mat roi = f(band & cv::Rect({}, size));
    roi.convertTo(roi, CV_8UC3, 0.65);
  }
  return f;
}

TEST(BackgroundGpu, MasksAndModelsEqualTheCpuTwin) {
  auto ctx = GpuContext::create({"", true});
  // Odd sizes: 851 and 1943 pixels are not multiples of 4, so the last invocation of a
  // camera handles a partial group and camera offsets need rounding.
  const std::vector<cv::Size> sizes = {{64, 48}, {37, 23}, {67, 29}};
  BackgroundOptions options;
  options.learning_rate = 0.05;  // large, so that many means move every frame
  detail::GpuBackgroundStage gpu(*ctx, sizes, options);
  std::vector<BackgroundModel> cpu(sizes.size(), BackgroundModel(options));
  cv::RNG rng(42);
  for (std::size_t c = 0; c < sizes.size(); ++c) {
    std::vector<cv::Mat> empty;
    for (int k = 0; k < 20; ++k) empty.push_back(scene(sizes[c], -1, rng));
    gpu.learn(c, empty);
    cpu[c].learn(empty);
    ASSERT_EQ(cv::countNonZero(gpu.means(c).reshape(1) != cpu[c].means().reshape(1)), 0);
  }
  std::size_t foreground = 0, background = 0;
  for (int frame = 0; frame < 12; ++frame) {
    std::vector<cv::Mat> frames;
    for (const cv::Size& s : sizes) frames.push_back(scene(s, frame, rng));
    const std::vector<cv::Mat> gpu_masks = gpu.classify(frames);
    ASSERT_EQ(gpu_masks.size(), sizes.size());
    for (std::size_t c = 0; c < sizes.size(); ++c) {
      cv::Mat cpu_mask;
      cpu[c].classify(frames[c], cpu_mask);
      ASSERT_EQ(cv::countNonZero(gpu_masks[c] != cpu_mask), 0)
          << "camera " << c << " frame " << frame;
      foreground += cv::countNonZero(cpu_mask);
      background += cpu_mask.total() - cv::countNonZero(cpu_mask);
    }
  }
  for (std::size_t c = 0; c < sizes.size(); ++c)
    EXPECT_EQ(cv::countNonZero(gpu.means(c).reshape(1) != cpu[c].means().reshape(1)), 0)
        << "camera " << c << ": the adaptive updates differ";
  // Both classes occur plentifully, so the comparison compared something.
  EXPECT_GT(foreground, 1000u);
  EXPECT_GT(background, 10000u);
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

TEST(BackgroundGpu, CertainRadiusShortcutKeepsTheCpuTwinsMasks) {
  // Colours in a cube of +-13 levels about each mean, so that groups of 4 pixels fall
  // inside the certain radius (BackgroundFixedPoint::certain_q2, where the shader skips
  // the whitening), outside it, and across it, over a noiseless and a noisy background:
  // the masks and updated models must be the CPU twin's, which never takes the shortcut.
  auto ctx = GpuContext::create({"", true});
  const cv::Size size(27, 27 * 27);
  BackgroundOptions options;
  options.learning_rate = 0.05;
  options.update_interval = 1;
  detail::GpuBackgroundStage gpu(*ctx, {size, size}, options);
  std::vector<BackgroundModel> cpu(2, BackgroundModel(options));
  cv::RNG rng(5);
  for (std::size_t c = 0; c < 2; ++c) {
    std::vector<cv::Mat> empty;
    for (int k = 0; k < 10; ++k) {
      cv::Mat f(size, CV_8UC3, cv::Scalar::all(128));
      if (c == 1) {
        cv::Mat noise(size, CV_8UC3);
        rng.fill(noise, cv::RNG::UNIFORM, 0, 7);
        f += noise;
      }
      empty.push_back(f);
    }
    gpu.learn(c, empty);
    cpu[c].learn(empty);
  }
  const cv::Mat cube = test::deviationCube(128);
  for (int frame = 0; frame < 3; ++frame) {
    const std::vector<cv::Mat> masks = gpu.classify({cube, cube});
    for (std::size_t c = 0; c < 2; ++c) {
      cv::Mat expected;
      cpu[c].classify(cube, expected);
      ASSERT_EQ(cv::countNonZero(masks[c] != expected), 0) << "camera " << c << " frame " << frame;
      EXPECT_GT(cv::countNonZero(expected), 1000) << c;
      EXPECT_GT(int(expected.total()) - cv::countNonZero(expected), 1000) << c;
    }
  }
  for (std::size_t c = 0; c < 2; ++c)
    EXPECT_EQ(cv::countNonZero(gpu.means(c).reshape(1) != cpu[c].means().reshape(1)), 0) << c;
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

// The sensor's regions: only the pixels of a region (whole groups of 4 in row-major
// order) are classified, by both twins alike; outside it the masks are 0 and the models
// keep what they learnt.
TEST(BackgroundGpu, RegionsWidenToWholeGroupsOfFourPixels) {
  cv::Mat region(1, 10, CV_8U, cv::Scalar(0));  // groups 0-3, 4-7, 8-9
  region.at<uint8_t>(0, 5) = 1;
  region.at<uint8_t>(0, 9) = 1;
  detail::widenToPixelGroups(region);
  const std::vector<uint8_t> expected = {0, 0, 0, 0, 255, 255, 255, 255, 255, 255};
  EXPECT_EQ(std::vector<uint8_t>(region.data, region.data + 10), expected);
  cv::Mat colour(2, 2, CV_8UC3);
  EXPECT_THROW(detail::widenToPixelGroups(colour), Error);
}

TEST(BackgroundGpu, RegionLimitsBothTwinsToTheSamePixels) {
  auto ctx = GpuContext::create({"", true});
  const std::vector<cv::Size> sizes = {{64, 48}, {37, 23}};
  BackgroundOptions options;
  options.learning_rate = 0.05;
  detail::GpuBackgroundStage gpu(*ctx, sizes, options);
  std::vector<BackgroundModel> cpu(sizes.size(), BackgroundModel(options));
  std::vector<cv::Mat> regions, learnt_means;
  cv::RNG rng(7);
  for (std::size_t c = 0; c < sizes.size(); ++c) {
    std::vector<cv::Mat> empty;
    for (int k = 0; k < 10; ++k) empty.push_back(scene(sizes[c], -1, rng));
    gpu.learn(c, empty);
    cpu[c].learn(empty);
    learnt_means.push_back(cpu[c].means().clone());
    cv::Mat region(sizes[c], CV_8U, cv::Scalar(0));
    cv::circle(region, {sizes[c].width / 2, sizes[c].height / 2}, sizes[c].height / 3,
               cv::Scalar(255), cv::FILLED);
    detail::widenToPixelGroups(region);
    gpu.setRegion(c, region);
    regions.push_back(region);
  }
  std::size_t foreground = 0;
  for (int frame = 0; frame < 6; ++frame) {
    std::vector<cv::Mat> frames;
    for (const cv::Size& s : sizes) frames.push_back(scene(s, frame, rng));
    const std::vector<cv::Mat> gpu_masks = gpu.classify(frames);
    for (std::size_t c = 0; c < sizes.size(); ++c) {
      cv::Mat cpu_mask;
      cpu[c].classify(frames[c], cpu_mask, regions[c]);
      ASSERT_EQ(cv::countNonZero(gpu_masks[c] != cpu_mask), 0) << "camera " << c;
      ASSERT_EQ(cv::countNonZero(cpu_mask & ~regions[c]), 0) << "foreground outside the region";
      foreground += cv::countNonZero(cpu_mask);
    }
  }
  EXPECT_GT(foreground, 100u);
  for (std::size_t c = 0; c < sizes.size(); ++c) {
    EXPECT_EQ(cv::countNonZero(gpu.means(c).reshape(1) != cpu[c].means().reshape(1)), 0);
    // Outside the region the model is as learnt; inside, the adaptive update moved it.
    cv::Mat outside;
    cv::cvtColor(~regions[c], outside, cv::COLOR_GRAY2BGR);
    const cv::Mat changed = cv::Mat(cpu[c].means() != learnt_means[c]);
    EXPECT_EQ(cv::countNonZero(cv::Mat(changed & outside).reshape(1)), 0);
    EXPECT_GT(cv::countNonZero(changed.reshape(1)), 0);
  }
  EXPECT_THROW(gpu.setRegion(0, regions[0]), Error);  // after record()
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

TEST(BackgroundGpu, RealVideoGivesTheCpuTwinsMasks) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto dir = test::dataRoot() / "wallflower" / "WavingTrees";
  auto frame = [&](int i) {
    return cv::imread((dir / fmt::format("b{:05d}.bmp", i)).string(), cv::IMREAD_COLOR);
  };
  std::vector<cv::Mat> train;
  for (int i = 0; i < 200; ++i) train.push_back(frame(i));
  auto ctx = GpuContext::create({"", true});
  detail::GpuBackgroundStage gpu(*ctx, {train[0].size()});
  BackgroundModel cpu;
  gpu.learn(0, train);
  cpu.learn(train);
  int differing = 0, foreground = 0;
  for (int i = 200; i <= 247; ++i) {
    const cv::Mat f = frame(i);
    cv::Mat cpu_mask;
    cpu.classify(f, cpu_mask);
    const cv::Mat gpu_mask = gpu.classify({f})[0];
    differing += cv::countNonZero(gpu_mask != cpu_mask);
    foreground += cv::countNonZero(cpu_mask);
  }
  EXPECT_EQ(differing, 0);
  EXPECT_GT(foreground, 5000);  // the person of frames 242-247 and the tree's flicker
  EXPECT_EQ(cv::countNonZero(gpu.means(0).reshape(1) != cpu.means().reshape(1)), 0);
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

TEST(BackgroundGpu, RecordsIntoACallersSequenceWithDeviceBuffers) {
  // The Sensor's use: frames uploaded into a device buffer, the stage recorded between
  // the upload copy and a readback copy, the sequence replayed frame after frame.
  auto ctx = GpuContext::create({"", true});
  const std::vector<cv::Size> sizes = {{30, 20}, {21, 11}};
  detail::GpuBackgroundStage gpu(*ctx, sizes);
  std::vector<BackgroundModel> cpu(2);
  cv::RNG rng(5);
  for (std::size_t c = 0; c < 2; ++c) {
    std::vector<cv::Mat> empty;
    for (int k = 0; k < 10; ++k) empty.push_back(scene(sizes[c], -1, rng));
    gpu.learn(c, empty);
    cpu[c].learn(empty);
  }
  gpu::Buffer upload(*ctx, gpu.frameBytes(), gpu::MemoryUse::Upload);
  gpu::Buffer frames(*ctx, gpu.frameBytes(), gpu::MemoryUse::DeviceOnly);
  gpu::Buffer masks(*ctx, gpu.maskBytes(), gpu::MemoryUse::DeviceOnly);
  gpu::Buffer readback(*ctx, gpu.maskBytes(), gpu::MemoryUse::Readback);
  EXPECT_EQ(gpu.frameOffset(1), 30u * 20 * 3);
  EXPECT_EQ(gpu.maskOffset(1), 600u);
  EXPECT_EQ(gpu.maskBytes(), 600u + 232);  // 231 rounded up to a word
  // One recording with the models' update and one without, replayed on the update
  // frames and the others (the cadence of BackgroundModel::classify).
  gpu::Sequence with_update(*ctx), without(*ctx);
  for (bool update : {true, false}) {
    gpu::Sequence& seq = update ? with_update : without;
    seq.begin();
    seq.copy(upload, frames, gpu.frameBytes());
    seq.barrier();
    gpu.record(seq, frames, masks, update);
    seq.copy(masks, readback, gpu.maskBytes());
    seq.barrier();
    seq.end();
  }
  for (int frame = 0; frame < 9; ++frame) {
    std::vector<cv::Mat> f;
    for (std::size_t c = 0; c < 2; ++c) {
      f.push_back(scene(sizes[c], frame, rng));
      std::memcpy(upload.as<uint8_t>() + gpu.frameOffset(c), f[c].data, f[c].total() * 3);
    }
    upload.flushHostWrites();
    (gpu.options().updatesOn(std::size_t(frame)) ? with_update : without).run();
    readback.invalidateForHostReads();
    for (std::size_t c = 0; c < 2; ++c) {
      cv::Mat cpu_mask;
      cpu[c].classify(f[c], cpu_mask);
      const cv::Mat gpu_mask(sizes[c], CV_8U, readback.as<uint8_t>() + gpu.maskOffset(c));
      EXPECT_EQ(cv::countNonZero(gpu_mask != cpu_mask), 0) << "camera " << c << " frame " << frame;
      EXPECT_GT(cv::countNonZero(cpu_mask), 0);
    }
  }
  for (std::size_t c = 0; c < 2; ++c)
    EXPECT_EQ(cv::countNonZero(gpu.means(c).reshape(1) != cpu[c].means().reshape(1)), 0);
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

TEST(BackgroundGpu, RefusesBadUse) {
  auto ctx = GpuContext::create({"", true});
  EXPECT_THROW(detail::GpuBackgroundStage(*ctx, {}), Error);
  EXPECT_THROW(detail::GpuBackgroundStage(*ctx, {{0, 10}}), Error);
  BackgroundOptions bad;
  bad.learning_rate = -1;
  EXPECT_THROW(detail::GpuBackgroundStage(*ctx, {{8, 8}}, bad), Error);

  detail::GpuBackgroundStage gpu(*ctx, {{8, 8}, {4, 4}});
  const cv::Mat f8(8, 8, CV_8UC3, cv::Scalar::all(10)), f4(4, 4, CV_8UC3, cv::Scalar::all(10));
  gpu::Buffer frames(*ctx, gpu.frameBytes(), gpu::MemoryUse::Upload);
  gpu::Buffer masks(*ctx, gpu.maskBytes(), gpu::MemoryUse::Readback);
  gpu::Sequence seq(*ctx);
  seq.begin();
  EXPECT_THROW(gpu.record(seq, frames, masks), Error);  // nothing learnt yet
  EXPECT_THROW(gpu.learn(2, {f8, f8}), Error);          // no camera 2
  try {
    gpu.learn(1, {f8, f8});  // camera 1 is 4x4
    ADD_FAILURE() << "learnt 8x8 frames for a 4x4 camera";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("8x8"), std::string::npos) << e.what();
  }
  gpu.learn(0, {f8, f8});
  EXPECT_THROW(gpu.record(seq, frames, masks), Error);  // camera 1 not learnt
  gpu.learn(1, {f4, f4});
  gpu::Buffer small(*ctx, 16, gpu::MemoryUse::Upload);
  EXPECT_THROW(gpu.record(seq, small, masks), Error);
  EXPECT_THROW(gpu.record(seq, frames, small), Error);
  seq.end();
  EXPECT_THROW(gpu.classify({f8}), Error);      // one frame for two cameras
  EXPECT_THROW(gpu.classify({f4, f4}), Error);  // wrong size for camera 0
  const auto masks_out = gpu.classify({f8, f4});
  EXPECT_EQ(cv::countNonZero(masks_out[0]), 0);
  EXPECT_EQ(masks_out[1].size(), cv::Size(4, 4));
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

}  // namespace
}  // namespace hulltrack
