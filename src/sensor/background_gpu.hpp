#pragma once
// The GPU background stage: one fixed-point model per camera on the device, and one
// dispatch of shaders/background.comp for all cameras each frame, turning the BGR8 frames
// in one buffer into 0/255 masks in another and, on the update frames
// (BackgroundOptions::update_interval), updating the models in place. Its CPU twin
// is BackgroundModel (hulltrack/background.hpp); on the same frames both give identical
// masks and models (tests/test_background_gpu.cpp).
#include <map>
#include <memory>
#include <tuple>
#include <utility>
#include <vector>

#include "gpu/buffer.hpp"
#include "gpu/kernel.hpp"
#include "gpu/sequence.hpp"
#include "hulltrack/background.hpp"
#include "sensor/selection.hpp"

namespace hulltrack::detail {

// Widens `region` (a continuous CV_8U mask) in place to whole groups of 4 pixels in
// row-major order, the unit of the GPU stage: a group with any non-zero pixel becomes
// 255. Given the widened region, BackgroundModel::classify classifies exactly the pixels
// that GpuBackgroundStage::setRegion makes the shader classify.
void widenToPixelGroups(cv::Mat& region);

// shaders/background.comp's bindings, in order: frames, masks, means, whitening, groups,
// means again; what it reads through views of 32-bit words or 16-byte texels, what it
// writes as storage buffers (the shader says why).
std::vector<gpu::Binding> backgroundShaderBindings();

class GpuBackgroundStage {
 public:
  // One model per camera; sizes[i] = image size of camera i. Throws hulltrack::Error for
  // invalid options, no cameras or an empty size.
  GpuBackgroundStage(GpuContext& context, std::vector<cv::Size> sizes,
                     const BackgroundOptions& options = {});

  // Learns camera `camera`'s model on the CPU (BackgroundModel::learn, so both twins
  // start from the same fixed-point model) and uploads it. Errors as learn()'s, plus a
  // frame size that is not the camera's.
  void learn(std::size_t camera, const std::vector<cv::Mat>& empty_frames);

  // Limits camera `camera`'s classification to the groups of 4 pixels (in row-major
  // pixel order, 4g..4g+3) that hold a non-zero pixel of `region` (CV_8U, the camera's
  // size); the others stay as they are in the masks and models. Every pixel of a chosen
  // group is classified, so BackgroundModel::classify agrees with it when given a region
  // made of whole groups. Without a call, every pixel. Must precede record(): throws
  // afterwards, or for a region of the wrong size or type.
  void setRegion(std::size_t camera, const cv::Mat& region);

  // Records into `seq` one dispatch for all cameras: reads `frames` (camera i's BGR8 pixels,
  // 3 bytes each, rows contiguous with no padding, from byte frameOffset(i)) and writes
  // `masks` (camera i's, 1 byte per pixel, 0 or 255, from byte maskOffset(i)), updating
  // the models (adaptive) when `update`; the owner replays an update recording on the
  // update frames (BackgroundOptions::updatesOn) and one without on the others. The
  // caller makes the frames visible first (a barrier after its upload copy); record()
  // ends with a barrier, so the masks and models are visible to whatever is recorded
  // next. Every camera must have learnt; throws otherwise, or when a buffer is smaller
  // than frameBytes() / maskBytes(). The buffers must outlive the recording's replays.
  void record(gpu::Sequence& seq, const gpu::Buffer& frames, gpu::Buffer& masks,
              bool update = true);

  // Records into `seq` the classification of only the groups in `runs` (per camera,
  // increasing, not overlapping, each group one that holds a pixel of the camera's
  // region), updating their models when `update`; every other pixel of the masks and
  // models is left as it is (a camera without runs: its whole mask and model). The list
  // is written to host-visible memory now, for this recording: record again before a
  // replay whose runs differ (the Sensor does, on each frame that follows its
  // silhouettes). Throws as record() does, or for runs past a camera's groups.
  void recordSelected(gpu::Sequence& seq, const gpu::Buffer& frames, gpu::Buffer& masks,
                      const std::vector<std::vector<GroupRun>>& runs, bool update = false);

