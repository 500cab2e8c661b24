#include "hulltrack/sensor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstring>
#include <Eigen/LU>
#include <opencv2/core/utility.hpp>

#include "gpu/buffer.hpp"
#include "gpu/sequence.hpp"
#include "hulltrack/error.hpp"
#include "sensor/background_gpu.hpp"
#include "sensor/carve_gpu.hpp"
#include "sensor/reduce_blocks.hpp"

namespace hulltrack {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point& t) {
  const auto now = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - t).count();
  t = now;
  return ms;
}

// The pixels of camera `c` whose silhouette a voxel can need: the image of the capture
// volume and every LUT pixel (a voxel centre rounds to a pixel that the footprint's
// rounded polygons may miss by one), widened to whole groups of 4 pixels in row-major
// order, the unit of the GPU background stage, so that both twins classify the same
// pixels.
cv::Mat sensorRegion(const VoxelLut& lut, const VoxelList& surface, const Camera& camera,
                     std::size_t c) {
  // volumeFootprint(lut, camera), from the surface found once for all cameras
  cv::Mat region = projectHull(surface, lut.grid().voxel_size, camera);
  const std::size_t k = lut.candidates().size();
  const uint32_t* pixels = lut.pixels().data() + c * k;
  for (std::size_t j = 0; j < k; ++j)
    if (pixels[j] != VoxelLut::kNotSeen) region.data[pixels[j]] = 255;
  detail::widenToPixelGroups(region);
  return region;
}

// One row of a camera's reduced image that the frames are reduced and uploaded on:
// pixels [x0, x1) of row y, in reduced pixels.
struct RowSpan {
  int y, x0, x1;
};

// The spans covering `region` (a mask at the reduced size; empty: the whole image), one
// per row that has a pixel of it, from its first pixel to its last. No stage reads a
// pixel outside the region, so the frames are reduced and uploaded there only. (On the
// bench rig each row's region is one run, so the spans are the region, 46 % of the
// image: Sensor.VolumeRegionsKeepTheHullAndSkipTheRest.)
std::vector<RowSpan> uploadSpans(const cv::Mat& region, cv::Size reduced) {
  std::vector<RowSpan> spans;
  for (int y = 0; y < reduced.height; ++y) {
    if (region.empty()) {
      spans.push_back({y, 0, reduced.width});
      continue;
    }
    const uint8_t* row = region.ptr<uint8_t>(y);
    int x0 = 0, x1 = reduced.width;
    while (x0 < x1 && !row[x0]) ++x0;
    while (x1 > x0 && !row[x1 - 1]) --x1;
    if (x0 < x1) spans.push_back({y, x0, x1});
  }
  return spans;
}

// Camera `c`'s groups of 4 pixels that hold a pixel of `region` (empty: every group of
// an image of `size`), as runs.
std::vector<detail::GroupRun> groupRuns(const cv::Mat& region, cv::Size size) {
  const std::size_t area = std::size_t(size.area()), groups = (area + 3) / 4;
  if (region.empty()) return {{0, groups}};
  std::vector<detail::GroupRun> runs;
  for (std::size_t g = 0; g < groups; ++g) {
    bool any = false;
    for (std::size_t p = 4 * g; p < std::min(4 * g + 4, area); ++p) any = any || region.data[p];
    if (!any) continue;
    if (!runs.empty() && runs.back().end == g)
      ++runs.back().end;
    else
      runs.push_back({g, g + 1});
  }
  return runs;
}

// The pixels of `runs` (groups of an image `width` wide of `area` pixels) as row spans.
std::vector<RowSpan> runSpans(const std::vector<detail::GroupRun>& runs, int width,
                              std::size_t area) {
  std::vector<RowSpan> spans;
  for (const detail::GroupRun& run : runs) {
    const std::size_t p0 = 4 * run.first, p1 = std::min(4 * run.end, area);
    for (std::size_t p = p0; p < p1;) {
      const int y = int(p / std::size_t(width));
      const std::size_t row_end = std::min(p1, std::size_t(y + 1) * std::size_t(width));
      spans.push_back({y, int(p % std::size_t(width)), int(row_end - std::size_t(y) * width)});
      p = row_end;
    }
  }
  return spans;
}

