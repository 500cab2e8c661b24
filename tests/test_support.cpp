#include "test_support.hpp"

#include <array>
#include <cstdio>
#include <cstdlib>
// Eigen (through camera.hpp) before OpenCV's Eigen header, which needs it.
#include "hulltrack/camera.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "hulltrack/gpu.hpp"

namespace hulltrack::test {
namespace {

// Every Vulkan validation message fails the test that was running when it arrived.
class ValidationIsFatal : public ::testing::Environment {
 public:
  void SetUp() override {
    setValidationHandler([](const std::string& message) {
      ADD_FAILURE() << "Vulkan validation message: " << message;
    });
  }
};
[[maybe_unused]] const auto* const kValidationEnvironment =
    ::testing::AddGlobalTestEnvironment(new ValidationIsFatal);

}  // namespace

std::filesystem::path dataRoot() {
  if (const char* d = std::getenv("HULLTRACK_DATA"); d && *d) return d;
  return std::filesystem::path(HULLTRACK_SOURCE_DIR) / ".." / "shared" / "data";
}

bool dataAvailable(std::string* why) {
  const auto root = dataRoot();
  if (std::filesystem::exists(root / "README.md")) return true;
  if (why) *why = "reference data not found at " + root.string() + " (../shared/data)";
  return false;
}

std::filesystem::path tempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "test";
  for (char& c : name)
    if (c == '/') c = '_';
  const auto dir = std::filesystem::temp_directory_path() / ("hulltrack-test-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string blenderBinary() {
  if (const char* b = std::getenv("HULLTRACK_BLENDER"); b && b[0]) return b;
  std::string where;
  if (runCommand("command -v blender", &where) != 0) return "";
  while (!where.empty() && (where.back() == '\n' || where.back() == '\r')) where.pop_back();
  return where;
}

int runCli(const std::string& args, std::string* output) {
  return runCommand(std::string("\"") + HULLTRACK_CLI_PATH + "\" " + args, output);
}

void expectRefused(const std::string& args, const std::string& named) {
  expectRefused(args, {named});
}

void expectRefused(const std::string& args, std::initializer_list<std::string> named) {
  std::string log;
  EXPECT_EQ(runCli(args, &log), 1) << args << "\n" << log;
  for (const std::string& n : named) EXPECT_NE(log.find(n), std::string::npos) << args << "\n" << log;
}

int runCommand(const std::string& command_line, std::string* output) {
  const std::string cmd = command_line + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buf;
  std::string out;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<cv::Point2d> projectWithOpenCv(const Camera& cam,
                                           const std::vector<cv::Point3d>& world) {
  const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(cam.distortion.data()));
  cv::Mat R, rvec, tvec;
  cv::eigen2cv(cam.R, R);
  cv::Rodrigues(R, rvec);
  cv::eigen2cv(cam.t, tvec);
  std::vector<cv::Point2d> image;
  cv::projectPoints(world, rvec, tvec, K, dist, image);
  return image;
}

cv::Mat deviationCube(int grey) {
  cv::Mat f(27 * 27, 27, CV_8UC3);
  for (int r = 0; r < 27; ++r)
    for (int g = 0; g < 27; ++g)
      for (int b = 0; b < 27; ++b)
        f.at<cv::Vec3b>(g + 27 * r, b) = cv::Vec3b(uint8_t(grey + b - 13), uint8_t(grey + g - 13),
                                                   uint8_t(grey + r - 13));
  return f;
}

}  // namespace hulltrack::test
