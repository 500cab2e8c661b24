#pragma once
// Reads a dataset's synchronised frames: one FrameSource per camera for the video and one
// for the empty-scene footage. A camera that has no usable frame at some index (it ran out
// of frames before the others, a file is missing from its sequence, an image is
// unreadable or of the wrong size) is reported by name with the reason: it dropped out
// there, and may come back later.
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hulltrack/dataset.hpp"
#include "hulltrack/frame_source.hpp"

namespace hulltrack {

class DatasetReader {
 public:
  // Opens every camera's video. Throws hulltrack::Error naming the camera when one
  // cannot be opened or its images are not of its calibration's size (a dataset that
  // does not fit its rig, not a camera dropping out).
  explicit DatasetReader(const Dataset& dataset);

  // Number of frames of the longest camera, -1 when any is unknown. The longest, so that
  // a camera whose video or image sequence ends early (a truncated file, the last
  // images missing) is read past its end and reported as dropped out, not taken as the
  // end of the whole dataset.
  int frameCount() const;
  // Reads frame `index` of every camera into `frames` (rig order). A camera without a
  // usable frame `index` gets an empty frames[c] and, in missing[c], why (one line
  // naming the file or video; "" for every camera that has the frame). Returns false
  // when every camera is past its end (then no camera has the frame).
  bool read(int index, std::vector<cv::Mat>& frames, std::vector<std::string>& missing);
  // The same, but a frame set with any camera missing is an error: throws
  // hulltrack::Error naming the cameras and why (for a tool that needs all of them).
  bool read(int index, std::vector<cv::Mat>& frames);
  // Up to `max_frames` empty-scene frames of camera `camera` (all when max_frames <= 0).
  std::vector<cv::Mat> emptyScene(std::size_t camera, int max_frames) const;

 private:
  const Dataset& dataset_;
  std::vector<std::unique_ptr<FrameSource>> videos_;
};

}  // namespace hulltrack
