#pragma once
// Shared helpers for the GoogleTest suite.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <initializer_list>
#include <string>
#include <vector>

namespace hulltrack {
struct Camera;
}

namespace hulltrack::test {

// Root of ../shared/data (from HULLTRACK_DATA, set by ctest). When the data is absent the
// calling test is skipped, unless HULLTRACK_REQUIRE_DATA=1 (as in CI), where it fails.
// Tests that read it start with HULLTRACK_SKIP_WITHOUT_DATA();
std::filesystem::path dataRoot();
bool dataAvailable(std::string* why);

// A fresh, empty temporary directory unique to the running test.
std::filesystem::path tempDir();

// Runs `command_line` through the shell; returns the exit code (-1 when it did not exit)
// and fills `output` (stdout and stderr together).
int runCommand(const std::string& command_line, std::string* output);
// Runs the hulltrack command line with `args`, as runCommand.
int runCli(const std::string& args, std::string* output);
// Expects hulltrack `args` to be refused as bad input: exit code 1 and `named` (the
// flag, value or file at fault) in its output.
void expectRefused(const std::string& args, const std::string& named);
// The same, the output naming each of `named` (one run of the command).
void expectRefused(const std::string& args, std::initializer_list<std::string> named);

// The Blender to run: $HULLTRACK_BLENDER, else `blender` on PATH; "" when there is none.
// Tests that run it start with HULLTRACK_BLENDER_OR_SKIP(binary): skipped without one,
// unless HULLTRACK_REQUIRE_BLENDER=1 (as in CI, which installs it), where they fail.
std::string blenderBinary();

// OpenCV's projection of world points through `cam` (cv::projectPoints with the camera's
// K, distortion and Rodrigues of R): the reference hulltrack's camera model must match.
std::vector<cv::Point2d> projectWithOpenCv(const Camera& cam, const std::vector<cv::Point3d>& world);

// Every colour in the cube of +-13 levels around the grey (grey, grey, grey), one per
// pixel of a 27 x 729 CV_8UC3 image: pixel (b, g + 27 r) holds grey + (b, g, r) - 13.
// The background tests classify it against a model of that grey, across the floor's
// certain radius (BackgroundFixedPoint::certain_q2).
cv::Mat deviationCube(int grey);

}  // namespace hulltrack::test

#define HULLTRACK_SKIP_WITHOUT_DATA()                                             \
  do {                                                                            \
    std::string why_;                                                             \
    if (!::hulltrack::test::dataAvailable(&why_)) {                               \
      if (const char* r = std::getenv("HULLTRACK_REQUIRE_DATA"); r && r[0] == '1') \
        FAIL() << why_;                                                           \
      GTEST_SKIP() << why_;                                                       \
    }                                                                             \
  } while (0)

// Declares `binary`, the Blender to run, or skips (fails under HULLTRACK_REQUIRE_BLENDER=1).
#define HULLTRACK_BLENDER_OR_SKIP(binary)                                              \
  const std::string binary = ::hulltrack::test::blenderBinary();                      \
  do {                                                                                \
    if (binary.empty()) {                                                             \
      if (const char* r = std::getenv("HULLTRACK_REQUIRE_BLENDER"); r && r[0] == '1') \
        FAIL() << "no blender on PATH (apt-get install blender)";                     \
      GTEST_SKIP() << "no blender on PATH (apt-get install blender)";                 \
    }                                                                                 \
  } while (0)
