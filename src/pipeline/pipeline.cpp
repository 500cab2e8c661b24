// The end-to-end pipeline: sources, acquisition scan, tracking loop, results.
#include "hulltrack/pipeline.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <optional>

#include "hulltrack/dataset_reader.hpp"
#include "hulltrack/error.hpp"
#include "pipeline/worker.hpp"

namespace hulltrack {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

class DatasetSource final : public PipelineSource {
 public:
  explicit DatasetSource(const Dataset& dataset) : dataset_(dataset), reader_(dataset_) {}
  const Rig& rig() const override { return dataset_.rig; }
  int frameCount() const override { return reader_.frameCount(); }
  double fps() const override { return dataset_.fps; }
  std::vector<cv::Mat> emptyScene(std::size_t camera, int max_frames) override {
    return reader_.emptyScene(camera, max_frames);
  }
  bool read(int index, std::vector<cv::Mat>& frames, std::vector<std::string>& missing) override {
    return reader_.read(index, frames, missing);
  }

 private:
  Dataset dataset_;  // declared before reader_, which keeps a reference to it
  DatasetReader reader_;
};

class SceneSource final : public PipelineSource {
 public:
  explicit SceneSource(const SyntheticScene& scene) : scene_(scene) {}
  const Rig& rig() const override { return scene_.rig(); }
  int frameCount() const override { return scene_.frameCount(); }
  double fps() const override { return scene_.fps(); }
  std::vector<cv::Mat> emptyScene(std::size_t camera, int max_frames) override {
    const int available = scene_.emptySceneFrameCount();
    const int n = max_frames <= 0 ? available : std::min(available, max_frames);
    // One rendering serves every camera: the pipeline asks camera by camera.
    while (int(empty_.size()) < n) {
      std::vector<cv::Mat> images;  // fresh, so the cached frames are not drawn over
      scene_.renderEmptyScene(int(empty_.size()), images);
      empty_.push_back(std::move(images));
    }
    std::vector<cv::Mat> out;
    for (int i = 0; i < n; ++i) out.push_back(empty_[i].at(camera).clone());
    return out;
  }
  bool read(int index, std::vector<cv::Mat>& frames, std::vector<std::string>& missing) override {
    if (index < 0 || index >= scene_.frameCount()) return false;
    scene_.render(index, frames);
    missing.assign(frames.size(), std::string());
    return true;
  }

 private:
  const SyntheticScene& scene_;
  std::vector<std::vector<cv::Mat>> empty_;  // empty-scene frames rendered so far, all cameras
};

class MemorySource final : public PipelineSource {
 public:
  MemorySource(Rig rig, std::vector<std::vector<cv::Mat>> frames,
               std::vector<std::vector<cv::Mat>> empty, double fps)
      : rig_(std::move(rig)), frames_(std::move(frames)), empty_(std::move(empty)), fps_(fps) {}
  const Rig& rig() const override { return rig_; }
  int frameCount() const override { return int(frames_.size()); }
  double fps() const override { return fps_; }
  std::vector<cv::Mat> emptyScene(std::size_t camera, int max_frames) override {
    const std::vector<cv::Mat>& all = empty_.at(camera);
    const std::size_t n =
        max_frames <= 0 ? all.size() : std::min(all.size(), std::size_t(max_frames));
    return {all.begin(), all.begin() + std::ptrdiff_t(n)};
  }
  bool read(int index, std::vector<cv::Mat>& frames, std::vector<std::string>& missing) override {
    if (index < 0 || index >= int(frames_.size())) return false;
    if (frames_[index].size() != rig_.size())
      throw Error(fmt::format("frame {}: {} images for {} cameras", index, frames_[index].size(),
                              rig_.size()));
    // Shallow copies: the images stay in the source's memory.
    frames = frames_[index];
    missing.assign(frames.size(), std::string());
    for (std::size_t c = 0; c < frames.size(); ++c)
      if (frames[c].empty()) missing[c] = "no image in memory";
    return true;
  }

