#include "sensor/background_gpu.hpp"

#include <algorithm>
#include <cstring>
#include <string>

#include "background_spv.h"
#include "hulltrack/error.hpp"

namespace hulltrack::detail {
namespace {

// Push constants of shaders/background.comp, in its order.
struct Params {
  uint32_t detect_shadows, shadow_lo_q10, shadow_hi_q10, shadow_chroma_q10, rate_q12;
  uint32_t group_count, shadow_noise_q6, certain_q2;
};

constexpr uint32_t kGroupSize = 256;  // local_size_x: invocations of 4 pixels each
constexpr std::size_t kMeanWords = 2, kWhiteningWords = 3;
// The shader's specialization constant kUpdateModel (constant_id 0).
constexpr uint32_t kUpdateModel[] = {1}, kClassifyOnly[] = {0};

std::size_t roundUp4(std::size_t n) { return (n + 3) & ~std::size_t(3); }

std::string cameraText(std::size_t camera) { return "camera " + std::to_string(camera); }

std::string sizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

// Model pixels of all cameras, each camera padded to whole groups of 4 pixels (the
// shader reads and writes a group's model with 16-byte vector accesses).
std::size_t modelPixelTotal(const std::vector<cv::Size>& sizes) {
  if (sizes.empty()) throw Error("GpuBackgroundStage: no cameras");
  std::size_t n = 0;
  for (std::size_t c = 0; c < sizes.size(); ++c) {
    if (sizes[c].width <= 0 || sizes[c].height <= 0)
      throw Error("GpuBackgroundStage: " + cameraText(c) + " has an empty image size " +
                  sizeText(sizes[c]));
    n += roundUp4(std::size_t(sizes[c].area()));
  }
  return n;
}

const BackgroundOptions& validated(const BackgroundOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw Error(why);
  return options;
}

// Copies `bytes` bytes from the host into `dst` at `offset` through a staging buffer.
void upload(GpuContext& context, const void* data, std::size_t bytes, const gpu::Buffer& dst,
            std::size_t offset) {
  gpu::Buffer staging(context, bytes, gpu::MemoryUse::Upload);
  std::memcpy(staging.mapped(), data, bytes);
  staging.flushHostWrites();
  gpu::Sequence seq(context);
  seq.begin();
  seq.copy(staging, dst, bytes, 0, offset);
  seq.barrier();
  seq.end();
  seq.run();
}

}  // namespace

std::vector<gpu::Binding> backgroundShaderBindings() {
  return {
      gpu::kTexelWords,     // frames
      gpu::kStorageBuffer,  // masks
      gpu::kTexelQuads,     // means
      gpu::kTexelQuads,     // whitening
      gpu::kTexelWords,     // groups
      gpu::kStorageBuffer,  // means_out
  };
}

void widenToPixelGroups(cv::Mat& region) {
  if (region.type() != CV_8UC1 || !region.isContinuous())
    throw Error("widenToPixelGroups: the region is not a continuous 8-bit mask");
  const std::size_t area = region.total();
  for (const GroupRun& run : groupRuns(region, region.size()))
    std::fill(region.data + 4 * run.first, region.data + std::min(4 * run.end, area), uint8_t(255));
}

GpuBackgroundStage::GpuBackgroundStage(GpuContext& context, std::vector<cv::Size> sizes,
                                       const BackgroundOptions& options)
    : context_(context),
      options_(validated(options)),
      sizes_(std::move(sizes)),
      total_pixels_(modelPixelTotal(sizes_)),
      learned_(sizes_.size(), false),
      means_(context, total_pixels_ * kMeanWords * 4, gpu::MemoryUse::DeviceOnly),
      whitening_(context, total_pixels_ * kWhiteningWords * 4, gpu::MemoryUse::DeviceOnly),
      groups_(context, total_pixels_ / 4 * sizeof(uint32_t), gpu::MemoryUse::DeviceOnly),
      update_kernel_(context, background_spv, backgroundShaderBindings(), sizeof(Params),
                     kUpdateModel),
      classify_kernel_(context, background_spv, backgroundShaderBindings(), sizeof(Params),
                       kClassifyOnly) {
  // Every camera padded to whole groups of 4 pixels in frames, masks and models alike, so
  // that the shader finds all of a group's data from its index alone.
  std::size_t pixels = 0;
  for (const cv::Size& s : sizes_) {
    first_pixel_.push_back(pixels);
    pixels += roundUp4(std::size_t(s.area()));
  }
  // Every group of every camera until setRegion() says otherwise.
  lists_.resize(sizes_.size());
  for (std::size_t c = 0; c < sizes_.size(); ++c) listRuns(c, groupRuns(cv::Mat(), sizes_[c]));
}

uint32_t* GpuBackgroundStage::writeEntries(std::size_t camera, const GroupRun& run,
                                           uint32_t* out) const {
  // All but a camera's last group have 4 pixels.
  const std::size_t area = std::size_t(sizes_[camera].area());
  const uint32_t base = uint32_t(first_pixel_[camera] / 4), whole = uint32_t(area / 4);
  for (std::size_t g = run.first; g < run.end; ++g)
    *out++ = (base + uint32_t(g)) | (g < whole ? 3u : uint32_t(area - 4 * g - 1)) << 30;
  return out;
}

void GpuBackgroundStage::listRuns(std::size_t camera, const std::vector<GroupRun>& runs) {
  std::vector<uint32_t>& list = lists_[camera];
  std::size_t count = 0;
  for (const GroupRun& run : runs) count += run.end - run.first;
  list.resize(count);
  uint32_t* out = list.data();
  for (const GroupRun& run : runs) out = writeEntries(camera, run, out);
}

void GpuBackgroundStage::setRegion(std::size_t camera, const cv::Mat& region) {
  if (camera >= sizes_.size())
    throw Error("GpuBackgroundStage::setRegion: " + cameraText(camera) + " of " +
                std::to_string(sizes_.size()));
  if (recorded_) throw Error("GpuBackgroundStage::setRegion: called after record()");
  if (region.type() != CV_8UC1 || region.size() != sizes_[camera])
    throw Error("GpuBackgroundStage::setRegion: " + cameraText(camera) +
                "'s region is not an 8-bit mask of " + sizeText(sizes_[camera]));
  listRuns(camera, groupRuns(region.isContinuous() ? region : region.clone(), sizes_[camera]));
}

void GpuBackgroundStage::learn(std::size_t camera, const std::vector<cv::Mat>& frames) {
  if (camera >= sizes_.size())
    throw Error("GpuBackgroundStage::learn: " + cameraText(camera) + " of " +
                std::to_string(sizes_.size()));
  for (std::size_t k = 0; k < frames.size(); ++k)
    if (frames[k].size() != sizes_[camera])
      throw Error("GpuBackgroundStage::learn: " + cameraText(camera) + ", frame " +
                  std::to_string(k) + " is " + sizeText(frames[k].size()) +
                  " but the camera's images are " + sizeText(sizes_[camera]));
  BackgroundModel model(options_);
  model.learn(frames);

  // Means: CV_16UC3 (6 bytes per pixel) repacked to 2 words per pixel, the noise in the
  // second word's spare high half; whitening:
  // CV_16SC(6) is already 3 little-endian words of int16 pairs per pixel.
  // The padding up to a whole group of 4 pixels is uploaded as zeros, which the shader
  // keeps zero.
  const std::size_t padded = roundUp4(std::size_t(sizes_[camera].area()));
  std::vector<uint32_t> means(padded * kMeanWords, 0);
  std::vector<uint32_t> whitening(padded * kWhiteningWords, 0);
  std::size_t p = 0;
  for (int y = 0; y < model.means().rows; ++y) {
    const uint16_t* m = model.means().ptr<uint16_t>(y);
    const int16_t* w = model.whitening().ptr<int16_t>(y);
    const uint16_t* noise = model.noise().ptr<uint16_t>(y);
    for (int x = 0; x < model.means().cols; ++x, ++p, m += 3, w += 6) {
      means[p * 2] = uint32_t(m[0]) | uint32_t(m[1]) << 16;
      means[p * 2 + 1] = m[2] | uint32_t(noise[x]) << 16;
      std::memcpy(&whitening[p * 3], w, 12);
    }
  }
  upload(context_, means.data(), means.size() * 4, means_, first_pixel_[camera] * kMeanWords * 4);
  upload(context_, whitening.data(), whitening.size() * 4, whitening_,
         first_pixel_[camera] * kWhiteningWords * 4);
  learned_[camera] = true;
  frames_since_learn_ = 0;
}

const gpu::Bindings& GpuBackgroundStage::bindingsFor(const gpu::Kernel& kernel,
                                                     const gpu::Buffer& frames,
                                                     const gpu::Buffer& masks,
                                                     const gpu::Buffer& groups) {
  auto& slot = bindings_[{&kernel, frames.handle(), masks.handle(), groups.handle()}];
  if (!slot)
    slot = std::make_unique<gpu::Bindings>(
        kernel,
        std::vector<const gpu::Buffer*>{&frames, &masks, &means_, &whitening_, &groups, &means_});
  return *slot;
}

void GpuBackgroundStage::checkRecordable(const char* what, const gpu::Buffer& frames,
                                         const gpu::Buffer& masks) const {
  const std::string where = std::string("GpuBackgroundStage::") + what + ": ";
  for (std::size_t c = 0; c < sizes_.size(); ++c)
    if (!learned_[c]) throw Error(where + cameraText(c) + " has not learnt a background");
  if (frames.size() < frameBytes())
    throw Error(where + "the frame buffer holds " + std::to_string(frames.size()) +
                " bytes, the cameras need " + std::to_string(frameBytes()));
  if (masks.size() < maskBytes())
    throw Error(where + "the mask buffer holds " + std::to_string(masks.size()) +
                " bytes, the cameras need " + std::to_string(maskBytes()));
}

void GpuBackgroundStage::recordDispatch(gpu::Sequence& seq, const gpu::Kernel& kernel,
                                        const gpu::Buffer& frames, gpu::Buffer& masks,
                                        const gpu::Buffer& groups, std::size_t count) {
  if (count > 0) {
    const BackgroundFixedPoint fp = toFixedPoint(options_);
    const Params params{fp.detect_shadows,    fp.shadow_lo_q10, fp.shadow_hi_q10,
                        fp.shadow_chroma_q10, fp.rate_q12,      uint32_t(count),
                        fp.shadow_noise_q6,   fp.certain_q2};
    seq.dispatch(kernel, bindingsFor(kernel, frames, masks, groups), &params, sizeof params,
                 uint32_t((count + kGroupSize - 1) / kGroupSize));
  }
  seq.barrier();
}

void GpuBackgroundStage::record(gpu::Sequence& seq, const gpu::Buffer& frames, gpu::Buffer& masks,
                                bool update) {
  checkRecordable("record", frames, masks);
  // One dispatch for all cameras (each dispatch costs lavapipe a round of its thread
  // pool): their lists, one after the other, uploaded by the first recording (the regions
  // are fixed from then on; the owner records one sequence with the update, one without).
  std::size_t count = 0;
  for (const std::vector<uint32_t>& list : lists_) count += list.size();
  if (count > 0 && !recorded_) {
    std::vector<uint32_t> all;
    all.reserve(count);
    for (const std::vector<uint32_t>& list : lists_)
      all.insert(all.end(), list.begin(), list.end());
    upload(context_, all.data(), all.size() * sizeof(uint32_t), groups_, 0);
  }
  recordDispatch(seq, update ? update_kernel_ : classify_kernel_, frames, masks, groups_, count);
  recorded_ = true;
}

void GpuBackgroundStage::recordSelected(gpu::Sequence& seq, const gpu::Buffer& frames,
                                        gpu::Buffer& masks,
                                        const std::vector<std::vector<GroupRun>>& runs,
                                        bool update) {
  checkRecordable("recordSelected", frames, masks);
  if (runs.size() != sizes_.size())
    throw Error("GpuBackgroundStage::recordSelected: runs for " + std::to_string(runs.size()) +
                " cameras, the stage has " + std::to_string(sizes_.size()));
  if (!selected_)
    selected_ = std::make_unique<gpu::Buffer>(context_, groups_.size(), gpu::MemoryUse::Upload);
  uint32_t* const list = selected_->as<uint32_t>();
  uint32_t* out = list;
  for (std::size_t c = 0; c < runs.size(); ++c) {
    const std::size_t groups = (std::size_t(sizes_[c].area()) + 3) / 4;
    std::size_t after = 0;  // runs increase and do not overlap, so the list fits
    for (const GroupRun& run : runs[c]) {
      if (run.first < after || run.first > run.end || run.end > groups)
        throw Error("GpuBackgroundStage::recordSelected: " + cameraText(c) + "'s run [" +
                    std::to_string(run.first) + ", " + std::to_string(run.end) +
                    ") overlaps the one before or is past its " + std::to_string(groups) +
                    " groups");
      out = writeEntries(c, run, out);
      after = run.end;
    }
  }
  selected_->flushHostWrites();
  recordDispatch(seq, update ? update_kernel_ : classify_kernel_, frames, masks, *selected_,
                 std::size_t(out - list));
}

std::vector<cv::Mat> GpuBackgroundStage::classify(const std::vector<cv::Mat>& frames) {
  if (frames.size() != sizes_.size())
    throw Error("GpuBackgroundStage::classify: " + std::to_string(frames.size()) + " frames for " +
                std::to_string(sizes_.size()) + " cameras");
  for (std::size_t c = 0; c < frames.size(); ++c) {
    if (frames[c].type() != CV_8UC3)
      throw Error("GpuBackgroundStage::classify: " + cameraText(c) +
                  "'s frame is not 8-bit 3-channel BGR");
    if (frames[c].size() != sizes_[c])
      throw Error("GpuBackgroundStage::classify: " + cameraText(c) + "'s frame is " +
                  sizeText(frames[c].size()) + " but the camera's images are " +
                  sizeText(sizes_[c]));
  }
  if (!own_update_) {
    own_frames_ = std::make_unique<gpu::Buffer>(context_, frameBytes(), gpu::MemoryUse::Upload);
    own_masks_ = std::make_unique<gpu::Buffer>(context_, maskBytes(), gpu::MemoryUse::Readback);
    // Pixels outside a region are never written: they read as background.
    std::memset(own_masks_->mapped(), 0, maskBytes());
    own_masks_->flushHostWrites();
    auto recorded = [&](bool update) {
      auto seq = std::make_unique<gpu::Sequence>(context_);
      seq->begin();
      record(*seq, *own_frames_, *own_masks_, update);
      seq->end();
      return seq;
    };
    own_classify_ = recorded(false);
    own_update_ = recorded(true);
  }
  for (std::size_t c = 0; c < frames.size(); ++c) {
    uint8_t* dst = own_frames_->as<uint8_t>() + frameOffset(c);
    const std::size_t row = std::size_t(sizes_[c].width) * 3;
    for (int y = 0; y < sizes_[c].height; ++y)  // frames may be ROIs with padded rows
      std::memcpy(dst + y * row, frames[c].ptr<uint8_t>(y), row);
  }
  own_frames_->flushHostWrites();
  (options_.updatesOn(frames_since_learn_) ? own_update_ : own_classify_)->run();
  ++frames_since_learn_;
  own_masks_->invalidateForHostReads();
  std::vector<cv::Mat> masks;
  for (std::size_t c = 0; c < frames.size(); ++c)
    masks.push_back(cv::Mat(sizes_[c], CV_8U, own_masks_->as<uint8_t>() + maskOffset(c)).clone());
  return masks;
}

cv::Mat GpuBackgroundStage::means(std::size_t camera) {
  if (camera >= sizes_.size())
    throw Error("GpuBackgroundStage::means: " + cameraText(camera) + " of " +
                std::to_string(sizes_.size()));
  const std::size_t area = std::size_t(sizes_[camera].area());
  gpu::Buffer readback(context_, area * kMeanWords * 4, gpu::MemoryUse::Readback);
  gpu::Sequence seq(context_);
  seq.begin();
  seq.copy(means_, readback, readback.size(), first_pixel_[camera] * kMeanWords * 4, 0);
  seq.barrier();
  seq.end();
  seq.run();
  readback.invalidateForHostReads();
  const uint32_t* words = readback.as<uint32_t>();
  cv::Mat out(sizes_[camera], CV_16UC3);
  uint16_t* m = out.ptr<uint16_t>();  // freshly allocated: continuous
  for (std::size_t p = 0; p < area; ++p) {
    m[p * 3] = uint16_t(words[p * 2] & 0xFFFF);
    m[p * 3 + 1] = uint16_t(words[p * 2] >> 16);
    m[p * 3 + 2] = uint16_t(words[p * 2 + 1] & 0xFFFF);
  }
  return out;
}

}  // namespace hulltrack::detail
