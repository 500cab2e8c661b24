#pragma once
// The GPU carving stage: the voxel LUT lives on the device, a word of 32 slots per block
// of voxels (VoxelLut::blockStarts); each frame the host packs the masks into bits and
// dilates them over a window (setMasks), and the recorded carving turns them into the
// compacted list of grid indices in host-visible memory, which read() puts in the LUT's
// candidate order, adding each voxel's world centre (VoxelGrid::centreFloat, as the
// twin). The host first tests each block against the dilated silhouette at the corner of
// the block's pixels, one bit for 32 voxels per camera, and the shader runs only the
// invocations with a block no camera rules out (an indirect dispatch; at half-inch a few
// per cent of them), reading the voxels' own pixels only in those blocks. (When the
// shader made that test in every invocation, it was most of lavapipe's half-inch stage.)
// The CPU twin is carveHull() in hull.hpp; both give the same list on the same masks.
#include <memory>
#include <vector>

#include "gpu/buffer.hpp"
#include "gpu/kernel.hpp"
#include "gpu/sequence.hpp"
#include "hulltrack/hull.hpp"

namespace hulltrack::detail {

struct CarveSlots;  // the LUT laid out a word of 32 slots per block (carve_gpu.cpp)

// The side of the square window the silhouettes are dilated over for carving's cull (a
// power of two). A block whose pixels in a camera lie within such a window is culled by
// one bit when the window is all background; larger images of a block (near a camera)
// are carved voxel by voxel. Half-inch blocks (5 x 5 x 2.5 cm) span about 4-12 px on the
// bench rig.
constexpr uint32_t kCullWindow = 16;

// A mask's bits (bit p is pixel p, bit p % 32 of word p / 32, rows of `width` pixels)
// dilated over the window, in place: bit p = any foreground among the pixels
// p + i + width * j, 0 <= i, j < kCullWindow, past the end reading background (a window
// that runs past the row's end takes the next row's first pixels too, which only keeps
// more blocks).
void dilateMaskBits(std::vector<uint32_t>& bits, std::size_t width);

class GpuCarveStage {
 public:
  GpuCarveStage(GpuContext& context, const VoxelLut& lut);

  // The masks to carve from (CV_8U, continuous, each camera's size; non-zero =
  // foreground; an empty Mat: the camera has no frame and sees no voxel, as carveHull()),
  // packed on the host into one bit per pixel in host-visible memory, which
  // the carve passes read as uniform buffers (see shaders/carve.comp); and the
  // invocations to run: those with a word that no camera's dilated silhouette culls.
  // Call before each replay of the recorded work.
  void setMasks(const std::vector<cv::Mat>& masks);
  // Records the carve dispatches (one per four pieces of masks, the last listing the
  // occupied voxels), with barriers, into `seq`; with `timestamps`, a GPU timestamp
  // "carve" after each, so that Sequence::timings() times them (bench_sensor).
  void record(gpu::Sequence& seq, bool timestamps = false) const;
  // The invocations the last setMasks() chose to run, of all the stage has (4 words of 32
  // slots each).
  std::size_t invocationsRun() const { return listed_invocations_.size(); }
  std::size_t invocationCount() const;
  // After the recorded work has run: the occupied voxels.
  std::size_t occupiedCount() const;
  void read(VoxelList& out) const;

  // setMasks, runs the whole stage and reads the list back: for tests and one-off use
  // (the Sensor records into its own frame sequence instead).
  void carve(const std::vector<cv::Mat>& masks, VoxelList& out);

 private:
  GpuCarveStage(GpuContext& context, const VoxelLut& lut, const CarveSlots& slots);
  // setMasks()'s choice of invocations, from the dilated masks in windows_.
  void listInvocations();

  GpuContext& context_;
  const VoxelGrid grid_;
  const uint32_t candidate_count_, camera_count_;
  const uint32_t padded_words_;  // one word per block, rounded up to whole invocations
  std::vector<cv::Size> sizes_;
  // The pieces of the masks (one uniform buffer each): camera, first pixel, pixel count,
  // bytes into mask_bits_.
  struct Piece {
    uint32_t camera, first, pixels;
    std::size_t offset;
  };
  std::vector<Piece> pieces_;
  std::unique_ptr<gpu::Buffer> lut_, candidates_;
  // Per word the slots that hold a candidate, and per camera and word the cull window's
  // corner (CarveSlots): the host's cull.
  std::vector<uint32_t> valid_words_, corner_pixels_;
  // Host-visible; each piece a whole uniform-buffer range: the masks' bits.
  gpu::Buffer mask_bits_;
  // The occupancy between dispatches; the list's length and each invocation's run in
  // it; the list.
  gpu::Buffer occupancy_, placement_, out_voxels_;
  // Host-visible: the invocations this frame runs (their count, then their indices; see
  // shaders/carve.comp), each one's starting bits (4 words, in the list's order), and
  // the dispatch's group counts for them; the same list on the host, whose runs read()
  // takes in order.
  gpu::Buffer listed_, start_bits_, dispatch_groups_;
  std::vector<uint32_t> listed_invocations_;
  // setMasks()'s bits, and per camera the dilated bits the cull reads, kept so that a
  // frame allocates nothing.
  std::vector<uint32_t> scratch_bits_;
  std::vector<std::vector<uint32_t>> windows_;
  std::vector<uint32_t> culling_;  // the cameras setMasks() got a mask of (a frame), increasing
  gpu::Kernel carve_;
  std::vector<std::unique_ptr<gpu::Bindings>> carve_bindings_;  // per dispatch
  std::unique_ptr<gpu::Sequence> own_sequence_;  // for carve(), recorded on first use
};

}  // namespace hulltrack::detail
