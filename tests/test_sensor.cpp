#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hulltrack/dataset.hpp"
#include "hulltrack/dataset_reader.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/pipeline.hpp"
#include "hulltrack/sensor.hpp"
#include "sensor/selection.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

// An empty scene per camera: a smooth colour gradient with per-pixel noise.
std::vector<cv::Mat> emptyScene(const Rig& rig, std::mt19937& rng) {
  std::vector<cv::Mat> out;
  std::normal_distribution<double> noise(0, 2.0);
  for (const Camera& c : rig.cameras) {
    cv::Mat img(c.height, c.width, CV_8UC3);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x)
        img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(60 + x / 8 + noise(rng)),
                                            cv::saturate_cast<uint8_t>(90 + y / 8 + noise(rng)),
                                            cv::saturate_cast<uint8_t>(120 + noise(rng)));
    out.push_back(img);
  }
  return out;
}

// The empty scene with a few coloured balls in front of it (their projected discs).
std::vector<cv::Mat> sceneWithBalls(const Rig& rig, const std::vector<cv::Mat>& empty,
                                    const std::vector<Eigen::Vector4d>& balls) {
  std::vector<cv::Mat> out;
  for (std::size_t c = 0; c < rig.size(); ++c) {
    cv::Mat img = empty[c].clone();
    const Camera& cam = rig.cameras[c];
    for (const Eigen::Vector4d& b : balls) {
      const auto uv = cam.project(b.head<3>());
      const int r = int(cam.fx * b.w() / cam.toCamera(b.head<3>()).z());
      cv::circle(img, cv::Point(int(uv->x()), int(uv->y())), r, cv::Scalar(20, 200, 240), -1);
    }
    out.push_back(img);
  }
  return out;
}

// `count` empty scenes, per camera: what a sensor learns its backgrounds from.
std::vector<std::vector<cv::Mat>> learningFrames(const Rig& rig, std::mt19937& rng, int count) {
  std::vector<std::vector<cv::Mat>> learning(rig.size());
  for (int k = 0; k < count; ++k) {
    const auto e = emptyScene(rig, rng);
    for (std::size_t c = 0; c < rig.size(); ++c) learning[c].push_back(e[c]);
  }
  return learning;
}

// Every sensor learns every camera's background from the same frames.
void learnAll(std::initializer_list<Sensor*> sensors,
              const std::vector<std::vector<cv::Mat>>& learning) {
  for (Sensor* sensor : sensors)
    for (std::size_t c = 0; c < learning.size(); ++c) sensor->learnBackground(c, learning[c]);
}

TEST(Sensor, GpuPipelineEqualsCpuTwinsFrameByFrame) {
  const Rig rig = makeBenchRig(4);
  std::mt19937 rng(9);
  const auto empty = emptyScene(rig, rng);
  const auto learning = learningFrames(rig, rng, 6);
  // Variants: defaults; no cleanup; whole images; half resolution (image scale 2: both
  // twins read the same reduced frames).
  for (int variant = 0; variant < 4; ++variant) {
    SensorOptions options;
    const bool cleanup = variant != 1;
    options.cleanup_enabled = cleanup;
    options.restrict_to_volume = variant != 2;
    options.image_scale = variant == 3 ? 2 : 1;
    auto ctx = GpuContext::create({"", true});
    Sensor gpu(rig, VoxelGrid::benchVolume(kTwoInch), options, ctx);
    Sensor cpu(rig, VoxelGrid::benchVolume(kTwoInch), options, nullptr);
    EXPECT_TRUE(gpu.usesGpu());
    EXPECT_EQ(cpu.deviceName(), "cpu");
    learnAll({&gpu, &cpu}, learning);
    for (int frame = 0; frame < 4; ++frame) {
      const double s = 0.1 * frame;
      const auto frames =
          sceneWithBalls(rig, emptyScene(rig, rng),
                         {{s, 0, 1.4, 0.15}, {0, s, 0.8, 0.25}, {-0.3, -0.2 + s, 0.3, 0.12}});
      const SensorFrame& g = gpu.process(frames);
      const SensorFrame& c = cpu.process(frames);
      for (std::size_t k = 0; k < rig.size(); ++k) {
        ASSERT_EQ(g.masks[k].size(), cv::Size(640, 480) / options.image_scale);
        ASSERT_EQ(c.masks[k].size(), g.masks[k].size());
        ASSERT_EQ(cv::countNonZero(g.masks[k] != c.masks[k]), 0)
            << "camera " << k << " frame " << frame << " variant " << variant;
      }
      ASSERT_GT(c.voxels.size(), 200u);
      ASSERT_EQ(g.voxels.indices, c.voxels.indices) << "frame " << frame;
      EXPECT_GT(g.timings.total_ms, 0.0);
    }
    EXPECT_EQ(ctx->validationMessages(), 0u);
  }
}