// How far, in pixels, the image of a point of `grid`'s box in `camera` can move when the
// point moves `margin` metres; -1 when the box comes so near the camera that no bound is
// useful. A point at depth z and normalised image x / z moving by d moves its normalised
// image by (d_x - (x / z) d_z) / (z + d_z), at most margin sqrt(1 + t^2) / (z - margin),
// with t the largest |x / z| in the image; the distortion stretches that by at most its
// largest singular value, sampled over the image (with 5 % to spare between samples).
// The box's nearest depth is at a corner (depth is linear in the point).
int followRadius(const Camera& camera, const VoxelGrid& grid, double margin) {
  const Eigen::Vector3d size(grid.nx * grid.voxel_size, grid.ny * grid.voxel_size,
                             grid.nz * grid.voxel_size);
  double z_min = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner =
        grid.origin + Eigen::Vector3d(k & 1 ? size.x() : 0, k & 2 ? size.y() : 0, k & 4 ? size.z() : 0);
    z_min = std::min(z_min, camera.toCamera(corner).z());
  }
  if (!(z_min > 2 * margin)) return -1;
  double t = 0, stretch = 0;
  constexpr int kSamples = 9;
  constexpr double h = 1e-5;  // normalised units, for the distortion's Jacobian
  for (int i = 0; i < kSamples; ++i)
    for (int j = 0; j < kSamples; ++j) {
      const double u = (camera.width - 1) * double(i) / (kSamples - 1);
      const double v = (camera.height - 1) * double(j) / (kSamples - 1);
      const Eigen::Vector2d n =
          camera.undistort({(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy});
      t = std::max({t, std::abs(n.x()), std::abs(n.y())});
      Eigen::Matrix2d jac;
      jac.col(0) = (camera.distort(n + Eigen::Vector2d(h, 0)) - camera.distort(n - Eigen::Vector2d(h, 0))) / (2 * h);
      jac.col(1) = (camera.distort(n + Eigen::Vector2d(0, h)) - camera.distort(n - Eigen::Vector2d(0, h))) / (2 * h);
      jac.row(0) *= camera.fx;
      jac.row(1) *= camera.fy;
      // The largest singular value of a 2 x 2 matrix, from the eigenvalues of J^T J.
      const Eigen::Matrix2d g = jac.transpose() * jac;
      const double mean = 0.5 * g.trace(), gap = std::sqrt(std::max(0.0, mean * mean - g.determinant()));
      stretch = std::max(stretch, std::sqrt(mean + gap));
    }
  const double r = 1.05 * stretch * margin * std::sqrt(1 + t * t) / (z_min - margin);
  if (!(r < std::max(camera.width, camera.height))) return -1;
  return int(std::ceil(r)) + 1;  // + 1: a pixel is where the point's image rounds to
}

// The first and last non-zero byte of [from, to) of `row`, 8 bytes at a time where it
// can (most of a mask row is background); first = to when there is none.
std::pair<int, int> nonZeroExtent(const uint8_t* row, int from, int to) {
  auto zeroWord = [&](int x) {
    uint64_t w;
    std::memcpy(&w, row + x, 8);
    return w == 0;
  };
  int first = from;
  while (first + 8 <= to && zeroWord(first)) first += 8;
  while (first < to && !row[first]) ++first;
  if (first == to) return {to, to};
  int last = to;
  while (last - 8 > first && zeroWord(last - 8)) last -= 8;
  while (!row[last - 1]) --last;
  return {first, last - 1};
}

