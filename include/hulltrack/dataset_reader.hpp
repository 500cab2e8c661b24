#pragma once
// Reads a dataset's synchronised frames: one FrameSource per camera for the video and one
// for the empty-scene footage. A camera that runs out of frames before the others, or
// delivers a frame of the wrong size, is reported by name (a camera dropping out).
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "hulltrack/dataset.hpp"
#include "hulltrack/frame_source.hpp"

namespace hulltrack {

class DatasetReader {
 public:
  explicit DatasetReader(const Dataset& dataset);

  // Number of frames of the longest camera, -1 when any is unknown. The longest, so that
  // a camera whose video or image sequence ends early (a gap in its numbering, a
  // truncated file) is read past its end and reported as dropped out, not taken as the
  // end of the whole dataset.
  int frameCount() const;
  // Reads frame `index` of every camera into `frames` (rig order). Returns false when
  // every camera is past its end; throws hulltrack::Error naming the camera when only
  // some are, or when a frame's size disagrees with the calibration.
  bool read(int index, std::vector<cv::Mat>& frames);
  // Up to `max_frames` empty-scene frames of camera `camera` (all when max_frames <= 0).
  std::vector<cv::Mat> emptyScene(std::size_t camera, int max_frames) const;

 private:
  const Dataset& dataset_;
  std::vector<std::unique_ptr<FrameSource>> videos_;
};

}  // namespace hulltrack
