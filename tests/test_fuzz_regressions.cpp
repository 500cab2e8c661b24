// The fuzzers' findings (tests/fuzz, README "Sanitizers and fuzzers"), each as the input
// that crashed, hung or leaked, fed through the public API: every one must now end in a
// clean hulltrack::Error that names the file, and the field where there is one.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "hulltrack/bvh.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/dataset.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/rig.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

// Writes `bytes` to `name` in the running test's temporary directory, which is emptied
// on the test's first call only (test::tempDir() empties it on every call).
std::filesystem::path writeFile(const std::string& name, const std::string& bytes) {
  static std::string test_seen;
  static std::filesystem::path dir;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string test = std::string(info->test_suite_name()) + "." + info->name();
  if (test != test_seen) dir = test::tempDir(), test_seen = test;
  const auto path = dir / name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// Expects `load` to throw a hulltrack::Error whose message holds every one of `named`.
void expectError(const std::function<void()>& load, std::initializer_list<std::string> named) {
  try {
    load();
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    for (const std::string& n : named)
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what() << "\nlacks: " << n;
  }
}

const char* const kCameraYml = R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 520., 0., 319.5, 0., 520., 239.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.05, 0.01, 0., 0., 0. ]
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

// fuzz_rig: OpenCV 4.6's XML parser dereferences a null pointer on a NUL byte (exit 139).
TEST(FuzzFindings, CalibrationFileWithANulByteIsRefusedBeforeOpenCvParsesIt) {
  const std::string xml = std::string("<?xml version=") + std::string(40, '\0') +
                          "\"1.0\"?>\n<opencv_storage>\n<units>metres</units>\n</opencv_storage>\n";
  const auto rig = writeFile("rig.xml", xml);
  expectError([&] { loadRig(rig); }, {rig.string(), "NUL byte at offset 14"});
  expectError([&] { loadUtrechtCamera(rig, "cam1", 644, 486); }, {rig.string(), "NUL byte"});
  expectError([&] { loadOpenCvCamera(rig, "cam1"); }, {rig.string(), "NUL byte"});
  const auto intri =
      writeFile("intri.yml", "%YAML:1.0\n---\nnames: [\"a\"]\n" + std::string(1, '\0'));
  const auto extri = writeFile("extri.yml", "%YAML:1.0\n---\nnames: [\"a\"]\n");
  expectError([&] { loadEasyMocap(intri, extri); }, {intri.string(), "NUL byte"});
}

// fuzz_calib: a matrix declaring rows x cols far beyond its data made OpenCV allocate
// rows x cols first (48 GB for the fuzzer's input: out of memory under ASan).
TEST(FuzzFindings, MatrixDeclaringAHugeSizeIsRefusedBeforeItIsAllocated) {
  const std::string huge =
      replaced(replaced(kCameraYml, "rows: 3", "rows: 100000"), "cols: 3", "cols: 100000");
  const auto camera = writeFile("camera.yml", huge);
  expectError([&] { loadOpenCvCamera(camera, "cam"); },
              {camera.string(), "field 'camera_matrix'", "declares a 100000x100000 matrix"});
  const auto rig = writeFile("rig.yml", R"(%YAML:1.0
---
units: metres
cameras:
  - name: cam1
    image_width: 640
    image_height: 480
    camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 520., 0., 319.5, 0., 520., 239.5, 0., 0., 1. ]
    distortion_coefficients: !!opencv-matrix
      rows: 1
      cols: 5
      dt: d
      data: [ -0.05, 0.01, 0., 0., 0. ]
    rotation: !!opencv-matrix
      rows: 50000
      cols: 60000
      dt: d
      data: [ 0., 0., 0. ]
    translation: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 0., 0., 3. ]
)");
  expectError([&] { loadRig(rig); },
              {rig.string(), "camera 'cam1'", "field 'rotation'", "declares a 50000x60000 matrix"});
  const auto rows_text =
      writeFile("camera_rows.yml", replaced(kCameraYml, "rows: 3", "rows: three"));
  expectError([&] { loadOpenCvCamera(rows_text, "cam"); },
              {"field 'camera_matrix'", "'rows' and 'cols' must be integers"});
}

// fuzz_calib: an image size beyond int (1e300) was converted to int (undefined behaviour).
TEST(FuzzFindings, ImageSizeBeyondAnIntIsRefused) {
  const auto camera =
      writeFile("camera.yml", replaced(kCameraYml, "image_width: 640", "image_width: 1e300"));
  expectError([&] { loadOpenCvCamera(camera, "cam"); },
              {camera.string(), "field 'image_width'", "must be a positive integer"});
}

// fuzz_rig: an empty key after a sequence item makes OpenCV's YAML parser throw
// std::length_error (not a cv::Exception) from FileStorage::open.
TEST(FuzzFindings, YamlThatOpenCvFailsOnWithAStandardExceptionIsRefused) {
  const std::string yml = "%YAML:1.0\n   -\n      a: 1\n      : 3";
  const auto rig = writeFile("rig.yml", yml);
  expectError([&] { loadRig(rig); }, {rig.string(), "does not parse as OpenCV FileStorage"});
  const auto camera = writeFile("camera.yml", yml);
  expectError([&] { loadOpenCvCamera(camera, "cam"); },
              {camera.string(), "cannot be opened as OpenCV FileStorage"});
}