// Each row's extent widened over the rows within `r` of it: the least first and the
// greatest last among them (an empty extent is {INT_MAX, -1}). Van Herk / Gil-Werman:
// running extremes within blocks of 2r + 1 rows, forwards and backwards, so that each
// window is one block's tail and the next block's head, whatever r is.
std::vector<std::pair<int, int>> widenOverRows(const std::vector<std::pair<int, int>>& extent,
                                               int r) {
  const int n = int(extent.size()), w = 2 * r + 1;
  const int padded = (n + 2 * r + w - 1) / w * w;  // r empty rows each side, whole blocks
  const std::pair<int, int> none{std::numeric_limits<int>::max(), -1};
  auto join = [](std::pair<int, int> a, std::pair<int, int> b) {
    return std::pair<int, int>{std::min(a.first, b.first), std::max(a.second, b.second)};
  };
  std::vector<std::pair<int, int>> head(std::size_t(padded), none), tail(std::size_t(padded), none);
  for (int i = 0; i < padded; ++i) {
    const int y = i - r;
    const std::pair<int, int> e = y >= 0 && y < n ? extent[std::size_t(y)] : none;
    head[std::size_t(i)] = i % w == 0 ? e : join(head[std::size_t(i - 1)], e);
  }
  for (int i = padded - 1; i >= 0; --i) {
    const int y = i - r;
    const std::pair<int, int> e = y >= 0 && y < n ? extent[std::size_t(y)] : none;
    tail[std::size_t(i)] = i % w == w - 1 ? e : join(tail[std::size_t(i + 1)], e);
  }
  // Row y's window is padded rows [y, y + 2r].
  std::vector<std::pair<int, int>> out(static_cast<std::size_t>(n));
  for (int y = 0; y < n; ++y) out[std::size_t(y)] = join(tail[std::size_t(y)], head[std::size_t(y + 2 * r)]);
  return out;
}

}  // namespace

bool SensorOptions::isValid(std::string* why) const {
  std::string inner;
  if (!background.isValid(&inner)) {
    if (why) *why = "background: " + inner;
    return false;
  }
  if (!cleanup.isValid(&inner)) {
    if (why) *why = "cleanup: " + inner;
    return false;
  }
  if (min_cameras < 0) {
    if (why) *why = "min_cameras must be >= 0 (0 = all cameras)";
    return false;
  }
  if (!(follow_margin >= 0) || !std::isfinite(follow_margin)) {
    if (why) *why = "follow_margin must be a finite number of metres >= 0 (0 = off)";
    return false;
  }
  if (image_scale != kAutoImageScale && !isImageScale(image_scale)) {
    if (why)
      *why =
          "image_scale must be 1, 2, 4 or kAutoImageScale (0), got " + std::to_string(image_scale);
    return false;
  }
  return true;
}

namespace {

// The scale a sensor runs at: the option, or chooseImageScale()'s for auto.
int resolveScale(const Rig& rig, const VoxelGrid& grid, int option) {
  return option == kAutoImageScale ? chooseImageScale(rig, grid) : option;
}

// The options a sensor at `scale` runs with: cleanup areas in its own pixels.
SensorOptions atScale(SensorOptions o, int scale) {
  o.image_scale = scale;
  o.cleanup = scaleCleanup(o.cleanup, scale);
  return o;
}

}  // namespace

