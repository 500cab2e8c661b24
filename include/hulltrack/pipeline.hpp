#pragma once
// The whole system end to end (the paper's Figure 1): synchronised frames -> Sensor
// (silhouettes, visual hull) -> model acquisition from the initialisation pose -> the
// force-dynamics Tracker on every following frame -> joint centres per frame.
//
//   PipelineSource      frames in: a dataset on disk, a SyntheticScene rendered on
//                       demand, or frame sets already in host memory (benchmarks)
//   Pipeline            built once per rig and voxel size (the voxel LUT), learns the
//                       background, then run() processes a frame range
//   PipelineResult      per frame the pose, joint centres, voxel count, tracker flags
//                       and per-stage milliseconds; the model; the error that stopped
//                       the run, if any (everything before it is kept)
//
// Acquisition: frames are scanned from the first until acquireBody() accepts one; that
// frame's result is the acquisition pose (it is also the first frame of the BVH export),
// and the Tracker runs on every frame after it. When no frame of the range shows the
// initialisation pose, the result says so (acquisitionReport()) and holds the sensor's
// outputs of every frame but no skeleton.
#include <Eigen/Core>
#include <array>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "hulltrack/body.hpp"
#include "hulltrack/bvh.hpp"
#include "hulltrack/dataset.hpp"
#include "hulltrack/evaluation.hpp"
#include "hulltrack/sensor.hpp"
#include "hulltrack/synth.hpp"
#include "hulltrack/tracker.hpp"

namespace hulltrack {

// ---------------------------------------------------------------------------------
// Frames in

class PipelineSource {
 public:
  virtual ~PipelineSource() = default;
  virtual const Rig& rig() const = 0;
  virtual int frameCount() const = 0;  // -1 when unknown
  virtual double fps() const = 0;
  // Up to `max_frames` empty-scene frames of a camera (all when max_frames <= 0).
  virtual std::vector<cv::Mat> emptyScene(std::size_t camera, int max_frames) = 0;
  // Frame `index` of every camera, rig order. A camera that has no usable frame there
  // (it dropped out: a missing or unreadable file, an image of the wrong size, a video
  // that ended early) gets an empty frames[c] and, in missing[c], one line saying why
  // (without the camera's name); missing[c] is "" for every camera that has the frame. False past
  // the end of every camera. Throws hulltrack::Error only for a source that cannot go on.
  virtual bool read(int index, std::vector<cv::Mat>& frames, std::vector<std::string>& missing) = 0;
};

// Reads a dataset's videos (DatasetReader). Keeps its own copy of `dataset`.
std::unique_ptr<PipelineSource> makeDatasetSource(const Dataset& dataset);
// Renders `scene` frame by frame; `scene` must outlive the source.
std::unique_ptr<PipelineSource> makeSceneSource(const SyntheticScene& scene);
// Frames already in host memory: frames[f][camera] (an empty Mat: that camera dropped
// out of frame f), empty_scene[camera][k].
std::unique_ptr<PipelineSource> makeMemorySource(Rig rig, std::vector<std::vector<cv::Mat>> frames,
                                                 std::vector<std::vector<cv::Mat>> empty_scene,
                                                 double fps);

// ---------------------------------------------------------------------------------
// Options and results

struct PipelineOptions {
  double voxel_size = kTwoInch;  // m
  // Capture volume, world metres; the default is the bench box [-1,1] x [-1,1] x [0,2].
  Eigen::Vector3d volume_min = Eigen::Vector3d(-1, -1, 0);
  Eigen::Vector3d volume_max = Eigen::Vector3d(1, 1, 2);
  int first_frame = 0;        // frames [first_frame, end_frame) are processed
  int end_frame = -1;         // -1: to the end of the source
  int background_frames = 0;  // empty-scene frames learnt per camera; 0 = all
  // How many cameras must have a frame for it to be carved and tracked; 0 = all but one,
  // and at least 2 (all of a rig of 2 or fewer). A frame that some cameras miss (they
  // dropped out: PipelineSource::read) is carved from the cameras that have it, the
  // missing ones neither carving nor vetoing a voxel, and tracked with the silhouette
  // coverage of those cameras only; a frame with fewer ends the run (PipelineResult::
  // error). At most the rig's cameras (the Pipeline refuses more).
  int min_cameras = 0;
  // Until the body is acquired, frames are also carved at min(this, voxel_size) for
  // acquireBody(): at two-inch voxels a forearm is a line of a dozen voxels, too few to
  // measure a limb from, while tracking at two-inch works. 0 = acquire at voxel_size.
  // Acquisition always classifies at the cameras' full resolution (sensor.image_scale is
  // the tracking sensor's).
  double acquisition_voxel_size = kOneInch;
  // The tracking sensor's image scale is kAutoImageScale: it classifies at the coarsest
  // resolution its voxels allow (chooseImageScale; on the bench rig s = 2 at two-inch and
  // one-inch, 1 at half-inch). Within chooseImageScale's bounds a reduced pixel is still
  // no wider than a voxel, so the hull keeps the voxels' own precision while the sensor
  // classifies a quarter of the pixels; set sensor.image_scale = 1 for full resolution.
  // The comparison with s = 1: docs/benchmarks.md, "Why the tracker's defaults are what
  // they are".
  SensorOptions sensor = [] {
    SensorOptions s;
    s.image_scale = kAutoImageScale;
    return s;
  }();
  AcquisitionOptions acquisition;
  // The tracker's options, TrackerOptions' defaults: the coupled force dynamics.
  TrackerOptions tracker;
  // Track frame i on a second thread while the sensor works on frame i + 1 (the tracker
  // needs only the voxels, the sensor nothing of the tracker). The poses are the same
  // either way; a frame's result arrives one frame later, and the frame callback sees a
  // copy of the sensor's output. Off: every frame is tracked before the next is sensed.
  // On by default because the two stages share no data within a frame, so overlapping them
  // costs nothing in accuracy; it pays even on a software Vulkan driver (lavapipe) whose
  // compute threads take every core while a dispatch runs (the figures: docs/
  // benchmarks.md, "Why the tracker's defaults are what they are").
  bool overlap_tracking = true;

