// Writes the fuzzers' seed corpora: real files (the mocap BVH of ../shared/data, the
// utrecht4 calibrations, the tests' fixtures in tests/data) and files the library's own
// writers produce, prefixed with each target's selector byte where it has one.
//
//   fuzz_seeds OUT_DIR DATA_DIR TEST_DATA_DIR
//
// OUT_DIR/<target>/ receives one file per seed (targets: bvh rig dataset joint_file calib
// frame_source). Exit 1 when a real file it expects is missing.
#include <fstream>
#include <iostream>
#include <sstream>

#include "fuzz_support.hpp"
#include "hulltrack/bvh.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/dataset.hpp"
#include "hulltrack/evaluation.hpp"
#include "hulltrack/rig.hpp"

namespace fs = std::filesystem;
using namespace hulltrack;

namespace {

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void seed(const fs::path& out, const std::string& target, const std::string& name,
          const std::string& bytes) {
  fs::create_directories(out / target);
  fuzz::writeFile(out / target / name, bytes);
}

std::string selector(int value) { return std::string(1, char(value)); }

JointTrack smallTrack() {
  JointTrack track;
  track.fps = 25;
  track.extra_joint_names = {"nose"};
  for (int f = 0; f < 3; ++f) {
    JointFrame frame;
    frame.index = f + 1;
    frame.time = f / 25.0;
    frame.phase = f == 0 ? "tpose" : "motion";
    for (int j = 0; j < kJointCount; ++j)
      if (!(f == 1 && j == 4))
        frame.joints[j] = Eigen::Vector3d(0.1 * j, -0.05 * f, 1.0 + 0.01 * j);
    frame.extra_joints = {Eigen::Vector3d(0, 0, 1.7)};
    track.frames.push_back(frame);
  }
  return track;
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc != 4) {
    std::cerr << "usage: fuzz_seeds OUT_DIR DATA_DIR TEST_DATA_DIR\n";
    return 1;
  }
  const fs::path out = argv[1], data = argv[2], test_data = argv[3];
  const fs::path tmp = fuzz::scratchDir();

  // BVH: every real file, whole (libFuzzer's -max_len cuts them to their first part).
  int bvh = 0;
  for (const auto& e : fs::recursive_directory_iterator(data / "mocap"))
    if (e.path().extension() == ".bvh")
      seed(out, "bvh", e.path().filename().string(), slurp(e.path())), ++bvh;
  if (bvh == 0) throw Error((data / "mocap").string() + ": holds no .bvh file");
  {
    std::ostringstream small;
    Bvh b = readBvh(data / "mocap" / "cmu_131_01_metres.bvh");
    b.motion.conservativeResize(2, Eigen::NoChange);
    writeBvh(b, small);
    seed(out, "bvh", "cmu_two_frames.bvh", small.str());
  }

  // Rig files in each FileStorage format, and the real utrecht4 calibrations.
  const Rig rig2 = makeBenchRig(2);
  const char* const rig_ext[] = {".yml", ".yaml", ".xml", ".json"};
  for (int s = 0; s < 4; ++s) {
    saveRig(rig2, tmp / (std::string("rig") + rig_ext[s]));
    seed(out, "rig", std::string("bench2") + rig_ext[s],
         selector(s) + slurp(tmp / (std::string("rig") + rig_ext[s])));
  }
  for (int c = 1; c <= 4; ++c) {
    const fs::path config = data / "utrecht4" / ("cam" + std::to_string(c)) / "config.xml";
    seed(out, "rig", "utrecht_cam" + std::to_string(c) + ".xml", selector(4) + slurp(config));
  }

  // Dataset manifests: one saveDataset writes over the sandbox's frames, and the tests'
  // utrecht4 fixture re-pointed at the sandbox's copies of its layout.
  {
    Dataset d;
    d.rig = makeBenchRig(4);
    d.fps = 25;
    d.volume_min = Eigen::Vector3d(-1, -1, 0);
    d.volume_max = Eigen::Vector3d(1, 1, 2);
    const fs::path dir = tmp / "dataset";
    for (const Camera& c : d.rig.cameras)
      d.cameras.push_back({c.name, dir / c.name / "%06d.png", dir / c.name / "background"});
    d.truth = dir / "truth" / "joints.json";
    saveDataset(d, dir / "manifest.json");
    std::string manifest = slurp(dir / "manifest.json");
    seed(out, "dataset", "bench4.json", manifest);
    std::string utrecht = slurp(test_data / "utrecht4.json");
    for (std::size_t at;
         (at = utrecht.find("../../../shared/data/utrecht4/")) != std::string::npos;)
      utrecht.erase(at, std::string("../../../shared/data/utrecht4/").size());
    for (std::size_t at; (at = utrecht.find("background.avi")) != std::string::npos;)
      utrecht.replace(at, std::string("background.avi").size(), "background");
    for (std::size_t at; (at = utrecht.find("cam1/video.avi")) != std::string::npos;)
      utrecht.replace(at, std::string("cam1/video.avi").size(), "video.avi");
    for (std::size_t at; (at = utrecht.find("/video.avi")) != std::string::npos;)
      utrecht.replace(at, std::string("/video.avi").size(), "/%06d.png");
    seed(out, "dataset", "utrecht4.json", utrecht);
  }

  // Joint files, JSON and CSV.
  writeJointFile(smallTrack(), tmp / "joints.json");
  writeJointFile(smallTrack(), tmp / "joints.csv");
  seed(out, "joint_file", "small.json", selector(0) + slurp(tmp / "joints.json"));
  seed(out, "joint_file", "small.csv", selector(1) + slurp(tmp / "joints.csv"));

  // Calibration formats.
  const Rig rig4 = makeBenchRig(4);
  const char* const cam_ext[] = {".yml", ".xml", ".json"};
  for (int s = 0; s < 3; ++s) {
    const fs::path p = tmp / (std::string("camera") + cam_ext[s]);
    saveOpenCvCamera(rig4.cameras[0], p, 0.25);
    seed(out, "calib", std::string("opencv") + cam_ext[s], selector(s) + slurp(p));
  }
  saveEasyMocap(rig4, tmp / "intri.yml", tmp / "extri.yml");
  seed(out, "calib", "easymocap.yml",
       selector(3) + slurp(tmp / "intri.yml") + "\n==== extri.yml ====\n" +
           slurp(tmp / "extri.yml"));
  saveCalibrationToml(rig4, tmp / "calibration.toml");
  seed(out, "calib", "metres.toml", selector(4) + slurp(tmp / "calibration.toml"));
  saveCalibrationToml(rig4, tmp / "calibration_mm.toml", 0.001);
  seed(out, "calib", "millimetres.toml", selector(5) + slurp(tmp / "calibration_mm.toml"));

  // Frame-source paths into the sandbox (fuzz_support.hpp).
  int n = 0;
  for (const char* path :
       {"cam1/%06d.png", "cam2/%6d.png", "gray/%d.pgm", "cam1", "cam3/background",
        "cam1/000001.png", "video.avi", "mixed", "empty", "notes.txt", "bad.png",
        "missing/%03d.png", "gray/1.pgm", "cam4/000002.png"})
    seed(out, "frame_source", "path" + std::to_string(n++), path);
  return 0;
} catch (const std::exception& e) {
  std::cerr << "fuzz_seeds: " << e.what() << "\n";
  return 1;
}