 private:
  Rig rig_;
  std::vector<std::vector<cv::Mat>> frames_, empty_;
  double fps_;
};

// Where a refused hull touches a side or the top of the capture volume [lo, hi] (a voxel
// centre within one voxel of it): "" when it does not, else what to tell the person, since
// a body cut by the volume's edge is refused for the part that is missing.
std::string volumeEdgeNote(const std::vector<Eigen::Vector3f>& voxels, double voxel_size,
                           const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  static const char* kAxis[3] = {"x", "y", "z"};
  for (const Eigen::Vector3f& v : voxels)
    for (int a = 0; a < 3; ++a) {
      const double c = v[a];
      const bool at_lo = a < 2 && c - lo[a] < voxel_size, at_hi = hi[a] - c < voxel_size;
      if (at_lo || at_hi)
        return fmt::format(
            "; the hull reaches the capture volume's {} at {} = {:.2f} m: the body may reach "
            "beyond it (stand nearer the middle)",
            a == 2 ? "top" : "side", kAxis[a], at_lo ? lo[a] : hi[a]);
    }
  return "";
}

bool finite(const std::array<Eigen::Vector3d, kJointCount>& joints) {
  for (const Eigen::Vector3d& j : joints)
    if (!j.allFinite()) return false;
  return true;
}

}  // namespace

std::unique_ptr<PipelineSource> makeDatasetSource(const Dataset& dataset) {
  return std::make_unique<DatasetSource>(dataset);
}
std::unique_ptr<PipelineSource> makeSceneSource(const SyntheticScene& scene) {
  return std::make_unique<SceneSource>(scene);
}
std::unique_ptr<PipelineSource> makeMemorySource(Rig rig, std::vector<std::vector<cv::Mat>> frames,
                                                 std::vector<std::vector<cv::Mat>> empty_scene,
                                                 double fps) {
  return std::make_unique<MemorySource>(std::move(rig), std::move(frames), std::move(empty_scene),
                                        fps);
}

bool PipelineOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!(voxel_size > 0.001 && voxel_size < 1))
    return fail(fmt::format("voxel size {} m is not in (0.001, 1)", voxel_size));
  if (!volume_min.allFinite() || !volume_max.allFinite() ||
      !(volume_min.array() < volume_max.array()).all())
    return fail("the capture volume's min corner must lie below its max corner");
  if (first_frame < 0) return fail("the first frame must not be negative");
  if (background_frames < 0)
    return fail(fmt::format("background frames {} is negative (0 = all)", background_frames));
  if (acquisition_voxel_size < 0) return fail("the acquisition voxel size must not be negative");
  if (min_cameras < 0)
    return fail(fmt::format("min_cameras {} is negative (0 = all but one)", min_cameras));
  if (end_frame >= 0 && end_frame <= first_frame)
    return fail(fmt::format("frame range {}:{} is empty", first_frame, end_frame));
  std::string inner;
  if (!sensor.isValid(&inner)) return fail("sensor: " + inner);
  if (!acquisition.isValid(&inner)) return fail("acquisition: " + inner);
  if (!tracker.isValid(&inner)) return fail("tracker: " + inner);
  return true;
}

StageTimes& StageTimes::operator+=(const StageTimes& o) {
  read_ms += o.read_ms;
  upload_ms += o.upload_ms;
  background_ms += o.background_ms;
  cleanup_ms += o.cleanup_ms;
  carve_ms += o.carve_ms;
  readback_ms += o.readback_ms;
  tracking_ms += o.tracking_ms;
  total_ms += o.total_ms;
  interval_ms += o.interval_ms;
  return *this;
}

namespace {
bool trackedAfterAcquisition(const PipelineFrame& f) { return f.tracked && !f.acquisition; }
// Calls f on every frame of the steady state (steadyFrameCount) and returns how many.
template <typename F>
int forEachSteadyFrame(const std::vector<PipelineFrame>& frames, F&& f) {
  // Every frame when none was tracked after an acquisition.
  const bool every = std::none_of(frames.begin(), frames.end(), trackedAfterAcquisition);
  int n = 0;
  for (const PipelineFrame& frame : frames)
    if (every || trackedAfterAcquisition(frame)) {
      f(frame);
      ++n;
    }
  return n;
}
}  // namespace

int PipelineResult::framesMissingCameras() const {
  return int(std::count_if(frames.begin(), frames.end(),
                           [](const PipelineFrame& f) { return !f.missing_cameras.empty(); }));
}

int PipelineResult::steadyFrameCount() const {
  return forEachSteadyFrame(frames, [](const PipelineFrame&) {});
}

double PipelineResult::acquisitionMs() const {
  for (const PipelineFrame& f : frames)
    if (f.acquisition) return f.times.total_ms;
  return 0;
}

double PipelineResult::coresBusy() const {
  return steady_wall_seconds > 0 ? steady_cpu_seconds / steady_wall_seconds : 0.0;
}