  bool isValid(std::string* why) const;
};

// Milliseconds of one frame per stage, measured on the host. `total_ms` is the time from
// frames in host memory to pose out (the sensor's total plus tracking); `read_ms` is the
// time the source took to deliver the frames (decoding, rendering) and is not in it.
struct StageTimes {
  double read_ms = 0;
  double upload_ms = 0, background_ms = 0, cleanup_ms = 0, carve_ms = 0, readback_ms = 0;
  // Tracking; before the body is acquired, the acquisition attempts (with their carving
  // at the acquisition voxel size).
  double tracking_ms = 0;
  double total_ms = 0;
  // The wall time the frame added to the run, reading left out: about total_ms when each
  // frame is tracked before the next is sensed; with overlap_tracking, the frame's
  // sensor with the previous frame's tracking running beside it. Summed over the frames
  // it is the run's wall time less reading and callbacks.
  double interval_ms = 0;
  StageTimes& operator+=(const StageTimes& other);
};

struct PipelineFrame {
  int index = 0;    // source frame number
  double time = 0;  // seconds, index / fps
  // True when `pose` and `joints` hold the body: the acquisition frame and every frame
  // tracked after it.
  bool tracked = false;
  bool acquisition = false;  // the frame the body model was acquired from
  // Before the body is acquired: why acquireBody() refused this frame ("" on other frames).
  std::string acquisition_refusal;
  Pose pose;
  std::array<Eigen::Vector3d, kJointCount> joints{};  // joints.hpp order, world metres
  int voxels = 0;
  std::size_t classified_pixels = 0;  // SensorFrame::classified_pixels
  TrackSummary track;                 // zero for frames that were not tracked
  StageTimes times;
  // The cameras (rig order) that had no frame: carved and tracked without them. Empty
  // when every camera had it.
  std::vector<std::size_t> missing_cameras;
};

// A camera dropping out (no frame from `frame` on) or coming back (frames again from
// `frame` on, its background model as it was).
struct CameraEvent {
  int frame = 0;
  std::size_t camera = 0;  // rig order
  bool back = false;       // false: dropped out
  std::string reason;      // why it has no frame (PipelineSource::read); "" when back
};

struct PipelineResult {
  std::string device;                // Sensor::deviceName()
  std::vector<std::string> cameras;  // the rig's camera names, rig order
  double voxel_size = 0;
  VoxelGrid grid;
  int image_scale = 1;                 // Sensor::imageScale() of the tracking sensor
  int acquisition_image_scale = 0;     // of the acquisition's sensor; 0 when there is none
  int first_frame = 0, end_frame = 0;  // the range asked for (end = source end if known)
  double fps = 30;                     // the source's frame rate
  std::optional<BodyModel> model;
  int acquisition_frame = -1;
  std::string acquisition_refusal;    // acquireBody's reason on the last frame refused
  std::string acquisition_note;       // acquireBody's note on the frame acquired, if any
  std::vector<PipelineFrame> frames;  // every frame processed, increasing index
  // Why the run stopped before the end of the range ("" when it did not): fewer cameras
  // than PipelineOptions::min_cameras had a frame, or the sensor refused one. Frames
  // before it are kept.
  std::string error;
  int min_cameras = 0;                     // PipelineOptions::min_cameras as resolved
  std::vector<CameraEvent> camera_events;  // in frame order
  // The processed frames some camera missed (PipelineFrame::missing_cameras).
  int framesMissingCameras() const;
  double wall_seconds = 0;  // the processing loop, reading included
  // The process's CPU time (every thread: the Vulkan driver's, OpenCV's, the tracker's)
  // and the wall time over the steady state, from the end of the acquisition frame (the
  // start, when none) to the end of the run, reading included. Their ratio is how many
  // cores were busy: a frame rate bound by the cores' total work shows it near the
  // machine's core count, whatever stage is largest.
  double steady_cpu_seconds = 0, steady_wall_seconds = 0;
  bool overlap_tracking = false;  // PipelineOptions::overlap_tracking of the run
  // Whether the tracker ran the silhouette coverage (TrackerOptions::usesSilhouetteCoverage;
  // the pipeline gives the tracker the sensor's cameras).
  bool silhouette_coverage = false;

