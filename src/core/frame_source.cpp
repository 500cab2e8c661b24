#include "hulltrack/frame_source.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <vector>

#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

bool isImageFile(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm"})
    if (ext == e) return true;
  return false;
}

// A PNG file ends with its IEND chunk. One that does not (a copy cut short) is refused
// before libpng, whose own "libpng error" line would come before ours.
bool pngComplete(const std::string& file) {
  std::string ext = std::filesystem::path(file).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext != ".png") return true;
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in || in.tellg() < 12) return false;
  static const char kEnd[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', '\xAE', '\x42', '\x60', '\x82'};
  char tail[12];
  in.seekg(-12, std::ios::end);
  return in.read(tail, 12) && std::equal(tail, tail + 12, kEnd);
}

cv::Mat toBgr(const cv::Mat& img) {
  if (img.channels() == 3) return img;
  cv::Mat out;
  cv::cvtColor(img, out, img.channels() == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
  return out;
}

// A numbered image sequence (FramePattern) by frame: frame k is number start + k, start 0
// when number 0 exists and 1 otherwise; the sequence runs to the highest number in the
// directory, and a number without a file in between keeps the name its file would have (a
// gap: the camera delivered no frame there). Nullopt when `path` is no pattern. The names
// come from the directory listing and the pattern's parts, never from the path used as a
// format string.
std::optional<std::vector<std::string>> patternFiles(const std::string& path) {
  namespace fs = std::filesystem;
  const std::optional<FramePattern> pattern = FramePattern::parse(path);
  if (!pattern) return std::nullopt;
  const std::size_t slash = pattern->prefix.rfind('/');
  const std::string dir_part =
      slash == std::string::npos ? std::string() : pattern->prefix.substr(0, slash + 1);
  const std::string prefix = pattern->prefix.substr(dir_part.size());
  const std::string& suffix = pattern->suffix;
  std::map<long, std::string> numbered;
  std::error_code ec;
  for (fs::directory_iterator it(dir_part.empty() ? fs::path(".") : fs::path(dir_part), ec), end;
       !ec && it != end; it.increment(ec)) {
    const std::string file = it->path().filename().string();
    if (file.size() <= prefix.size() + suffix.size() || file.compare(0, prefix.size(), prefix) ||
        file.compare(file.size() - suffix.size(), suffix.size(), suffix))
      continue;
    const std::string digits =
        file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
    if (digits.size() > 9 || !std::all_of(digits.begin(), digits.end(),
                                          [](unsigned char ch) { return std::isdigit(ch) != 0; }))
      continue;
    // Only the name the pattern gives that number (its padding, no other leading zeros).
    const long number = std::stol(digits);
    if (pattern->name(int(number)) != dir_part + file) continue;
    if (!it->is_regular_file(ec)) continue;
    numbered[number] = dir_part + file;
  }
  std::vector<std::string> files;
  if (numbered.empty()) return files;
  const long start = numbered.count(0) ? 0 : 1;       // patterns may start at 0 or 1
  if (numbered.begin()->first > start) return files;  // nothing at 0 or 1
  // Gaps are frames a camera missed, not most of the sequence: a stray high number (a
  // file of another take) would otherwise make a sequence of mostly gaps.
  const long span = numbered.rbegin()->first - start + 1;
  if (span > 2 * long(numbered.size()) + 1000)
    throw Error(path + ": its numbers run from " + std::to_string(start) + " to " +
                std::to_string(numbered.rbegin()->first) + " over only " +
                std::to_string(numbered.size()) + " files");
  files.resize(std::size_t(span));
  for (auto& [number, file] : numbered)
    if (number >= start) files[std::size_t(number - start)] = std::move(file);
  for (long k = 0; k < span; ++k)
    if (files[std::size_t(k)].empty()) files[std::size_t(k)] = pattern->name(int(start + k));
  return files;
}

class ImageListSource : public FrameSource {
 public:
  ImageListSource(std::string path, std::vector<std::string> files)
      : path_(std::move(path)), files_(std::move(files)) {
    cv::Mat first;  // a pattern's first file exists (patternFiles)
    read(0, first);
    size_ = first.size();
  }
  int count() const override { return int(files_.size()); }
  bool read(int index, cv::Mat& bgr) override {
    if (index < 0 || index >= int(files_.size())) return false;
    // Looked for first: OpenCV would print its own warning for a file that is not there.
    if (!std::filesystem::exists(files_[index]))
      throw Error(files_[index] + ": missing from the sequence");
    if (!pngComplete(files_[index]))
      throw Error(files_[index] + ": not a readable image (a PNG cut short: no IEND chunk)");
    cv::Mat img = cv::imread(files_[index], cv::IMREAD_COLOR);
    if (img.empty()) throw Error(files_[index] + ": not a readable image");
    if (!size_.empty() && img.size() != size_)
      throw Error(files_[index] + ": image is " + std::to_string(img.cols) + "x" +
                  std::to_string(img.rows) + " but the sequence's first image is " +
                  std::to_string(size_.width) + "x" + std::to_string(size_.height));
    bgr = toBgr(img);
    return true;
  }
  cv::Size size() const override { return size_; }
  const std::string& path() const override { return path_; }

 private:
  std::string path_;
  std::vector<std::string> files_;
  cv::Size size_;
};

class VideoSource : public FrameSource {
 public:
  explicit VideoSource(std::string path) : path_(std::move(path)) {
    reopen();
    count_ = int(capture_.get(cv::CAP_PROP_FRAME_COUNT));
    if (count_ <= 0) count_ = -1;
    size_ = cv::Size(int(capture_.get(cv::CAP_PROP_FRAME_WIDTH)),
                     int(capture_.get(cv::CAP_PROP_FRAME_HEIGHT)));
  }
  int count() const override { return count_; }
  bool read(int index, cv::Mat& bgr) override {
    if (index < 0) return false;
    if (index < next_) reopen();  // going back: start again (codecs seek unreliably)
    cv::Mat frame;
    while (next_ <= index) {
      if (!capture_.read(frame) || frame.empty()) return false;
      ++next_;
    }
    bgr = toBgr(frame);
    return true;
  }
  cv::Size size() const override { return size_; }
  const std::string& path() const override { return path_; }

 private:
  void reopen() {
    capture_.release();
    // FFmpeg alone: the other backends take a '%' in the name for an image pattern, and
    // print lines of their own when they cannot open a file.
    if (!capture_.open(path_, cv::CAP_FFMPEG) || !capture_.isOpened())
      throw Error(path_ + ": cannot be opened as a video");
    next_ = 0;
  }
  std::string path_;
  cv::VideoCapture capture_;
  int count_ = -1;
  int next_ = 0;
  cv::Size size_;
};

}  // namespace