double PipelineResult::cpuMsPerFrame() const {
  const int n = steadyFrameCount();
  return n > 0 ? 1000.0 * steady_cpu_seconds / n : 0.0;
}

double PipelineResult::classifiedShare() const {
  double sum = 0;
  const int n = forEachSteadyFrame(
      frames, [&](const PipelineFrame& f) { sum += double(f.classified_pixels); });
  return n > 0 && region_pixels > 0 ? sum / n / double(region_pixels) : 0.0;
}

double PipelineResult::pipelineFps() const {
  const double ms = meanTimes().interval_ms;
  return ms > 0 ? 1000.0 / ms : 0.0;
}

StageTimes PipelineResult::meanTimes() const {
  StageTimes sum;
  const int n = forEachSteadyFrame(frames, [&](const PipelineFrame& f) { sum += f.times; });
  if (n == 0) return sum;
  for (double* ms :
       {&sum.read_ms, &sum.upload_ms, &sum.background_ms, &sum.cleanup_ms, &sum.carve_ms,
        &sum.readback_ms, &sum.tracking_ms, &sum.total_ms, &sum.interval_ms})
    *ms /= n;
  return sum;
}

std::string PipelineResult::acquisitionReport() const {
  if (acquired())
    return fmt::format("acquired the body at frame {} (stature {:.2f} m){}", acquisition_frame,
                       model->stature(),
                       acquisition_note.empty() ? std::string() : "; note: " + acquisition_note);
  const int last = frames.empty() ? first_frame : frames.back().index;
  // The refusals as runs of frames with the same reason, the longest three in frame order:
  // a T-pose held for a second and refused for one reason says more than the last frame's.
  struct Run {
    int first, last, frames;
    const std::string* reason;
  };
  std::vector<Run> runs;
  for (const PipelineFrame& f : frames) {
    if (f.acquisition_refusal.empty()) continue;
    if (!runs.empty() && *runs.back().reason == f.acquisition_refusal &&
        runs.back().last + 1 >= f.index) {
      runs.back().last = f.index;
      ++runs.back().frames;
    } else {
      runs.push_back({f.index, f.index, 1, &f.acquisition_refusal});
    }
  }
  if (runs.empty())
    return fmt::format("no initialisation pose in frames {}..{}{}", first_frame, last,
                       acquisition_refusal.empty() ? std::string()
                                                   : " (last refusal: " + acquisition_refusal + ")");
  std::stable_sort(runs.begin(), runs.end(),
                   [](const Run& a, const Run& b) { return a.frames > b.frames; });
  const std::size_t shown = std::min<std::size_t>(runs.size(), 3);
  std::sort(runs.begin(), runs.begin() + std::ptrdiff_t(shown),
            [](const Run& a, const Run& b) { return a.first < b.first; });
  std::string why;
  for (std::size_t i = 0; i < shown; ++i)
    why += fmt::format("{}frame{} {}: {}", i ? "; " : "", runs[i].first == runs[i].last ? "" : "s",
                       runs[i].first == runs[i].last
                           ? std::to_string(runs[i].first)
                           : fmt::format("{}-{}", runs[i].first, runs[i].last),
                       *runs[i].reason);
  if (runs.size() > shown) why += fmt::format("; and {} shorter runs", runs.size() - shown);
  return fmt::format("no initialisation pose in frames {}..{} ({})", first_frame, last, why);
}

std::string PipelineResult::commonestRefusal() const {
  std::map<std::string, int> count;
  for (const PipelineFrame& f : frames)
    if (!f.acquisition_refusal.empty()) ++count[f.acquisition_refusal];
  const std::string* best = &acquisition_refusal;
  int most = 0;
  for (const auto& [reason, n] : count)
    if (n > most) {
      most = n;
      best = &reason;
    }
  return *best;
}

JointTrack PipelineResult::jointTrack() const {
  JointTrack track;
  track.fps = fps;
  for (const PipelineFrame& f : frames) {
    JointFrame jf;
    jf.index = f.index;
    jf.time = f.time;
    if (f.tracked)
      for (int j = 0; j < kJointCount; ++j) jf.joints[j] = f.joints[j];
    for (std::size_t c : f.missing_cameras)
      jf.missing_cameras.push_back(c < cameras.size() ? cameras[c] : std::to_string(c));
    track.frames.push_back(std::move(jf));
  }
  return track;
}