struct Sensor::Impl {
  // `r` is valid (Sensor's constructor checks it before choosing the scale).
  Impl(const Rig& r, const VoxelGrid& grid, int s, const SensorOptions& o,
       std::shared_ptr<GpuContext> g)
      : input(r),
        scale(s),
        rig(scaleRig(r, s)),
        options(atScale(o, s)),
        lut(rig, grid, o.min_cameras),
        gpu(std::move(g)),
        learnt(r.size(), false),
        reduced(r.size()) {
    if (options.restrict_to_volume) {
      const VoxelList surface = volumeSurface(lut);  // the same for every camera
      for (std::size_t c = 0; c < rig.size(); ++c)
        regions.push_back(sensorRegion(lut, surface, rig.cameras[c], c));
    }
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const cv::Size size(rig.cameras[c].width, rig.cameras[c].height);
      upload_spans.push_back(uploadSpans(region(c), size));
      region_runs.push_back(groupRuns(region(c), size));
      region_pixels += regions.empty() ? std::size_t(size.area())
                                       : std::size_t(cv::countNonZero(regions[c]));
      if (options.follow_margin > 0)
        follow_radius.push_back(followRadius(rig.cameras[c], grid, options.follow_margin));
    }
    selection.resize(rig.size());
    selection_spans.resize(rig.size());
  }
  // Camera c's region, or an empty Mat (every pixel) when the option is off.
  cv::Mat region(std::size_t c) const { return regions.empty() ? cv::Mat() : regions[c]; }
  virtual ~Impl() = default;
  virtual void learn(std::size_t camera, const std::vector<cv::Mat>& frames) = 0;
  virtual void process(const std::vector<cv::Mat>& frames) = 0;

  void checkFrames(const std::vector<cv::Mat>& frames) const {
    if (frames.size() != input.size())
      throw Error("sensor: got " + std::to_string(frames.size()) + " frames for a rig of " +
                  std::to_string(input.size()) + " cameras");
    for (std::size_t c = 0; c < frames.size(); ++c) {
      const Camera& cam = input.cameras[c];
      if (frames[c].empty()) throw Error("sensor: camera '" + cam.name + "' delivered no frame");
      if (frames[c].type() != CV_8UC3)
        throw Error("sensor: camera '" + cam.name + "' frame is not 8-bit BGR");
      if (frames[c].cols != cam.width || frames[c].rows != cam.height)
        throw Error("sensor: camera '" + cam.name + "' frame is " + std::to_string(frames[c].cols) +
                    "x" + std::to_string(frames[c].rows) + ", calibration says " +
                    std::to_string(cam.width) + "x" + std::to_string(cam.height));
      if (!learnt[c]) throw Error("sensor: camera '" + cam.name + "' has no background model yet");
    }
  }

  // Camera c's frame reduced by the image scale into `out` (CV_8UC3 of the reduced
  // size), on its upload spans only: the pixels outside are left as they are. Reducing
  // a span of whole blocks gives the same pixels as reducing the whole image (each
  // reduced pixel is the mean of its own block, reduceImage's arithmetic).
  void reduceInto(std::size_t c, const cv::Mat& frame, cv::Mat& out) const {
    for (const RowSpan& span : follows ? selection_spans[c] : upload_spans[c]) {
      const int width = span.x1 - span.x0;
      uint8_t* into = out.ptr<uint8_t>(span.y) + 3 * span.x0;
      if (scale == 1) {
        std::memcpy(into, frame.ptr<uint8_t>(span.y) + 3 * span.x0, std::size_t(width) * 3);
      } else if (scale == 2) {
        // Bounded by the input row's end, not the span's: the vector path reads a few
        // bytes past a block.
        const std::size_t first = std::size_t(span.x0) * 6;
        detail::reduceBgrBlocks2(frame.ptr<uint8_t>(2 * span.y) + first,
                                 frame.ptr<uint8_t>(2 * span.y + 1) + first,
                                 std::size_t(frame.cols) * 3 - first, width, into);
      } else {
        cv::Mat row(1, width, CV_8UC3, into);
        reduceImage(frame(cv::Rect(span.x0 * scale, span.y * scale, width * scale, scale)), scale,
                    row);
      }
    }
  }
  // The frames reduced by the image scale (sharing the caller's images at scale 1): both
  // twins read these, so they see the same pixels.
  // The cameras in parallel: at s = 2 the four reductions are a tenth of the frame.
  const std::vector<cv::Mat>& reduce(const std::vector<cv::Mat>& frames) {
    if (scale == 1) return frames;
    forEachCamera(frames.size(), [&](std::size_t c) {
      reduced[c].create(rig.cameras[c].height, rig.cameras[c].width, CV_8UC3);
      reduceInto(c, frames[c], reduced[c]);
    });
    return reduced;
  }
  template <typename F>
  static void forEachCamera(std::size_t count, F&& f) {
    cv::parallel_for_(cv::Range(0, int(count)), [&](const cv::Range& r) {
      for (int c = r.start; c < r.end; ++c) f(std::size_t(c));
    });
  }

  // Whether this frame updates the background models: one cadence for every camera,
  // counted from the last learnt background, the same for both twins.
  bool updatesModels() const { return options.background.updatesOn(frames_since_learn); }

  // Chooses the pixels this frame classifies (SensorOptions::follow_margin), for both
  // twins alike: on an update frame, or when a camera's last silhouette is empty or no
  // bound holds for it, the whole region (follows = false); otherwise, per camera, each
  // row's region pixels from its first foreground pixel in the rows within the radius to
  // its last, widened by the radius. frame.masks still hold the last frame's silhouettes.
  void chooseSelection() {
    follows = false;
    classified_pixels = region_pixels;
    if (follow_radius.empty() || !have_previous || updatesModels()) return;
    std::size_t pixels = 0;
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const int r = follow_radius[c];
      if (r < 0) return;
      const cv::Mat& mask = frame.masks[c];
      const int width = mask.cols, height = mask.rows;
      // Each row's foreground extent (first > last: none); nothing outside the region is
      // ever foreground, so the region's spans are all there is to look at.
      std::vector<std::pair<int, int>> extent(std::size_t(height),
                                              {std::numeric_limits<int>::max(), -1});
      bool any = false;
      for (const RowSpan& span : upload_spans[c]) {
        const auto e = nonZeroExtent(mask.ptr<uint8_t>(span.y), span.x0, span.x1);
        if (e.first == span.x1) continue;
        extent[std::size_t(span.y)] = e;
        any = true;
      }
      if (!any) return;  // who left this camera's view may come back anywhere
      std::vector<detail::GroupRun>& runs = selection[c];
      runs.clear();
      const std::vector<detail::GroupRun>& region = region_runs[c];
      const std::vector<std::pair<int, int>> window = widenOverRows(extent, r);
      std::size_t k = 0;  // the first region run that may meet this row's groups
      for (int y = 0; y < height; ++y) {
        const auto [a, b] = window[std::size_t(y)];
        if (a > b) continue;
        const std::size_t row = std::size_t(y) * std::size_t(width);
        const std::size_t g0 = (row + std::size_t(std::max(0, a - r))) / 4;
        const std::size_t g1 = (row + std::size_t(std::min(width - 1, b + r)) + 1 + 3) / 4;
        while (k < region.size() && region[k].end <= g0) ++k;
        for (std::size_t j = k; j < region.size() && region[j].first < g1; ++j) {
          const detail::GroupRun run{std::max(region[j].first, g0), std::min(region[j].end, g1)};
          if (!runs.empty() && runs.back().end >= run.first)
            runs.back().end = std::max(runs.back().end, run.end);
          else
            runs.push_back(run);
        }
      }
      const std::size_t area = std::size_t(mask.total());
      selection_spans[c] = runSpans(runs, width, area);
      for (const RowSpan& span : selection_spans[c]) pixels += std::size_t(span.x1 - span.x0);
    }
    follows = true;
    classified_pixels = pixels;
  }

  Rig input;  // the cameras the frames come from
  int scale;
  Rig rig;                // `input` at 1/scale: the masks', LUT's and regions' cameras
  SensorOptions options;  // cleanup areas at the sensor's scale
  VoxelLut lut;
  std::shared_ptr<GpuContext> gpu;
  std::vector<bool> learnt;
  std::size_t frames_since_learn = 0;  // frames processed since a camera last learnt
  std::vector<cv::Mat> regions;        // per camera; empty when restrict_to_volume is off
  std::vector<std::vector<RowSpan>> upload_spans;  // per camera (uploadSpans)
  // Per camera its region's groups of 4 pixels (every group without a region), and the
  // pixels they hold over all cameras.
  std::vector<std::vector<detail::GroupRun>> region_runs;
  std::size_t region_pixels = 0;
  // Per camera followRadius() (-1: no bound); empty when follow_margin is 0.
  std::vector<int> follow_radius;
  bool have_previous = false;  // frame holds a processed frame's silhouettes
  // This frame's choice (chooseSelection): whether it classifies only `selection` (per
  // camera; its pixels as row spans) or the whole region, and how many pixels.
  bool follows = false;
  std::vector<std::vector<detail::GroupRun>> selection;
  std::vector<std::vector<RowSpan>> selection_spans;
  std::size_t classified_pixels = 0;
  std::vector<cv::Mat> reduced;        // per camera, the last frame reduced
  SensorFrame frame;
};