// Both twins update their background models on the same frames: the sensor keeps one
// cadence for every camera (BackgroundOptions::update_interval, here 4: frames 0 and 4
// since the background was learnt). The scene brightens by 4 levels a frame, and an update moves a
// background pixel all the way to the frame (learning_rate 0.25 x 4): a model updated
// every frame follows the drift, one updated every 4th falls 12 levels behind by frame 3
// and sees the whole volume's image change, so the twins' masks match only when they
// update on the same frames.
TEST(Sensor, BothTwinsUpdateTheModelsOnTheSameFrames) {
  const Rig rig = makeBenchRig(4);
  std::mt19937 rng(4);
  const auto learning = learningFrames(rig, rng, 4);
  SensorOptions options;
  options.background.update_interval = 4;
  options.background.learning_rate = 0.25;
  SensorOptions every_frame = options;  // the same drift followed on every frame
  every_frame.background.update_interval = 1;
  every_frame.background.learning_rate = 1.0;
  auto ctx = GpuContext::create({"", true});
  Sensor gpu(rig, VoxelGrid::benchVolume(kTwoInch), options, ctx);
  Sensor cpu(rig, VoxelGrid::benchVolume(kTwoInch), options, nullptr);
  Sensor follower(rig, VoxelGrid::benchVolume(kTwoInch), every_frame, nullptr);
  learnAll({&gpu, &cpu, &follower}, learning);
  const std::vector<cv::Mat> empty = emptyScene(rig, rng);
  std::size_t behind = 0;  // foreground pixels of the twins' frame 3 that the follower has not
  for (int frame = 0; frame < 6; ++frame) {
    std::vector<cv::Mat> frames;
    for (const cv::Mat& e : empty) frames.push_back(e + cv::Scalar::all(4 * frame));
    const SensorFrame& g = gpu.process(frames);
    const SensorFrame& c = cpu.process(frames);
    const SensorFrame& f = follower.process(frames);
    for (std::size_t k = 0; k < rig.size(); ++k) {
      ASSERT_EQ(cv::countNonZero(g.masks[k] != c.masks[k]), 0)
          << "camera " << k << " frame " << frame;
      if (frame == 3) behind += cv::countNonZero(c.masks[k] & ~f.masks[k]);
    }
  }
  EXPECT_GT(behind, 10000u) << "the cadence did not show in the masks";
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

// Restricting the work to the image of the capture volume changes nothing a voxel can
// see: the same hull, the same masks inside the regions, nothing outside them; and the
// regions are a fraction of the images on the bench rig.
// At full and at half resolution: the restricted sensor reduces and uploads only the
// rectangle around its region, which must give the whole images' pixels there.
TEST(Sensor, VolumeRegionsKeepTheHullAndSkipTheRest) {
  const Rig rig = makeBenchRig(4);
  for (int scale : {1, 2}) {
    SCOPED_TRACE("image scale " + std::to_string(scale));
    std::mt19937 rng(3);
    const auto learning = learningFrames(rig, rng, 4);
    SensorOptions restricted_options, whole_options;
    restricted_options.image_scale = whole_options.image_scale = scale;
    whole_options.restrict_to_volume = false;
    Sensor restricted(rig, VoxelGrid::benchVolume(kTwoInch), restricted_options, nullptr);
    Sensor whole(rig, VoxelGrid::benchVolume(kTwoInch), whole_options, nullptr);
    ASSERT_EQ(restricted.regions().size(), rig.size());
    EXPECT_TRUE(whole.regions().empty());
    const VoxelLut& lut = restricted.lut();
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const cv::Mat& region = restricted.regions()[c];
      const double share = double(cv::countNonZero(region)) / double(region.total());
      EXPECT_GT(share, 0.4);
      EXPECT_LT(share, 0.5) << "camera " << c;
      // Each row's region pixels are one run, so the frames' upload (each row from its
      // first region pixel to its last) takes no pixel outside the region: 40-50 % of the
      // image on the bench rig.
      for (int y = 0; y < region.rows; ++y) {
        const uint8_t* row = region.ptr<uint8_t>(y);
        int runs = 0;
        for (int x = 0; x < region.cols; ++x) runs += row[x] && (x == 0 || !row[x - 1]);
        ASSERT_LE(runs, 1) << "camera " << c << " row " << y;
      }
      const std::size_t k = lut.candidates().size();
      for (std::size_t j = 0; j < k; ++j) {
        const uint32_t p = lut.pixels()[c * k + j];
        if (p != VoxelLut::kNotSeen) ASSERT_NE(region.data[p], 0) << "a LUT pixel outside";
      }
      restricted.learnBackground(c, learning[c]);
      whole.learnBackground(c, learning[c]);
    }
    // Balls in the volume, and one outside it (x = 1.6 m) that only the whole images see.
    const auto frames = sceneWithBalls(
        rig, emptyScene(rig, rng), {{0.2, 0, 1.4, 0.15}, {0, 0.1, 0.8, 0.25}, {1.6, 0, 1.0, 0.2}});
    const SensorFrame& r = restricted.process(frames);
    const SensorFrame& w = whole.process(frames);
    EXPECT_GT(r.voxels.size(), 100u);
    EXPECT_EQ(r.voxels.indices, w.voxels.indices);
    std::size_t cut = 0;
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const cv::Mat& region = restricted.regions()[c];
      EXPECT_EQ(cv::countNonZero(r.masks[c] & ~region), 0);
      EXPECT_EQ(cv::countNonZero((r.masks[c] != w.masks[c]) & region), 0) << "camera " << c;
      cut += std::size_t(cv::countNonZero(w.masks[c] & ~region));
    }
    EXPECT_GT(cut, 100u / std::size_t(scale * scale));  // the outside ball, skipped restricted
  }
}