struct Pipeline::Impl {
  PipelineOptions options;
  std::unique_ptr<Sensor> sensor;
  std::unique_ptr<Sensor> acquisition_sensor;  // finer grid for acquireBody(), or null
  double acquisition_voxel_size = 0;
  VoxelGrid grid;
  std::optional<BodyModel> model;  // of the run in progress or the last run
  int min_cameras = 0;             // options.min_cameras resolved for the rig
};

namespace {
// PipelineOptions::min_cameras for a rig of `cameras`: 0 is all but one, at least 2.
int resolveMinCameras(int option, std::size_t cameras) {
  const int n = int(cameras);
  if (option > 0) return option;
  return std::max(std::min(2, n), n - 1);
}
}  // namespace

Pipeline::Pipeline(const Rig& rig, const PipelineOptions& options, std::shared_ptr<GpuContext> gpu)
    : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.isValid(&why)) throw Error("pipeline: " + why);
  impl_->options = options;
  impl_->min_cameras = resolveMinCameras(options.min_cameras, rig.size());
  if (impl_->min_cameras > int(rig.size()))
    throw Error(fmt::format("pipeline: min_cameras {} is more than the rig's {} cameras",
                            options.min_cameras, rig.size()));
  impl_->grid = VoxelGrid::fromBox(options.volume_min, options.volume_max, options.voxel_size);
  impl_->sensor = std::make_unique<Sensor>(rig, impl_->grid, options.sensor, gpu);
  // Acquisition measures the body, so it carves from full-resolution silhouettes: a
  // sensor of its own when its voxels are finer or the tracking sensor's images coarser.
  // (At one-inch and s = 2 the T-pose's arms and the gap between its legs blurred: no
  // initialisation pose was found in the standard scene, which tracks as well at s = 2.)
  const bool finer =
      options.acquisition_voxel_size > 0 && options.acquisition_voxel_size < options.voxel_size;
  impl_->acquisition_voxel_size = finer ? options.acquisition_voxel_size : options.voxel_size;
  if (finer || impl_->sensor->imageScale() > 1) {
    SensorOptions full = options.sensor;
    full.image_scale = 1;
    impl_->acquisition_sensor = std::make_unique<Sensor>(
        rig,
        VoxelGrid::fromBox(options.volume_min, options.volume_max, impl_->acquisition_voxel_size),
        full, gpu);
  }
}

Pipeline::~Pipeline() = default;

const Sensor& Pipeline::sensor() const { return *impl_->sensor; }
const Sensor* Pipeline::acquisitionSensor() const { return impl_->acquisition_sensor.get(); }
const PipelineOptions& Pipeline::options() const { return impl_->options; }
const BodyModel* Pipeline::model() const { return impl_->model ? &*impl_->model : nullptr; }

void Pipeline::learnBackground(PipelineSource& source) {
  if (source.rig().size() != impl_->sensor->rig().size())
    throw Error(fmt::format("pipeline: the source has {} cameras, the rig {}", source.rig().size(),
                            impl_->sensor->rig().size()));
  for (std::size_t c = 0; c < source.rig().size(); ++c) {
    const std::vector<cv::Mat> empty = source.emptyScene(c, impl_->options.background_frames);
    impl_->sensor->learnBackground(c, empty);
    if (impl_->acquisition_sensor) impl_->acquisition_sensor->learnBackground(c, empty);
  }
}

