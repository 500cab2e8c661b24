#include "hulltrack/frame_source.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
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

cv::Mat toBgr(const cv::Mat& img) {
  if (img.channels() == 3) return img;
  cv::Mat out;
  cv::cvtColor(img, out, img.channels() == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
  return out;
}

// A numbered image sequence: a file name (not a directory's) with one %d or %0Nd and no
// other '%'. Returns nullopt for any other path. Otherwise its files by frame: frame k is
// number start + k, start 0 when number 0 exists and 1 otherwise; the sequence runs to
// the highest number in the directory, and a number without a file in between keeps the
// name its file would have (a gap: the camera delivered no frame there). The names come
// from the directory listing and the pattern's parts, never from the path used as a
// format string.
std::optional<std::vector<std::string>> patternFiles(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const std::string name = p.filename().string();
  const std::size_t percent = name.find('%');
  if (percent == std::string::npos || name.find('%', percent + 1) != std::string::npos)
    return std::nullopt;
  std::size_t at = percent + 1;
  const bool padded = at < name.size() && name[at] == '0';
  std::size_t width = 0;
  while (at < name.size() && std::isdigit(static_cast<unsigned char>(name[at])))
    width = width * 10 + std::size_t(name[at++] - '0');
  if (at >= name.size() || name[at] != 'd' || (padded && width == 0) || width > 9)
    return std::nullopt;
  const std::string prefix = name.substr(0, percent), suffix = name.substr(at + 1);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::map<long, std::string> numbered;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string file = it->path().filename().string();
    if (file.size() <= prefix.size() + suffix.size() || file.compare(0, prefix.size(), prefix) ||
        file.compare(file.size() - suffix.size(), suffix.size(), suffix))
      continue;
    const std::string digits =
        file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
    if (digits.size() > 9 || !std::all_of(digits.begin(), digits.end(),
                                          [](unsigned char ch) { return std::isdigit(ch) != 0; }))
      continue;
    // What printf would have written: at least `width` digits, zero- or space-padded
    // (a space never is a digit: %Nd sequences match from width digits on), no other
    // leading zeros.
    const bool leading_zero = digits.size() > 1 && digits[0] == '0';
    if (padded ? (digits.size() < width || (digits.size() > width && leading_zero))
               : (leading_zero || digits.size() < width))
      continue;
    if (!it->is_regular_file(ec)) continue;
    numbered[std::stol(digits)] = (dir / file).string();
  }
  std::vector<std::string> files;
  if (numbered.empty()) return files;
  const long start = numbered.count(0) ? 0 : 1;       // patterns may start at 0 or 1
  if (numbered.begin()->first > start) return files;  // as before: nothing at 0 or 1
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
  for (long k = 0; k < span; ++k) {
    if (!files[std::size_t(k)].empty()) continue;
    std::string digits = std::to_string(start + k);
    if (digits.size() < width) digits.insert(0, width - digits.size(), padded ? '0' : ' ');
    files[std::size_t(k)] = (dir / (prefix + digits + suffix)).string();
  }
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
    if (!capture_.open(path_, cv::CAP_ANY) || !capture_.isOpened())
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

std::unique_ptr<FrameSource> FrameSource::open(const std::string& path) {
  namespace fs = std::filesystem;
  if (const std::optional<std::vector<std::string>> files = patternFiles(path)) {
    if (files->empty()) throw Error(path + ": no image matches this pattern");
    return std::make_unique<ImageListSource>(path, *files);
  }
  if (!fs::exists(path)) throw Error(path + ": does not exist");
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
}

}  // namespace hulltrack