// fuzz_frame_source: a path component past the file system's limit made
// std::filesystem throw filesystem_error ("File name too long") out of FrameSource::open.
TEST(FuzzFindings, FramePathTheSystemRefusesIsAnError) {
  const std::string path = (test::tempDir() / std::string(300, 'a')).string() + "/000000.png";
  expectError([&] { FrameSource::open(path); }, {path, "cannot be read", "File name too long"});
  expectError([&] { FrameSource::open(path.substr(0, path.size() - 11)); },
              {"cannot be read", "File name too long"});
}

// fuzz_joint_file: nlohmann json reports a number beyond double ("2002E1000") as
// out_of_range, not parse_error, which escaped the readers' catch.
TEST(FuzzFindings, JsonNumberBeyondADoubleIsInvalidJson) {
  const auto joints = writeFile("joints.json", R"({"hulltrack_joints": 1, "fps": 2002E1000})");
  expectError([&] { readJointFile(joints); }, {joints.string(), "not valid JSON", "2002E1000"});
  expectError([&] { readTruth(joints); }, {joints.string(), "not valid JSON", "2002E1000"});
  const auto manifest = writeFile("manifest.json", R"({"hulltrack_dataset": 1, "fps": 1e400})");
  expectError([&] { loadDataset(manifest); }, {manifest.string(), "not valid JSON", "1e400"});
}

// fuzz_rig: a camera entry that is not a map made FileNode::operator[] throw cv::Exception
// (an assertion in OpenCV) out of loadRig.
TEST(FuzzFindings, RigCameraThatIsNotAMapIsRefused) {
  const auto rig = writeFile("rig.yml", "%YAML:1.0\n---\nunits: metres\ncameras:\n  - 5\n");
  expectError([&] { loadRig(rig); }, {rig.string(), "camera '#0'", "not a map"});
}

// fuzz_rig: a file whose top level is a sequence made FileStorage::operator[] throw
// cv::Exception (an assertion) for the first field looked up.
TEST(FuzzFindings, CalibrationFileWhoseTopLevelIsNotAMapIsRefused) {
  const auto rig = writeFile("rig.yml", "%YAML:1.0\n- 1\n- 2\n");
  expectError([&] { loadRig(rig); }, {rig.string(), "top level is not a map"});
  expectError([&] { loadOpenCvCamera(rig, "cam"); }, {rig.string(), "top level is not a map"});
  expectError([&] { loadUtrechtCamera(rig, "cam", 644, 486); }, {"top level is not a map"});
}

// fuzz_calib: toml++ 3.3's whitespace test reaches __builtin_unreachable for most non-ASCII
// code points; "º" (U+00BA) after a value got there (undefined behaviour). Such files are
// refused before toml++ reads them; non-ASCII inside strings, where TOML allows it, stays.
TEST(FuzzFindings, TomlWithANonAsciiCharacterOutsideAStringIsRefused) {
  const std::string body = "[cam_1]\nname = \"cam_1\"\nsize = [ 640, 480 ]\u00ba\n";
  const auto toml = writeFile("calibration.toml", body);
  expectError([&] { loadCalibrationToml(toml); },
              {toml.string(), "not valid TOML (line 3)", "non-ASCII character outside a string"});
  const auto key = writeFile("key.toml", "[cam_1]\nn\u00e4me = 1\n");
  expectError([&] { loadCalibrationToml(key); }, {"line 2", "non-ASCII"});
  // A quote straight after a number opens no string: toml++ scans on into the bytes after.
  const auto quotes = writeFile("quotes.toml", "[cam_1]\nk = [ -0.05\"\"\"\"\ufefb ]\n");
  expectError([&] { loadCalibrationToml(quotes); }, {"line 2", "non-ASCII"});
  const auto escape = writeFile("escape.toml", "[cam_1]\nname = \"\"\"a\\ \u00e9\"\"\"\n");
  expectError([&] { loadCalibrationToml(escape); }, {"line 2", "after a backslash"});
  const auto next_line = writeFile("next_line.toml", "[cam_1]\nname = \"\"\"a\\ \n\ufefd\"\"\"\n");
  expectError([&] { loadCalibrationToml(next_line); }, {"after a backslash"});

  Rig rig = makeBenchRig(2);
  rig.cameras[0].name = "Kamera-S\u00fcd # \"\u00e9\"";
  rig.cameras[1].name = "\u041a\u0430\u043c\u0435\u0440\u0430";  // Cyrillic
  const auto named = test::tempDir() / "named.toml";
  saveCalibrationToml(rig, named);
  const Rig back = loadCalibrationToml(named);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back.cameras[0].name, rig.cameras[0].name);
  EXPECT_EQ(back.cameras[1].name, rig.cameras[1].name);
}

}  // namespace
}  // namespace hulltrack
