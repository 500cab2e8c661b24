#include "hulltrack/sensor.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <opencv2/core/utility.hpp>

#include "gpu/buffer.hpp"
#include "gpu/sequence.hpp"
#include "hulltrack/error.hpp"
#include "sensor/background_gpu.hpp"
#include "sensor/carve_gpu.hpp"
#include "sensor/reduce_blocks.hpp"
#include "sensor/selection.hpp"

namespace hulltrack {
namespace {

using detail::GroupRun;
using detail::RowSpan;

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
      upload_spans.push_back(detail::regionRowSpans(region(c), size));
      region_runs.push_back(detail::groupRuns(region(c), size));
      camera_region_pixels.push_back(regions.empty() ? std::size_t(size.area())
                                                     : std::size_t(cv::countNonZero(regions[c])));
      region_pixels += camera_region_pixels.back();
      if (options.follow_margin > 0) {
        motion_bounds.push_back(detail::imageMotionBound(rig.cameras[c]));
        follow_radius.push_back(detail::followRadius(motion_bounds.back(),
                                                     detail::nearestDepth(rig.cameras[c], grid),
                                                     options.follow_margin));
      }
    }
    selection.resize(rig.size());
    selection_spans.resize(rig.size());
    has_frame.assign(rig.size(), true);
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
    std::size_t present = 0;
    for (std::size_t c = 0; c < frames.size(); ++c) {
      const Camera& cam = input.cameras[c];
      if (!learnt[c]) throw Error("sensor: camera '" + cam.name + "' has no background model yet");
      if (frames[c].empty()) continue;  // dropped out (process()); some camera must have one
      ++present;
      if (frames[c].type() != CV_8UC3)
        throw Error("sensor: camera '" + cam.name + "' frame is not 8-bit BGR");
      if (frames[c].cols != cam.width || frames[c].rows != cam.height)
        throw Error("sensor: camera '" + cam.name + "' frame is " + std::to_string(frames[c].cols) +
                    "x" + std::to_string(frames[c].rows) + ", calibration says " +
                    std::to_string(cam.width) + "x" + std::to_string(cam.height));
    }
    if (present == 0) throw Error("sensor: no camera delivered a frame");
  }
  // This frame's cameras with a frame (process() sets them from the frames).
  void noteFrames(const std::vector<cv::Mat>& frames) {
    missing_any = false;
    for (std::size_t c = 0; c < frames.size(); ++c) {
      has_frame[c] = !frames[c].empty();
      missing_any |= !has_frame[c];
    }
  }
  // Camera c's mask all background: a camera without a frame this time.
  void clearMask(std::size_t c) {
    cv::Mat& mask = frame.masks[c];
    if (mask.empty()) mask.create(rig.cameras[c].height, rig.cameras[c].width, CV_8U);
    mask.setTo(0);
  }
  // The masks to carve from: a camera without a frame has none (it sees no voxel).
  const std::vector<cv::Mat>& carveMasks() {
    if (!missing_any) return frame.masks;
    carve_masks.resize(rig.size());
    for (std::size_t c = 0; c < rig.size(); ++c)
      carve_masks[c] = has_frame[c] ? frame.masks[c] : cv::Mat();
    return carve_masks;
  }

  // Camera c's frame reduced by the image scale into `out` (CV_8UC3 of the reduced
  // size), on this frame's spans only (detail::reduceSpans).
  void reduceInto(std::size_t c, const cv::Mat& frame, cv::Mat& out) const {
    detail::reduceSpans(frame, classifiedSpans(c), scale, out);
  }
  // Camera c's pixels this frame reduces and classifies, as row spans.
  const std::vector<RowSpan>& classifiedSpans(std::size_t c) const {
    return follows ? selection_spans[c] : upload_spans[c];
  }
  // The rectangle around the pixels camera c classifies this frame, which holds every
  // foreground pixel of its mask: cleanupSilhouette need search only there for the
  // foreground (on a followed frame, the window about the last silhouettes).
  cv::Rect classifiedBounds(std::size_t c) const {
    const std::vector<RowSpan>& spans = classifiedSpans(c);
    if (spans.empty()) return cv::Rect();  // the whole mask
    int x0 = spans.front().x0, x1 = spans.front().x1, y0 = spans.front().y, y1 = y0;
    for (const RowSpan& span : spans) {
      x0 = std::min(x0, span.x0), x1 = std::max(x1, span.x1);
      y0 = std::min(y0, span.y), y1 = std::max(y1, span.y);
    }
    return cv::Rect(x0, y0, x1 - x0, y1 - y0 + 1);
  }
  // The frames reduced by the image scale (sharing the caller's images at scale 1): both
  // twins read these, so they see the same pixels.
  // The cameras in parallel: at s = 2 the four reductions are a tenth of the frame.
  const std::vector<cv::Mat>& reduce(const std::vector<cv::Mat>& frames) {
    if (scale == 1) return frames;
    forEachCamera(frames.size(), [&](std::size_t c) {
      if (!has_frame[c]) return;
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
  // A camera without a frame classifies nothing (its selection is empty); one whose last
  // frame was missing has an empty last silhouette, so it is classified whole.
  void chooseSelection() {
    follows = false;
    frame.classified_pixels = region_pixels;
    if (missing_any)
      for (std::size_t c = 0; c < rig.size(); ++c)
        if (!has_frame[c]) frame.classified_pixels -= camera_region_pixels[c];
    if (follow_radius.empty() || !have_previous || updatesModels()) return;
    std::size_t pixels = 0;
    for (std::size_t c = 0; c < rig.size(); ++c) {
      if (!has_frame[c]) {
        selection[c].clear();
        selection_spans[c].clear();
        continue;
      }
      const int r = followRadius(c);
      if (r < 0) return;
      const cv::Mat& mask = frame.masks[c];
      // Who left this camera's view may come back anywhere.
      if (!detail::followSilhouette(mask, upload_spans[c], region_runs[c], r, follow_scratch,
                                    selection[c]))
        return;
      detail::runSpans(selection[c], mask.cols, mask.total(), selection_spans[c]);
      for (const RowSpan& span : selection_spans[c]) pixels += std::size_t(span.x1 - span.x0);
    }
    follows = true;
    frame.classified_pixels = pixels;
  }

  // How far camera c's image of the person can move in a frame: that of a point of the
  // last frame's hull, which holds the person, when it has voxels; of a point of the
  // volume otherwise (and never more). The person stands about the volume's middle, so
  // the hull's nearest point is farther from each camera than the volume's: on the
  // standard scene camera 1's radius is 17.7 px on average, the volume's 30
  // (Sensor.FollowingTheSilhouettesKeepsTheStandardScenesHull). A part of the person the
  // hull lost, through a hole in some silhouette, and nearer a camera than the rest, is
  // found again on the next update frame, like a limb that moved past the margin.
  int followRadius(std::size_t c) const {
    const int volume = follow_radius[c];
    if (volume < 0 || frame.voxels.size() == 0) return volume;
    const int hull = detail::followRadius(
        motion_bounds[c], detail::nearestDepth(rig.cameras[c], frame.voxels, lut.grid().voxel_size),
        options.follow_margin);
    return hull < 0 ? volume : std::min(volume, hull);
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
  // Per camera its region's row spans (detail::regionRowSpans). No stage reads a pixel
  // outside the region, so the frames are reduced and uploaded there only. (On the bench
  // rig each row's region is one run, so the spans are the region, 46 % of the image:
  // Sensor.VolumeRegionsKeepTheHullAndSkipTheRest.)
  std::vector<std::vector<RowSpan>> upload_spans;
  // Per camera its region's groups of 4 pixels (every group without a region), and the
  // pixels they hold over all cameras.
  std::vector<std::vector<GroupRun>> region_runs;
  std::size_t region_pixels = 0;
  std::vector<std::size_t> camera_region_pixels;  // per camera, its share of region_pixels
  // Per camera detail::followRadius() over the volume (-1: no bound) and the bound it
  // comes from; empty when follow_margin is 0.
  std::vector<int> follow_radius;
  std::vector<detail::ImageMotionBound> motion_bounds;
  bool have_previous = false;  // frame holds a processed frame's silhouettes
  // This frame's choice (chooseSelection; frame.classified_pixels counts it): whether it
  // classifies only `selection` (per camera; its pixels as row spans) or the whole region.
  bool follows = false;
  std::vector<std::vector<GroupRun>> selection;
  std::vector<std::vector<RowSpan>> selection_spans;
  detail::FollowScratch follow_scratch;
  std::vector<cv::Mat> reduced;  // per camera, the last frame reduced
  // This frame's cameras with a frame, and whether any has none (noteFrames).
  std::vector<bool> has_frame;
  bool missing_any = false;
  std::vector<cv::Mat> carve_masks;  // carveMasks()' headers, where a camera has no frame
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
    for (std::size_t c = 0; c < rig.size(); ++c) {
      if (has_frame[c])
        models[c].classify(frames[c], frame.masks[c], follows ? selectionMask(c) : region(c),
                           update);
      else
        clearMask(c);  // the model is left as it is
    }
    times.background_ms = msSince(t);
    if (options.cleanup_enabled)
      forEachCamera(rig.size(), [&](std::size_t c) {
        if (has_frame[c])
          cleanupSilhouette(frame.masks[c], options.cleanup, region(c), classifiedBounds(c));
      });
    times.cleanup_ms = msSince(t);
    carveHull(lut, carveMasks(), frame.voxels);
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
      if (!has_frame[c]) return;
      cv::Mat into(rig.cameras[c].height, rig.cameras[c].width, CV_8UC3,
                   upload.as<uint8_t>() + background.frameOffset(c));
      reduceInto(c, input_frames[c], into);
    });
    upload.flushHostWrites();
    times.upload_ms = msSince(t);
    if (!recorded) recordSequences();
    if (follows || missing_any) {
      // Following: the masks still hold the last frame's silhouettes, whose every
      // foreground pixel (the holes cleanup filled included) lies in this selection: it
      // is rewritten. A camera without a frame has no groups here, so its model is not
      // updated (an update frame updates the others' over their whole regions).
      if (!follows)
        for (std::size_t c = 0; c < rig.size(); ++c) {
          if (has_frame[c])
            selection[c] = region_runs[c];
          else
            selection[c].clear();
        }
      selected.begin();
      if (device_frames) {
        selected.copy(upload, *device_frames, upload.size());
        selected.barrier();
      }
      background.recordSelected(selected, device_frames ? *device_frames : upload, masks, selection,
                                !follows && updatesModels());
      selected.end();
      selected.run();
    } else {
      (updatesModels() ? first : first_classify_only).run();
    }
    masks.invalidateForHostReads();
    if (missing_any) {
      for (std::size_t c = 0; c < rig.size(); ++c)
        if (!has_frame[c]) clearMask(c);
      masks.flushHostWrites();
    }
    times.background_ms = msSince(t);
    if (options.cleanup_enabled) {
      forEachCamera(rig.size(), [&](std::size_t c) {
        if (has_frame[c])
          cleanupSilhouette(frame.masks[c], options.cleanup, region(c), classifiedBounds(c));
      });
      masks.flushHostWrites();
    }
    times.cleanup_ms = msSince(t);
    carve.setMasks(carveMasks());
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
  impl_->noteFrames(frames);
  impl_->process(frames);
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