std::optional<FramePattern> FramePattern::parse(const std::string& path) {
  // The file name is what follows the last '/'; the directories before it are literal.
  const std::size_t slash = path.rfind('/');
  const std::size_t name = slash == std::string::npos ? 0 : slash + 1;
  const std::size_t percent = path.find('%', name);
  if (percent == std::string::npos || path.find('%', percent + 1) != std::string::npos)
    return std::nullopt;
  std::size_t k = percent + 1;
  int width = 0;
  if (k < path.size() && path[k] == '0') {
    // %0Nd: N of 1 or 2 digits (a frame number has at most 10).
    std::size_t digits = 0;
    for (++k; k < path.size() && std::isdigit(static_cast<unsigned char>(path[k])); ++k)
      width = width * 10 + (path[k] - '0'), ++digits;
    if (digits == 0 || digits > 2 || width == 0) return std::nullopt;
  }
  if (k >= path.size() || path[k] != 'd') return std::nullopt;
  FramePattern p;
  p.prefix = path.substr(0, percent);
  p.suffix = path.substr(k + 1);
  p.width = width;
  return p;
}

std::string FramePattern::name(int index) const {
  std::string number = std::to_string(index);
  if (int(number.size()) < width) number.insert(0, std::size_t(width) - number.size(), '0');
  return prefix + number + suffix;
}

std::unique_ptr<FrameSource> FrameSource::open(const std::string& path) try {
  namespace fs = std::filesystem;
  if (path.empty()) throw Error("a frame source path is empty");
  if (const std::optional<std::vector<std::string>> files = patternFiles(path)) {
    if (files->empty()) {
      const FramePattern pattern = *FramePattern::parse(path);
      throw Error(path + ": no image matches this pattern (" + pattern.name(0) + " and " +
                  pattern.name(1) + " do not exist)");
    }
    return std::make_unique<ImageListSource>(path, *files);
  }
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    // A path the system refuses to look at (a name too long, a parent without permission).
    if (ec && ec != std::errc::no_such_file_or_directory)
      throw Error(path + ": cannot be read (" + ec.message() + ")");
    const std::size_t slash = path.rfind('/');
    if (path.find('%', slash == std::string::npos ? 0 : slash + 1) != std::string::npos)
      throw Error(path +
                  ": does not exist (a frame pattern has one %d or %0Nd in the file name, "
                  "e.g. frames/%06d.png; any other '%' is part of the name)");
    throw Error(path + ": does not exist");
  }
  if (fs::is_directory(path)) {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(path))
      if (e.is_regular_file() && isImageFile(e.path())) files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw Error(path + ": directory holds no image files");
    return std::make_unique<ImageListSource>(path, std::move(files));
  }
  if (isImageFile(path)) return std::make_unique<ImageListSource>(path, std::vector{path});
  return std::make_unique<VideoSource>(path);
} catch (const std::filesystem::filesystem_error& e) {
  // A path the system refuses to look at (a name too long, a parent without permission).
  throw Error(path + ": cannot be read (" + e.code().message() + ")");
}

}  // namespace hulltrack
