#pragma once
// The RTS^3 sensor (the paper's Section 2): N synchronised camera frames in, N
// silhouettes and the compacted list of occupied voxels out.
//
//   frames (host, BGR8) -> reduction by the image scale (CPU) -> upload -> background
//   subtraction (GPU) -> cleanup (CPU, contours) -> carving via the voxel LUT +
//   compaction (GPU) -> readback -> VoxelList
//
// The sensor runs at 1/s of the cameras' resolution (image_scale.hpp): every stage after
// the reduction, the masks it returns included, belongs to Sensor::rig(), the input rig's
// cameras at that scale.
//
// Sensor runs those stages as Vulkan compute shaders on a GpuContext, or, when given no
// context, runs their plain C++ twins (BackgroundModel, cleanupSilhouette, carveHull) on
// the CPU; both produce the same masks and the same voxel list (tests/test_sensor.cpp).
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hulltrack/background.hpp"
#include "hulltrack/gpu.hpp"
#include "hulltrack/hull.hpp"
#include "hulltrack/image_scale.hpp"
#include "hulltrack/rig.hpp"

namespace hulltrack {

struct SensorOptions {
  BackgroundOptions background;
  CleanupOptions cleanup;
  bool cleanup_enabled = true;  // false: carve straight from the raw masks
  // Classify and clean only the pixels a voxel can be seen at: the image of the capture
  // volume in each camera (volumeFootprint) plus every pixel of the voxel LUT. The rest
  // of each mask stays 0 and costs nothing, which on the bench rig halves the work of
  // the background and cleanup stages without changing the hull. false: whole images
  // (hulltrack silhouettes and hull, which show and score the whole masks).
  bool restrict_to_volume = true;
  // Between the background model's update frames, classify only the pixels near the
  // last frame's silhouettes: in each camera, each row from the first to the last
  // foreground pixel of the rows around it, widened by how far in that image a point of
  // the last frame's hull (which holds the person; of the volume, when the hull is
  // empty) moves when it moves follow_margin metres (from its nearest point to the
  // camera, distortion included). An update frame, and one after a frame with an empty
  // silhouette, classifies the whole region, so a person entering the volume, or a limb
  // that moved further, is seen again within update_interval frames. On the standard
  // scene (noise 4, shadows) those frames classify 25.8 % of the region on average, and
  // the hull is the same (tests/test_sensor.cpp). 0.15 m a frame is 4.5 m/s at 30 fps, a
  // walking foot's swing. 0: every frame classifies the whole region.
  double follow_margin = 0.15;  // metres per frame
  // Voxels seen by fewer cameras are left out of the hull; 0 = every camera of the rig.
  int min_cameras = 0;
  // Classify at 1/image_scale of the cameras' resolution (1, 2 or 4), or kAutoImageScale:
  // the scale chooseImageScale() picks for the rig and grid. Cleanup's areas are scaled
  // with it (scaleCleanup), so `cleanup` is given in full-resolution pixels. 1 keeps the
  // full resolution (hulltrack silhouettes and hull, which show and score the masks).
  int image_scale = 1;

  bool isValid(std::string* why) const;
};

// Wall-clock milliseconds of each stage of the last frame, measured on the host.
struct SensorTimings {
  double upload_ms = 0;      // frames reduced by the image scale, into device-visible memory
  double background_ms = 0;  // background subtraction
  double cleanup_ms = 0;     // hole filling and speck removal
  double carve_ms = 0;       // carving and compaction
  double readback_ms = 0;    // voxel list into host vectors
  double total_ms = 0;
};

struct SensorFrame {
  // One CV_8U mask per camera (255 = foreground), after cleanup, of the size of
  // Sensor::rig()'s camera (the input size / the image scale). On the GPU path they view
  // the sensor's own mapped memory: valid until the next process() call.
  std::vector<cv::Mat> masks;
  VoxelList voxels;
  SensorTimings timings;
  // Pixels the background stage classified, over all cameras (SensorOptions::
  // follow_margin: fewer between the update frames).
  std::size_t classified_pixels = 0;
};

class Sensor {
 public:
  // `gpu` null: the CPU twins. Throws hulltrack::Error for invalid options or a rig and
  // grid with no carvable voxel.
  Sensor(const Rig& rig, const VoxelGrid& grid, const SensorOptions& options,
         std::shared_ptr<GpuContext> gpu);
  ~Sensor();
  Sensor(const Sensor&) = delete;
  Sensor& operator=(const Sensor&) = delete;

  // Learns camera `camera`'s background from its empty-scene frames (BGR8 of the input
  // camera's image size; reduced like every frame). Every camera must be learnt before
  // process().
  void learnBackground(std::size_t camera, const std::vector<cv::Mat>& empty_frames);
  // Processes one synchronised frame set, one BGR8 image per camera in rig order, of
  // the input rig's sizes: the next frame of the capture, since between the update frames
  // the sensor looks for the person near the last frame's silhouettes
  // (SensorOptions::follow_margin; set it to 0 to process frames far apart). An empty
  // frames[c] is a camera that has no frame this time (it dropped out): it classifies
  // nothing, its background model is left as it is, its mask is all background, and it
  // sees no voxel, so the hull is carved from the other cameras alone (a voxel they see
  // is a candidate as before: the LUT's min_cameras counts the whole rig). When it comes
  // back it is used again, with its model. Throws hulltrack::Error when no camera has a
  // frame, or for an image of the wrong size or type.
  const SensorFrame& process(const std::vector<cv::Mat>& frames);

  bool usesGpu() const;
  std::string deviceName() const;  // "cpu" for the CPU twins
  const VoxelLut& lut() const;
  // The rig the masks, the LUT and the regions belong to: the input rig's cameras at
  // 1/imageScale() resolution (the input rig itself at scale 1).
  const Rig& rig() const;
  const Rig& inputRig() const;  // the rig the frames come from, as given
  int imageScale() const;       // 1, 2 or 4: the option, or what auto chose
  // Per camera the pixels classified (CV_8U, non-zero = classified; whole groups of 4
  // pixels in row-major order), or empty when restrict_to_volume is off.
  const std::vector<cv::Mat>& regions() const;
  // The pixels of the regions (of the whole images without them), over all cameras: what
  // a frame that does not follow the silhouettes classifies.
  std::size_t regionPixels() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace hulltrack