namespace {

// The CPU twins, stage by stage.
struct CpuSensor final : Sensor::Impl {
  using Impl::Impl;
  void learn(std::size_t camera, const std::vector<cv::Mat>& frames) override {
    if (models.empty()) models.assign(rig.size(), BackgroundModel(options.background));
    models[camera].learn(frames);
  }
  void process(const std::vector<cv::Mat>& input_frames) override {
    auto t = Clock::now();
    const auto start = t;
    SensorTimings& times = frame.timings;
    chooseSelection();
    // Only the reduction: the twins read the host images.
    const std::vector<cv::Mat>& frames = reduce(input_frames);
    times.upload_ms = msSince(t);
    frame.masks.resize(rig.size());
    const bool update = updatesModels();
    for (std::size_t c = 0; c < rig.size(); ++c)
      models[c].classify(frames[c], frame.masks[c], follows ? selectionMask(c) : region(c),
                         update);
    times.background_ms = msSince(t);
    if (options.cleanup_enabled)
      forEachCamera(rig.size(), [&](std::size_t c) {
        cleanupSilhouette(frame.masks[c], options.cleanup, region(c));
      });
    times.cleanup_ms = msSince(t);
    carveHull(lut, frame.masks, frame.voxels);
    times.carve_ms = msSince(t);
    times.readback_ms = 0;
    times.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  }
  // This frame's selection of camera c as a region for BackgroundModel::classify.
  const cv::Mat& selectionMask(std::size_t c) {
    if (selection_masks.empty()) selection_masks.resize(rig.size());
    cv::Mat& m = selection_masks[c];
    m.create(rig.cameras[c].height, rig.cameras[c].width, CV_8U);
    m.setTo(0);
    for (const RowSpan& span : selection_spans[c])
      std::memset(m.ptr<uint8_t>(span.y) + span.x0, 255, std::size_t(span.x1 - span.x0));
    return m;
  }
  std::vector<BackgroundModel> models;
  std::vector<cv::Mat> selection_masks;
};

// The Vulkan path: two recorded sequences, upload + background, then carving; between
// them the host cleans the masks (when enabled).
struct GpuSensor final : Sensor::Impl {
  GpuSensor(const Rig& r, const VoxelGrid& g, int s, const SensorOptions& o,
            std::shared_ptr<GpuContext> ctx)
      : Impl(r, g, s, o, std::move(ctx)),
        background(*gpu, imageSizes(rig), o.background),
        carve(*gpu, lut),
        upload(*gpu, background.frameBytes(), gpu::MemoryUse::Upload),
        masks(*gpu, background.maskBytes(), gpu::MemoryUse::Readback),
        first(*gpu),
        first_classify_only(*gpu),
        second(*gpu),
        selected(*gpu) {
    // Where the upload memory is not device-local (a discrete GPU), the frames are
    // copied into device memory as an explicit operation of their own.
    if (!upload.deviceLocal())
      device_frames =
          std::make_unique<gpu::Buffer>(*gpu, background.frameBytes(), gpu::MemoryUse::DeviceOnly);
    // Pixels outside the regions are never written by the background stage: they must
    // start as background.
    std::memset(masks.mapped(), 0, masks.size());
    masks.flushHostWrites();
    for (std::size_t c = 0; c < regions.size(); ++c) background.setRegion(c, regions[c]);
    // The masks the frames return view the mapped memory the stage writes.
    for (std::size_t c = 0; c < rig.size(); ++c)
      frame.masks.emplace_back(rig.cameras[c].height, rig.cameras[c].width, CV_8U,
                               masks.as<uint8_t>() + background.maskOffset(c));
  }