  // Byte offsets (multiples of 4) and total sizes of the frame and mask layouts: every
  // camera padded to whole groups of 4 pixels (12 frame bytes, 4 mask bytes).
  std::size_t frameOffset(std::size_t camera) const { return 3 * first_pixel_.at(camera); }
  std::size_t maskOffset(std::size_t camera) const { return first_pixel_.at(camera); }
  std::size_t frameBytes() const { return 3 * total_pixels_; }
  std::size_t maskBytes() const { return total_pixels_; }
  std::size_t cameraCount() const { return sizes_.size(); }
  const std::vector<cv::Size>& sizes() const { return sizes_; }
  bool learned(std::size_t camera) const { return learned_.at(camera); }
  const BackgroundOptions& options() const { return options_; }

  // Standalone use (tests, the CLI): uploads one frame per camera (CV_8UC3, the
  // camera's size), runs the stage and returns the masks (CV_8U), updating the models on
  // the update frames counted from the last learn() of any camera (so it keeps
  // BackgroundModel::classify's cadence when every camera learns before the first frame).
  // The lead's Sensor records into its own sequences instead.
  std::vector<cv::Mat> classify(const std::vector<cv::Mat>& frames);

  // Reads camera `camera`'s current means back (CV_16UC3, 8.8 fixed point), to compare
  // the adaptive update with the CPU twin's BackgroundModel::means().
  cv::Mat means(std::size_t camera);

 private:
  const gpu::Bindings& bindingsFor(const gpu::Kernel& kernel, const gpu::Buffer& frames,
                                   const gpu::Buffer& masks, const gpu::Buffer& groups);
  // record()'s checks of the models and the buffers' sizes.
  void checkRecordable(const char* what, const gpu::Buffer& frames, const gpu::Buffer& masks) const;
  // One dispatch of `kernel` over the first `count` entries of `groups`, and a barrier.
  void recordDispatch(gpu::Sequence& seq, const gpu::Kernel& kernel, const gpu::Buffer& frames,
                      gpu::Buffer& masks, const gpu::Buffer& groups, std::size_t count);
  // Camera `camera`'s groups of `run` as entries of the shader's list, written from `out`
  // on; returns the end of what it wrote.
  uint32_t* writeEntries(std::size_t camera, const GroupRun& run, uint32_t* out) const;
  // Camera `camera`'s list (lists_) made of the groups of `runs`.
  void listRuns(std::size_t camera, const std::vector<GroupRun>& runs);

  GpuContext& context_;
  BackgroundOptions options_;
  std::vector<cv::Size> sizes_;
  // Camera c's first pixel in the frames, masks and models, all laid out alike (each
  // camera padded to whole groups of 4 pixels), and the padded pixels of all cameras.
  std::vector<std::size_t> first_pixel_;
  std::size_t total_pixels_ = 0;
  std::vector<bool> learned_;
  // Models of all cameras, camera c from pixel first_pixel_[c] (a multiple of 4).
  gpu::Buffer means_;      // 2 words per pixel
  gpu::Buffer whitening_;  // 3 words per pixel
  // The groups of 4 pixels to classify, per camera (entries as the shader's), and on the
  // device all cameras' one after the other (room for every group).
  std::vector<std::vector<uint32_t>> lists_;
  gpu::Buffer groups_;
  // recordSelected()'s list (host-visible, rewritten by each such recording).
  std::unique_ptr<gpu::Buffer> selected_;
  bool recorded_ = false;
  gpu::Kernel update_kernel_;    // classifies and updates the models
  gpu::Kernel classify_kernel_;  // only classifies (the frames between updates)
  // One descriptor set per (kernel, frames, masks, groups) recorded; kept for the stage's
  // life because recorded sequences refer to them.
  std::map<std::tuple<const gpu::Kernel*, VkBuffer, VkBuffer, VkBuffer>,
           std::unique_ptr<gpu::Bindings>>
      bindings_;
  // For classify(): upload and readback buffers, a sequence with and one without the
  // update, recorded on first use, and the frames classified since the last learn().
  std::unique_ptr<gpu::Buffer> own_frames_, own_masks_;
  std::unique_ptr<gpu::Sequence> own_update_, own_classify_;
  std::size_t frames_since_learn_ = 0;
};

}  // namespace hulltrack::detail