PipelineResult Pipeline::run(PipelineSource& source, const PipelineCallbacks& callbacks) {
  const PipelineOptions& o = impl_->options;
  PipelineResult result;
  result.device = impl_->sensor->deviceName();
  for (const Camera& camera : impl_->sensor->rig().cameras) result.cameras.push_back(camera.name);
  result.voxel_size = o.voxel_size;
  result.grid = impl_->grid;
  result.image_scale = impl_->sensor->imageScale();
  result.region_pixels = impl_->sensor->regionPixels();
  if (impl_->acquisition_sensor)
    result.acquisition_image_scale = impl_->acquisition_sensor->imageScale();
  result.fps = source.fps() > 0 ? source.fps() : 30.0;
  result.first_frame = o.first_frame;
  const int count = source.frameCount();
  result.end_frame =
      o.end_frame >= 0 ? (count >= 0 ? std::min(o.end_frame, count) : o.end_frame) : count;
  const int total = result.end_frame >= 0 ? result.end_frame - o.first_frame : -1;

  std::unique_ptr<Tracker> tracker;
  bool missing_before = false;  // the tracker was last told of missing cameras
  impl_->model.reset();
  BodyData body;
  std::vector<cv::Mat> images;
  std::vector<std::string> missing;  // per camera, why it has no frame ("" when it has)
  result.min_cameras = impl_->min_cameras;
  // Per camera whether its last frame was missing, for the drop-out and come-back events.
  std::vector<bool> was_missing(impl_->sensor->rig().size(), false);

  // Tracks `frame` on `voxels` (the body is acquired); total_ms holds the sensor's time.
  auto track = [&](PipelineFrame& frame, const std::vector<Eigen::Vector3f>& voxels) {
    const auto track_start = Clock::now();
    const Pose previous = tracker->pose();
    if (!frame.missing_cameras.empty() || missing_before) {
      tracker->setMissingCameras(frame.missing_cameras);
      missing_before = !frame.missing_cameras.empty();
    }
    frame.track = tracker->track(voxels, o.voxel_size);
    frame.pose = tracker->pose();
    frame.tracked = true;
    forwardKinematics(*result.model, frame.pose, body);
    if (!finite(body.jointCentre)) {
      // The tracker promises finite poses; should one slip through, the frame keeps
      // the previous pose and says so rather than writing NaN joints.
      frame.track.flags |= kTrackNonFiniteStep;
      tracker->setPose(previous);
      frame.pose = previous;
      forwardKinematics(*result.model, frame.pose, body);
    }
    frame.joints = body.jointCentre;
    frame.times.tracking_ms = msSince(track_start);
    frame.times.total_ms += frame.times.tracking_ms;
  };
  auto finish = [&](const PipelineFrame& frame, const SensorFrame& sensed) {
    result.frames.push_back(frame);
    if (callbacks.frame) callbacks.frame(result.frames.back(), sensed);
    if (callbacks.progress) callbacks.progress(int(result.frames.size()), total);
  };

  // With overlap_tracking, a sensed frame waits here while the worker tracks it and the
  // sensor goes on with the next one. The voxels are a copy (the sensor reuses its
  // storage), and so are the masks when the frame callback will want them; the copies
  // reuse the previous frame's storage.
  struct Pending {
    PipelineFrame frame;
    SensorFrame sensed;
    bool waiting = false;  // holds a frame not finished yet
    bool started = false;  // handed to the worker
  } pending;
  std::optional<detail::Worker> worker;
  result.overlap_tracking = o.overlap_tracking;
  result.silhouette_coverage = o.tracker.usesSilhouetteCoverage();
  if (o.overlap_tracking) worker.emplace();
  // Waits for the pending frame's tracking, or tracks it here when it was never handed
  // over (the last frame, or a run stopped by an error).
  auto completePending = [&] {
    if (pending.started) {
      worker->wait();
    } else {
      const auto start = Clock::now();
      track(pending.frame, pending.sensed.voxels.positions);
      pending.frame.times.interval_ms += msSince(start);
    }
  };
  auto finishPending = [&] {
    finish(pending.frame, pending.sensed);
    pending.waiting = pending.started = false;
  };

  const auto loop_start = Clock::now();
  // Where the steady state starts: the loop's start, then the end of the acquisition frame.
  // std::clock() is the process's CPU time, every thread's.
  auto steady_wall = loop_start;
  std::clock_t steady_cpu = std::clock();
  for (int index = o.first_frame; result.end_frame < 0 || index < result.end_frame; ++index) {
    PipelineFrame frame;
    frame.index = index;
    frame.time = index / result.fps;
    const SensorFrame* sensed = nullptr;
    Clock::time_point sensor_start;
    try {
      const auto read_start = Clock::now();
      if (!source.read(index, images, missing)) break;
      frame.times.read_ms = msSince(read_start);
      if (images.size() != was_missing.size())
        throw Error(fmt::format("the source gave {} images for {} cameras", images.size(),
                                was_missing.size()));
      if (missing.size() != images.size()) missing.resize(images.size());
      std::string why;  // the missing cameras' reasons
      for (std::size_t c = 0; c < images.size(); ++c) {
        const bool gone = images[c].empty();
        if (gone) {
          frame.missing_cameras.push_back(c);
          why += fmt::format("{}camera '{}': {}", why.empty() ? "" : "; ",
                             impl_->sensor->rig().cameras[c].name, missing[c]);
        }
        if (gone != was_missing[c]) {
          CameraEvent event{index, c, !gone, gone ? missing[c] : std::string()};
          if (callbacks.camera) callbacks.camera(event);
          result.camera_events.push_back(std::move(event));
          was_missing[c] = gone;
        }
      }
      const int present = int(images.size() - frame.missing_cameras.size());
      if (present < impl_->min_cameras) {
        result.error =
            fmt::format("frame {}: only {} of {} cameras have it, fewer than the {} needed ({})",
                        index, present, images.size(), impl_->min_cameras, why);
        break;
      }
      sensor_start = Clock::now();
      if (pending.waiting) {
        pending.started = true;
        worker->start([&] { track(pending.frame, pending.sensed.voxels.positions); });
      }
      sensed = &impl_->sensor->process(images);
    } catch (const std::exception& e) {
      // A camera dropping out or a frame the sensor refuses: stop, keep what was computed.
      result.error = fmt::format("frame {}: {}", index, e.what());
      break;
    }
    if (pending.waiting) completePending();
    // The wall time of this frame's sensor, with the previous frame's tracking beside it.
    const double span_ms = msSince(sensor_start);
    if (pending.waiting) finishPending();
    const SensorTimings& st = sensed->timings;
    frame.times.upload_ms = st.upload_ms;
    frame.times.background_ms = st.background_ms;
    frame.times.cleanup_ms = st.cleanup_ms;
    frame.times.carve_ms = st.carve_ms;
    frame.times.readback_ms = st.readback_ms;
    frame.times.total_ms = st.total_ms;
    frame.voxels = int(sensed->voxels.size());
    frame.classified_pixels = sensed->classified_pixels;

    if (tracker && worker) {
      pending.frame = frame;
      pending.frame.times.interval_ms = span_ms;
      pending.sensed.voxels.positions = sensed->voxels.positions;
      if (callbacks.frame) {
        pending.sensed.voxels.indices = sensed->voxels.indices;
        pending.sensed.masks.resize(sensed->masks.size());
        for (std::size_t c = 0; c < sensed->masks.size(); ++c)
          sensed->masks[c].copyTo(pending.sensed.masks[c]);
        pending.sensed.timings = st;
      }
      pending.waiting = true;
      continue;
    }
    if (tracker) {
      track(frame, sensed->voxels.positions);
    } else {
      const auto acquisition_start = Clock::now();
      const VoxelList* acquisition_voxels = &sensed->voxels;
      if (impl_->acquisition_sensor) {
        try {
          acquisition_voxels = &impl_->acquisition_sensor->process(images).voxels;
        } catch (const std::exception& e) {
          result.error = fmt::format("frame {}: {}", index, e.what());
          break;
        }
      }
      AcquisitionResult acquired =
          acquireBody(acquisition_voxels->positions, impl_->acquisition_voxel_size, o.acquisition);
      if (acquired) {
        result.model = *acquired.model;
        impl_->model = *acquired.model;
        result.acquisition_frame = index;
        result.acquisition_note = acquired.note;
        tracker = std::make_unique<Tracker>(*result.model, acquired.pose, o.tracker);
        tracker->setCameras(impl_->sensor->rig().cameras);
        frame.tracked = frame.acquisition = true;
        frame.pose = acquired.pose;
        forwardKinematics(*result.model, frame.pose, body);
        frame.joints = body.jointCentre;
      } else {
        result.acquisition_refusal = frame.acquisition_refusal =
            acquired.reason + volumeEdgeNote(acquisition_voxels->positions,
                                             impl_->acquisition_voxel_size, o.volume_min,
                                             o.volume_max);
      }
      frame.times.tracking_ms = msSince(acquisition_start);
      frame.times.total_ms += frame.times.tracking_ms;
    }
    frame.times.interval_ms = msSince(sensor_start);
    finish(frame, *sensed);
    if (frame.acquisition) {
      steady_wall = Clock::now();
      steady_cpu = std::clock();
    }
  }
  if (pending.waiting) {
    completePending();
    finishPending();
  }
  const auto end = Clock::now();
  result.wall_seconds = std::chrono::duration<double>(end - loop_start).count();
  result.steady_wall_seconds = std::chrono::duration<double>(end - steady_wall).count();
  result.steady_cpu_seconds = double(std::clock() - steady_cpu) / CLOCKS_PER_SEC;
  return result;
}

}  // namespace hulltrack