  // Recorded once, on the first frame: the background stage records only once every
  // camera has a model.
  void recordSequences() {
    const gpu::Buffer& frames = device_frames ? *device_frames : upload;
    for (bool update : {true, false}) {
      gpu::Sequence& seq = update ? first : first_classify_only;
      seq.begin();
      if (device_frames) {
        seq.copy(upload, *device_frames, upload.size());
        seq.barrier();
      }
      background.record(seq, frames, masks, update);  // ends with a barrier
      seq.end();
    }
    second.begin();
    carve.record(second);
    second.end();
    recorded = true;
  }

  static std::vector<cv::Size> imageSizes(const Rig& r) {
    std::vector<cv::Size> s;
    for (const Camera& c : r.cameras) s.emplace_back(c.width, c.height);
    return s;
  }

  void learn(std::size_t camera, const std::vector<cv::Mat>& frames) override {
    background.learn(camera, frames);
  }

  void process(const std::vector<cv::Mat>& input_frames) override {
    auto t = Clock::now();
    const auto start = t;
    SensorTimings& times = frame.timings;
    chooseSelection();
    // Straight into the upload memory: reduced there, or copied at full resolution.
    forEachCamera(rig.size(), [&](std::size_t c) {
      cv::Mat into(rig.cameras[c].height, rig.cameras[c].width, CV_8UC3,
                   upload.as<uint8_t>() + background.frameOffset(c));
      reduceInto(c, input_frames[c], into);
    });
    upload.flushHostWrites();
    times.upload_ms = msSince(t);
    if (!recorded) recordSequences();
    if (follows) {
      // The masks still hold the last frame's silhouettes, whose every foreground pixel
      // (the holes cleanup filled included) lies in this selection: it is rewritten.
      selected.begin();
      if (device_frames) {
        selected.copy(upload, *device_frames, upload.size());
        selected.barrier();
      }
      background.recordSelected(selected, device_frames ? *device_frames : upload, masks,
                                selection);
      selected.end();
      selected.run();
    } else {
      (updatesModels() ? first : first_classify_only).run();
    }
    masks.invalidateForHostReads();
    times.background_ms = msSince(t);
    if (options.cleanup_enabled) {
      forEachCamera(rig.size(), [&](std::size_t c) {
        cleanupSilhouette(frame.masks[c], options.cleanup, region(c));
      });
      masks.flushHostWrites();
    }
    times.cleanup_ms = msSince(t);
    carve.setMasks(frame.masks);
    second.run();
    times.carve_ms = msSince(t);
    carve.read(frame.voxels);
    times.readback_ms = msSince(t);
    times.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  }