TEST(Sensor, BadFramesAreClearErrors) {
  const Rig rig = makeBenchRig(2);
  Sensor sensor(rig, VoxelGrid::benchVolume(kTwoInch), {}, nullptr);
  std::mt19937 rng(1);
  const auto empty = emptyScene(rig, rng);
  auto message = [&](const std::vector<cv::Mat>& frames) {
    try {
      sensor.process(frames);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(empty).find("no background model"), std::string::npos);
  sensor.learnBackground(0, {empty[0], empty[0]});
  sensor.learnBackground(1, {empty[1], empty[1]});
  EXPECT_NE(message({empty[0]}).find("1 frames for a rig of 2"), std::string::npos);
  cv::Mat small;
  cv::resize(empty[1], small, {320, 240});
  EXPECT_NE(message({empty[0], small}).find("320x240"), std::string::npos);
  // An empty frame is a camera that dropped out (Sensor.MissingCamera...); none at all is
  // an error.
  EXPECT_NE(message({cv::Mat(), cv::Mat()}).find("no camera delivered a frame"), std::string::npos);
  EXPECT_THROW(sensor.learnBackground(1, {small, small}), Error);
  SensorOptions bad;
  bad.min_cameras = -1;
  EXPECT_THROW(Sensor(rig, VoxelGrid::benchVolume(kTwoInch), bad, nullptr), Error);
  for (double margin :
       {-0.1, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    SensorOptions o;
    o.follow_margin = margin;
    std::string why;
    EXPECT_FALSE(o.isValid(&why));
    EXPECT_NE(why.find("follow_margin"), std::string::npos);
    EXPECT_THROW(Sensor(rig, VoxelGrid::benchVolume(kTwoInch), o, nullptr), Error);
  }
}

// A camera that drops out (an empty frame) sees no voxel: both twins carve the same hull
// from the others, as carveHull does with that camera's mask empty, which is carving with
// it all foreground; its mask is all background, its model is not updated (update frames
// 2 and 4 fall in the gap: a twin that updated it from a stale image would part from the
// other), and when it comes back it carves again with the silhouettes of a sensor that
// never lost it. Validation layer on.
TEST(Sensor, MissingCameraGpuEqualsCpuTwinAndComesBack) {
  const Rig rig = makeBenchRig(4);
  std::mt19937 rng(21);
  const auto learning = learningFrames(rig, rng, 6);
  constexpr std::size_t kGone = 1;
  auto missing = [](int frame) { return frame >= 2 && frame <= 4; };
  // Variants: defaults (following the silhouettes); whole images; half resolution.
  for (int variant = 0; variant < 3; ++variant) {
    SensorOptions options;
    options.background.update_interval = 2;
    options.background.learning_rate = 0.25;
    options.restrict_to_volume = variant != 1;
    options.image_scale = variant == 2 ? 2 : 1;
    auto ctx = GpuContext::create({"", true});
    const VoxelGrid grid = VoxelGrid::benchVolume(kTwoInch);
    Sensor gpu(rig, grid, options, ctx), cpu(rig, grid, options, nullptr);
    Sensor reference(rig, grid, options, nullptr);  // never loses the camera
    learnAll({&gpu, &cpu, &reference}, learning);
    for (int frame = 0; frame < 7; ++frame) {
      const double s = 0.05 * frame;
      const auto all =
          sceneWithBalls(rig, emptyScene(rig, rng),
                         {{s, 0, 1.4, 0.15}, {0, s, 0.8, 0.25}, {-0.3, 0.1, 0.3, 0.12}});
      std::vector<cv::Mat> frames = all;
      if (missing(frame)) frames[kGone] = cv::Mat();
      const SensorFrame& g = gpu.process(frames);
      const SensorFrame& c = cpu.process(frames);
      const SensorFrame& r = reference.process(all);
      const std::string where =
          "frame " + std::to_string(frame) + " variant " + std::to_string(variant);
      for (std::size_t k = 0; k < rig.size(); ++k)
        ASSERT_EQ(cv::countNonZero(g.masks[k] != c.masks[k]), 0) << "camera " << k << " " << where;
      ASSERT_GT(c.voxels.size(), 100u) << where;
      ASSERT_EQ(g.voxels.indices, c.voxels.indices) << where;
      if (missing(frame)) {
        EXPECT_EQ(cv::countNonZero(c.masks[kGone]), 0) << where;
        std::vector<cv::Mat> masks;
        for (const cv::Mat& m : c.masks) masks.push_back(m.clone());
        VoxelList empty_mask, full_mask;
        masks[kGone] = cv::Mat();
        carveHull(cpu.lut(), masks, empty_mask);
        masks[kGone] = cv::Mat(c.masks[kGone].size(), CV_8U, cv::Scalar(255));
        carveHull(cpu.lut(), masks, full_mask);
        EXPECT_EQ(c.voxels.indices, empty_mask.indices) << where;
        EXPECT_EQ(c.voxels.indices, full_mask.indices) << where;
        // Carved from three cameras, the hull holds more than from four.
        EXPECT_GT(c.voxels.size(), r.voxels.size()) << where;
      } else {
        // Back (frames 5, 6): its model was left alone, so its silhouette is the one a
        // sensor that never lost it sees.
        EXPECT_GT(maskIoU(c.masks[kGone], r.masks[kGone]), 0.99) << where;
        EXPECT_GT(cv::countNonZero(c.masks[kGone]), 0) << where;
      }
    }
    EXPECT_EQ(ctx->validationMessages(), 0u);
  }
}

// Following the last frame's silhouettes (SensorOptions::follow_margin) leaves the hull
// of the standard scene as it was on every frame, with sensor noise and floor shadows,
// in both twins alike, while the frames between the update frames classify about a
// quarter of the region (the window's radius about the last frame's hull is about two
// thirds of the volume's).
TEST(Sensor, FollowingTheSilhouettesKeepsTheStandardScenesHull) {
  RenderOptions render;
  render.noise_sigma = 4;
  render.shadows = true;
  const auto scene = makeStandardScene(false, render);
  const Rig rig = scene->rig();
  const VoxelGrid grid = VoxelGrid::benchVolume(kTwoInch);
  SensorOptions following, whole;
  following.image_scale = whole.image_scale = kAutoImageScale;
  whole.follow_margin = 0;
  auto ctx = GpuContext::create({"", true});
  Sensor gpu(rig, grid, following, ctx);
  Sensor cpu(rig, grid, following, nullptr);
  Sensor reference(rig, grid, whole, nullptr);
  std::vector<std::vector<cv::Mat>> empty(rig.size());
  std::vector<cv::Mat> images;
  for (int i = 0; i < 20; ++i) {
    scene->renderEmptyScene(i, images);
    for (std::size_t c = 0; c < rig.size(); ++c) empty[c].push_back(images[c].clone());
  }
  learnAll({&gpu, &cpu, &reference}, empty);
  std::size_t region = 0;
  for (const cv::Mat& r : reference.regions()) region += std::size_t(cv::countNonZero(r));
  int followed = 0;
  double share = 0, hull_radius = 0;
  const Camera& first = gpu.rig().cameras[0];
  const int interval = following.background.update_interval;
  for (int f = 0; f < scene->frameCount(); ++f) {
    scene->render(f, images);
    const SensorFrame& g = gpu.process(images);
    const SensorFrame& c = cpu.process(images);
    const SensorFrame& w = reference.process(images);
    ASSERT_GT(w.voxels.size(), 200u) << "frame " << f;
    ASSERT_EQ(c.voxels.indices, w.voxels.indices) << "frame " << f;
    ASSERT_EQ(g.voxels.indices, c.voxels.indices) << "frame " << f;
    for (std::size_t k = 0; k < rig.size(); ++k)
      ASSERT_EQ(cv::countNonZero(g.masks[k] != c.masks[k]), 0) << "camera " << k << " frame " << f;
    ASSERT_EQ(w.classified_pixels, region);
    ASSERT_EQ(g.classified_pixels, c.classified_pixels);
    if (f % interval == 0) ASSERT_EQ(c.classified_pixels, region) << "update frame " << f;
    // The radius the next frame follows camera 1 with, about this hull.
    hull_radius += detail::followRadius(detail::imageMotionBound(first),
                                        detail::nearestDepth(first, w.voxels, grid.voxel_size),
                                        following.follow_margin);
    if (c.classified_pixels < region) {
      ++followed;
      share += double(c.classified_pixels) / double(region);
    }
  }
  std::printf(
      "%d of %d frames followed, classifying %.1f %% of the region on average; camera 1's radius "
      "%.1f px about the hull, %d about the volume\n",
      followed, scene->frameCount(), 100 * share / followed, hull_radius / scene->frameCount(),
      detail::followRadius(first, grid, following.follow_margin));
  EXPECT_GT(followed, scene->frameCount() * 7 / 10);
  EXPECT_LT(share / followed, 0.3);  // 35.8 % with the volume's radius alone
  EXPECT_GT(share / followed, 0.15);
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

// What moves further than the margin in one frame is lost from the hull until the next
// update frame classifies the whole region again; a silhouette gone from a camera (an
// empty mask) makes the next frame look everywhere. Both twins alike.
TEST(Sensor, WhatMovesPastTheMarginIsFoundOnTheNextUpdateFrame) {
  const Rig rig = makeBenchRig(4);
  std::mt19937 rng(5);
  const auto learning = learningFrames(rig, rng, 4);
  const VoxelGrid grid = VoxelGrid::benchVolume(kTwoInch);
  SensorOptions following, whole;
  whole.follow_margin = 0;
  auto ctx = GpuContext::create({"", true});
  Sensor gpu(rig, grid, following, ctx);
  Sensor cpu(rig, grid, following, nullptr);
  Sensor reference(rig, grid, whole, nullptr);
  learnAll({&gpu, &cpu, &reference}, learning);
  const Eigen::Vector4d staying(0, 0, 1.0, 0.2), before(-0.5, -0.5, 1.4, 0.12),
      after(0.5, 0.5, 1.4, 0.12);                      // 1.4 m in one frame
  const int n = following.background.update_interval;  // frames 0 and n update
  for (int frame = 0; frame < n + 3; ++frame) {
    std::vector<Eigen::Vector4d> balls{staying, frame == 0 ? before : after};
    if (frame == n + 1) balls.clear();  // everything leaves
    if (frame == n + 2) balls = {before};
    const auto frames = sceneWithBalls(rig, emptyScene(rig, rng), balls);
    const SensorFrame& g = gpu.process(frames);
    const SensorFrame& c = cpu.process(frames);
    const SensorFrame& w = reference.process(frames);
    SCOPED_TRACE("frame " + std::to_string(frame));
    ASSERT_EQ(g.voxels.indices, c.voxels.indices);
    for (std::size_t k = 0; k < rig.size(); ++k)
      ASSERT_EQ(cv::countNonZero(g.masks[k] != c.masks[k]), 0) << "camera " << k;
    if (frame >= 1 && frame < n) {  // followed: the ball that jumped is not there
      EXPECT_LT(c.classified_pixels, w.classified_pixels);
      EXPECT_GT(c.voxels.size(), 100u);
      EXPECT_GT(w.voxels.size(), c.voxels.size() + 50);
    } else if (frame == n + 1) {  // followed, and nothing there
      EXPECT_LT(c.classified_pixels, w.classified_pixels);
      EXPECT_EQ(w.voxels.size(), 0u);
      EXPECT_EQ(c.voxels.size(), 0u);
    } else {  // frames 0 and n update; n + 2 comes after empty silhouettes
      EXPECT_EQ(c.classified_pixels, w.classified_pixels);
      EXPECT_GT(c.voxels.size(), 50u);
      EXPECT_EQ(c.voxels.indices, w.voxels.indices);
    }
  }
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

// The quality bar on real footage: one-inch voxels, mean IoU between silhouette
// and projected hull >= 0.85 over the four cameras, and >= 0.75 in every camera. The
// silhouette is taken inside the image of the capture volume: the rest of each image
// (ceiling lights, far walls) lies outside what any hull can explain.
TEST(Sensor, Utrecht4HullAgreesWithTheSilhouettes) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Dataset dataset =
      loadDataset(std::filesystem::path(HULLTRACK_SOURCE_DIR) / "tests/data/utrecht4.json");
  auto ctx = GpuContext::create({"", true});
  Sensor sensor(dataset.rig, VoxelGrid::fromBox(*dataset.volume_min, *dataset.volume_max, kOneInch),
                {}, ctx);
  DatasetReader reader(dataset);
  for (std::size_t c = 0; c < dataset.rig.size(); ++c)
    sensor.learnBackground(c, reader.emptyScene(c, 0));
  std::vector<cv::Mat> frames;
  ASSERT_TRUE(reader.read(0, frames));
  const SensorFrame& result = sensor.process(frames);
  double sum = 0;
  for (std::size_t c = 0; c < dataset.rig.size(); ++c) {
    const Camera& cam = dataset.rig.cameras[c];
    const cv::Mat hull = projectHull(result.voxels, kOneInch, cam);
    const double iou = maskIoU(hull, result.masks[c] & volumeFootprint(sensor.lut(), cam));
    std::printf("utrecht4 %s IoU %.3f inside the volume, %.3f over the whole image\n",
                cam.name.c_str(), iou, maskIoU(hull, result.masks[c]));
    EXPECT_GE(iou, 0.75) << dataset.rig.cameras[c].name;
    sum += iou;
  }
  std::printf("utrecht4 mean IoU %.3f, %zu voxels\n", sum / 4, result.voxels.size());
  EXPECT_GE(sum / 4, 0.85);
}

// What half resolution costs the hull on real footage at two-inch voxels: each hull
// projected into the full-resolution cameras and scored against the full-resolution
// silhouettes (inside the volume's image), at image scale 1 and 2. Printed for the
// README; the bound keeps s = 2 within 0.02 of s = 1.
TEST(Sensor, Utrecht4TwoInchHullAtHalfResolutionScoresAsAtFull) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Dataset dataset =
      loadDataset(std::filesystem::path(HULLTRACK_SOURCE_DIR) / "tests/data/utrecht4.json");
  const VoxelGrid grid = VoxelGrid::fromBox(*dataset.volume_min, *dataset.volume_max, kTwoInch);
  DatasetReader reader(dataset);
  std::vector<cv::Mat> frames;
  ASSERT_TRUE(reader.read(0, frames));
  std::vector<std::vector<cv::Mat>> empty;
  for (std::size_t c = 0; c < dataset.rig.size(); ++c) empty.push_back(reader.emptyScene(c, 0));
  double mean[2] = {0, 0};
  std::vector<cv::Mat> silhouettes, footprints;  // of the full-resolution sensor
  for (const int scale : {1, 2}) {
    SensorOptions options;
    options.image_scale = scale;
    Sensor sensor(dataset.rig, grid, options, nullptr);
    for (std::size_t c = 0; c < dataset.rig.size(); ++c) sensor.learnBackground(c, empty[c]);
    const SensorFrame& result = sensor.process(frames);
    if (scale == 1)
      for (std::size_t c = 0; c < dataset.rig.size(); ++c) {
        silhouettes.push_back(result.masks[c].clone());
        footprints.push_back(volumeFootprint(sensor.lut(), dataset.rig.cameras[c]));
      }
    for (std::size_t c = 0; c < dataset.rig.size(); ++c) {
      const cv::Mat hull = projectHull(result.voxels, kTwoInch, dataset.rig.cameras[c]);
      const double iou = maskIoU(hull, silhouettes[c] & footprints[c]);
      std::printf("utrecht4 two-inch scale %d %s IoU %.3f\n", scale,
                  dataset.rig.cameras[c].name.c_str(), iou);
      mean[scale - 1] += iou / double(dataset.rig.size());
    }
    std::printf("utrecht4 two-inch scale %d mean IoU %.3f, %zu voxels\n", scale, mean[scale - 1],
                result.voxels.size());
  }
  EXPECT_GE(mean[1], mean[0] - 0.02);
}

}  // namespace
}  // namespace hulltrack
