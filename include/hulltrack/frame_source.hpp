#pragma once
// Reads the frames of one camera from a video file (anything OpenCV's FFmpeg backend
// reads), a directory of images (sorted by file name; .png .jpg .jpeg .bmp .tif .tiff .ppm
// .pgm), or an image pattern ("frames/%06d.png", FramePattern) whose numbers may have
// gaps (a frame a camera missed: read() refuses that frame and goes on after it). Frames
// come out as 8-bit BGR cv::Mat. Reading is sequential; seeking to a frame reads up to it.
// A path is never a format string: any '%' other than a pattern's one is part of a name.
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace hulltrack {

// An image sequence's path: one "%d" or "%0Nd" (N of 1 or 2 digits) in the file name (the
// part after the last '/') and no other '%' there; the directories before it are literal,
// '%' or not. Frame i is prefix + i (zero-padded to N digits) + suffix.
struct FramePattern {
  std::string prefix, suffix;
  int width = 0;  // 0: no padding (%d)
  // The pattern of `path`, or nullopt when `path` is no pattern (then it is a literal name).
  static std::optional<FramePattern> parse(const std::string& path);
  std::string name(int index) const;
};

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
