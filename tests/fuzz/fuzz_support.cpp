#include "fuzz_support.hpp"

#include <unistd.h>

#include <Eigen/Geometry>
#include <cctype>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "hulltrack/rig.hpp"

namespace hulltrack::fuzz {
namespace fs = std::filesystem;

namespace {

void removeScratch() {
  std::error_code ignored;
  fs::remove_all(scratchDir(), ignored);
}

cv::Mat frame(int width, int height, int value) {
  return cv::Mat(height, width, CV_8UC3, cv::Scalar(value, 255 - value, value / 2));
}

// The utrecht4 per-camera calibration layout, as loadUtrechtCamera reads it.
void writeUtrechtConfig(const Camera& c, const fs::path& path) {
  cv::FileStorage out(path.string(), cv::FileStorage::WRITE);
  const cv::Mat K = (cv::Mat_<float>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  cv::Mat dist(1, 5, CV_32F);
  for (int i = 0; i < 5; ++i) dist.at<float>(i) = float(c.distortion[i]);
  cv::Mat rvec, t;
  cv::eigen2cv(Eigen::Vector3d(c.t * 1000.0), t);  // millimetres
  const Eigen::AngleAxisd aa(c.R);                 // the Rodrigues vector is axis * angle
  cv::eigen2cv(Eigen::Vector3d(aa.axis() * aa.angle()), rvec);
  out << "CameraMatrix" << K << "DistortionCoeffs" << dist << "Rotation" << rvec << "Translation"
      << t;
}

fs::path makeSandbox() {
  const fs::path root = scratchDir() / "sandbox";
  fs::create_directories(root);
  const Rig rig = makeBenchRig(4);
  saveRig(rig, root / "rig.yml");
  for (const Camera& c : rig.cameras) {
    const fs::path dir = root / c.name;
    fs::create_directories(dir / "background");
    for (int i = 0; i < 3; ++i) {
      char name[16];
      std::snprintf(name, sizeof name, "%06d.png", i);
      cv::imwrite((dir / name).string(), frame(16, 12, 40 * i));
    }
    for (int i = 0; i < 2; ++i)
      cv::imwrite((dir / "background" / ("bg" + std::to_string(i) + ".png")).string(),
                  frame(16, 12, 10));
    writeUtrechtConfig(c, dir / "config.xml");
  }
  {
    cv::VideoWriter video((root / "video.avi").string(),
                          cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(16, 12));
    for (int i = 0; i < 3; ++i) video << frame(16, 12, 60 * i);
  }
  fs::create_directories(root / "mixed");
  cv::imwrite((root / "mixed" / "a.png").string(), frame(16, 12, 0));
  cv::imwrite((root / "mixed" / "b.png").string(), frame(8, 6, 0));
  fs::create_directories(root / "gray");
  for (int i = 0; i < 2; ++i)
    cv::imwrite((root / "gray" / (std::to_string(i) + ".pgm")).string(),
                cv::Mat(12, 16, CV_8UC1, cv::Scalar(100)));
  fs::create_directories(root / "empty");
  writeFile(root / "notes.txt", "not a video\n");
  writeFile(root / "bad.png", "\x89PNG\r\n\x1a\n not really");
  fs::create_directories(root / "truth");
  writeFile(root / "truth" / "joints.json", "{\"fps\": 30, \"frames\": []}\n");
  return root;
}

}  // namespace

const fs::path& scratchDir() {
  static const fs::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    fs::path d =
        fs::path(tmp && *tmp ? tmp : "/tmp") / ("hulltrack-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::atexit(removeScratch);
    return d;
  }();
  return dir;
}

void writeFile(const fs::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

const fs::path& sandbox() {
  static const fs::path root = makeSandbox();
  return root;
}

bool leavesSandbox(std::string_view path) {
  if (!path.empty() && path.front() == '/') return true;
  for (const auto& part : fs::path(std::string(path)))
    if (part == "..") return true;
  return false;
}

bool isKnownBadPattern(std::string_view path) {
  int conversions = 0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (path[i] != '%') continue;
    std::size_t j = i + 1;
    if (j < path.size() && path[j] == '0') {
      ++j;
      const std::size_t digits = j;
      while (j < path.size() && std::isdigit(static_cast<unsigned char>(path[j]))) ++j;
      if (j == digits || j - digits > 2) return true;
    }
    if (j >= path.size() || path[j] != 'd') return true;
    if (++conversions > 1) return true;
    i = j;
  }
  return false;
}

}  // namespace hulltrack::fuzz
