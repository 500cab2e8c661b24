#pragma once
// Reads the frames of one camera from a video file (anything OpenCV's FFmpeg backend
// reads), a directory of images (sorted by file name; .png .jpg .jpeg .bmp .tif .tiff .ppm
// .pgm), or a numbered image pattern ("frames/%06d.png": one %d or %0Nd in the file
// name), whose numbers may have gaps (a frame a camera missed: read() refuses that frame
// and goes on after it). Frames come out as 8-bit BGR cv::Mat. Reading is sequential;
// seeking to a frame reads up to it.
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace hulltrack {

class FrameSource {
 public:
  // Throws hulltrack::Error naming the path when it cannot be opened or holds no frame.
  static std::unique_ptr<FrameSource> open(const std::string& path);
  virtual ~FrameSource() = default;

  // Number of frames, or -1 when the container does not say.
  virtual int count() const = 0;
  // Reads frame `index` (>= the last index read, or any index for image folders).
  // Returns false past the end. Throws hulltrack::Error for an unreadable image or a
  // gap in a numbered pattern.
  virtual bool read(int index, cv::Mat& bgr) = 0;
  virtual cv::Size size() const = 0;
  virtual const std::string& path() const = 0;
};

}  // namespace hulltrack