  bool acquired() const { return model.has_value(); }
  // The steady state: the frames tracked after the acquisition frame, which the frames
  // up to the acquisition (each carved a second time at full resolution and measured for
  // a body) are not; every frame when none was tracked. How many frames it holds:
  int steadyFrameCount() const;
  // Milliseconds of the acquisition frame (its sensor, second carve and measurement),
  // 0 when the body was not acquired.
  double acquisitionMs() const;
  // Throughput, frames in memory to pose out, over the steady state: frames per second
  // of wall time (1000 / mean interval_ms).
  double pipelineFps() const;
  // Cores busy over the steady state (steady_cpu_seconds / steady_wall_seconds), and the
  // CPU milliseconds per steady frame; 0 without a steady state.
  double coresBusy() const;
  double cpuMsPerFrame() const;
  // Pixels a frame that classifies the whole region classifies (Sensor::regionPixels),
  // and the steady state's mean share of them classified per frame (below 1 where the
  // sensor followed the silhouettes, SensorOptions::follow_margin); 0 without frames.
  std::size_t region_pixels = 0;
  double classifiedShare() const;
  // Milliseconds per frame per stage, averaged over the steady state (zero when there are
  // no frames). Its total_ms is the latency of a frame, sensor and tracking one after
  // another.
  StageTimes meanTimes() const;
  // One line on the acquisition: the frame and stature, or why no frame was taken (the
  // refusals as runs of frames, the three longest).
  std::string acquisitionReport() const;
  // The reason acquireBody() gave on most frames, or acquisition_refusal when none was kept.
  std::string commonestRefusal() const;
  // Joint centres of the tracked frames in the format of hulltrack eval (joint files);
  // frames before the acquisition have every joint null; each frame names its missing
  // cameras.
  JointTrack jointTrack() const;
};

struct PipelineCallbacks {
  std::function<void(int done, int total)> progress;  // total -1 when unknown
  // After each frame, with the sensor's output of that frame (its masks are valid only
  // during the call; a missing camera's is all background).
  std::function<void(const PipelineFrame&, const SensorFrame&)> frame;
  // When a camera drops out or comes back (also recorded in PipelineResult::
  // camera_events), before that frame is processed.
  std::function<void(const CameraEvent&)> camera;
};

// ---------------------------------------------------------------------------------
// The pipeline

class Pipeline {
 public:
  // Builds the sensor (voxel LUT) for `rig`; `gpu` null runs the CPU twins. Throws
  // hulltrack::Error for invalid options (min_cameras more than the rig's cameras).
  Pipeline(const Rig& rig, const PipelineOptions& options, std::shared_ptr<GpuContext> gpu);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Learns every camera's background from the source's empty-scene frames.
  void learnBackground(PipelineSource& source);
  // Acquires and tracks over the options' frame range, going on without the cameras
  // that drop out while min_cameras have each frame. Never throws for what a frame
  // brings (too few cameras, a bad image, a non-finite pose): the result's `error` says
  // what stopped the run and keeps the frames before it.
  PipelineResult run(PipelineSource& source, const PipelineCallbacks& callbacks = {});