  detail::GpuBackgroundStage background;
  detail::GpuCarveStage carve;
  gpu::Buffer upload, masks;
  std::unique_ptr<gpu::Buffer> device_frames;
  // Upload + background with the models' update, the same without it, and carving;
  // upload + background of a selection, recorded again on each frame that follows.
  gpu::Sequence first, first_classify_only, second, selected;
  bool recorded = false;
};

}  // namespace

Sensor::Sensor(const Rig& rig, const VoxelGrid& grid, const SensorOptions& options,
               std::shared_ptr<GpuContext> gpu) {
  std::string why;
  if (!options.isValid(&why)) throw Error("sensor options: " + why);
  rig.validate();
  const int scale = resolveScale(rig, grid, options.image_scale);
  if (gpu)
    impl_ = std::make_unique<GpuSensor>(rig, grid, scale, options, std::move(gpu));
  else
    impl_ = std::make_unique<CpuSensor>(rig, grid, scale, options, nullptr);
}

Sensor::~Sensor() = default;

void Sensor::learnBackground(std::size_t camera, const std::vector<cv::Mat>& empty_frames) {
  if (camera >= impl_->rig.size())
    throw Error("sensor: no camera " + std::to_string(camera) + " in a rig of " +
                std::to_string(impl_->rig.size()));
  const Camera& cam = impl_->input.cameras[camera];
  std::vector<cv::Mat> reduced(empty_frames.size());
  for (std::size_t k = 0; k < empty_frames.size(); ++k) {
    const cv::Mat& f = empty_frames[k];
    if (f.cols != cam.width || f.rows != cam.height)
      throw Error("sensor: empty-scene frame of camera '" + cam.name + "' is " +
                  std::to_string(f.cols) + "x" + std::to_string(f.rows) + ", calibration says " +
                  std::to_string(cam.width) + "x" + std::to_string(cam.height));
    reduceImage(f, impl_->scale, reduced[k]);
  }
  impl_->learn(camera, reduced);
  impl_->learnt[camera] = true;
  impl_->frames_since_learn = 0;
}

const SensorFrame& Sensor::process(const std::vector<cv::Mat>& frames) {
  impl_->checkFrames(frames);
  impl_->process(frames);
  impl_->frame.classified_pixels = impl_->classified_pixels;
  impl_->have_previous = true;
  ++impl_->frames_since_learn;
  return impl_->frame;
}

bool Sensor::usesGpu() const { return impl_->gpu != nullptr; }
std::string Sensor::deviceName() const {
  return impl_->gpu ? impl_->gpu->device().name : std::string("cpu");
}
const VoxelLut& Sensor::lut() const { return impl_->lut; }
const Rig& Sensor::rig() const { return impl_->rig; }
const Rig& Sensor::inputRig() const { return impl_->input; }
int Sensor::imageScale() const { return impl_->scale; }
const std::vector<cv::Mat>& Sensor::regions() const { return impl_->regions; }
std::size_t Sensor::regionPixels() const { return impl_->region_pixels; }

}  // namespace hulltrack