  const Sensor& sensor() const;
  // The full-resolution sensor carving at acquisition_voxel_size before the body is
  // acquired, or null when acquisition uses sensor() (its voxels and image scale).
  const Sensor* acquisitionSensor() const;
  const PipelineOptions& options() const;
  // The body acquired by the run in progress (from its acquisition frame on) or by the
  // last run; null before any acquisition. Lets a frame callback draw the model.
  const BodyModel* model() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------------
// Exports

// The tracked motion as a BVH skeleton of the model's segments, Y up (BVH axes =
// bvhToWorld()^T world): root "Hips" (the torso, 6 channels), LeftHip/LeftKnee/LeftAnkle,
// RightHip/..., Neck/Head, LeftShoulder/LeftElbow/LeftWrist, RightShoulder/... (CMU joint
// names, so recogniseJointRoles() reads the joint centres back), every rotation channel
// Zrotation Xrotation Yrotation in degrees. The rest pose (all channels zero) is the
// model's neutral pose. `units_per_metre` 1 writes metres, 100 centimetres (read such a
// file back with readBvh(path, 0.01)). One motion row per pose.
Bvh trackedMotionBvh(const BodyModel& model, const std::vector<Pose>& poses, double frame_time,
                     double units_per_metre = 1.0);
// The BVH of a result: the acquisition frame (the initialisation pose) and every frame
// after it. Throws hulltrack::Error when the result has no body.
Bvh resultBvh(const PipelineResult& result, double units_per_metre = 1.0);

// The model projected onto a camera over a silhouette: the mask dimmed to grey, each
// segment drawn as its projected swept-sphere outline in its own colour, joint centres
// as dots. BGR8 of the camera's size.
cv::Mat drawModelOverlay(const cv::Mat& mask, const Camera& camera, const BodyModel& model,
                         const Pose& pose);

// ---------------------------------------------------------------------------------
// The built-in standard scene (DESIGN.md "Standard scenes")

// A few seconds of CMU subject 131 trial 01 (walking) carried inside the library, so the
// default needs no file: frames 480-958 of cmu_131_01_metres.bvh, every second frame (60
// Hz), metres. The data used in this project was obtained from mocap.cs.cmu.edu. The
// database was created with funding from NSF EIA-0196217.
Bvh standardMotion();
extern const char* const kStandardMotionAttribution;

// The standard scene turns its motion by this much so that the walker heads towards a
// camera of the bench rig (cameras at 45 + k 90 degrees): then a camera looks between the
// legs of the initialisation pose, which the visual hull otherwise fills in, and the walk
// runs along the capture volume's diagonal.
inline constexpr double kStandardSceneYaw = std::numbers::pi / 4;
// The standard scene: the bench rig and the standard motion (or `motion` when given),
// turned by kStandardSceneYaw, at 30 fps, the initialisation T-pose held 1 s and blended
// into the motion over 0.5 s, a uniform grey background, `render` as given. `quick` keeps
// 0.3 s of T-pose, 0.3 s of blend and the first second of motion (tests, CI). `adjust`,
// when given, changes the synthesis options before the scene is made (another background).
std::unique_ptr<SyntheticScene> makeStandardScene(
    bool quick, const RenderOptions& render = {}, const Bvh* motion = nullptr,
    const std::function<void(SynthOptions&, const Rig&)>& adjust = {});
// The horizontal direction the person of frame 0 of a scene faces (from its hips), for
// AcquisitionOptions::facing (a hint: acquisition tells the front by the feet).
Eigen::Vector3d sceneFacing(const SyntheticScene& scene);
// The truth of a scene in joint-file form (every frame, every joint).
JointTrack sceneTruth(const SyntheticScene& scene);

}  // namespace hulltrack
