// Writes a synthetic sequence as a dataset directory that loadDataset() reads.
#include <fmt/core.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "hulltrack/dataset.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack {

JointFrame truthJointFrame(const FrameTruth& t) {
  JointFrame jf;
  jf.index = t.index;
  jf.time = t.time;
  jf.phase = t.phase;
  for (int j = 0; j < kJointCount; ++j) jf.joints[j] = t.joints[j];
  return jf;
}

void writeSyntheticDataset(const SyntheticScene& scene, const std::filesystem::path& directory,
                           const DatasetWriteOptions& options,
                           const std::function<void(int, int)>& progress) {
  namespace fs = std::filesystem;
  if (options.png_compression < 0 || options.png_compression > 9)
    throw Error("dataset: PNG compression level must be 0..9");
  const Rig& rig = scene.rig();
  std::error_code ec;
  fs::create_directories(directory / "truth", ec);
  if (ec) throw Error(directory.string() + ": cannot be created: " + ec.message());
  for (const Camera& cam : rig.cameras) fs::create_directories(directory / cam.name / "background");

  const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, options.png_compression};
  auto writeAll = [&](const std::vector<cv::Mat>& images, const std::string& subdir, int index) {
    std::vector<std::string> failed(rig.size());
    cv::parallel_for_(cv::Range(0, static_cast<int>(rig.size())), [&](const cv::Range& r) {
      for (int c = r.start; c < r.end; ++c) {
        const fs::path file =
            directory / rig.cameras[c].name / subdir / fmt::format("{:06d}.png", index);
        if (!cv::imwrite(file.string(), images[c], png)) failed[c] = file.string();
      }
    });
    for (const std::string& f : failed)
      if (!f.empty()) throw Error(f + ": cannot be written");
  };

  const int empty_frames = scene.emptySceneFrameCount();
  const int total = empty_frames + scene.frameCount();
  std::vector<cv::Mat> images;
  for (int k = 0; k < empty_frames; ++k) {
    scene.renderEmptyScene(k, images);
    writeAll(images, "background", k);
    if (progress) progress(k + 1, total);
  }

  JointTrack truth;
  truth.fps = scene.fps();
  truth.extra_joint_names = scene.bvhJointNames();
  for (int f = 0; f < scene.frameCount(); ++f) {
    scene.render(f, images);
    writeAll(images, "", f);
    const FrameTruth t = scene.truth(f);
    JointFrame jf = truthJointFrame(t);
    jf.extra_joints = t.bvh_joints;
    truth.frames.push_back(std::move(jf));
    if (progress) progress(empty_frames + f + 1, total);
  }
  writeJointFile(truth, directory / "truth" / "joints.json");
  writeJointFile(truth, directory / "truth" / "joints.csv");

  Dataset d;
  d.rig = rig;
  d.fps = scene.fps();
  d.volume_min = options.volume_min;
  d.volume_max = options.volume_max;
  for (const Camera& cam : rig.cameras)
    d.cameras.push_back({cam.name, directory / cam.name / "%06d.png",
                         directory / cam.name / "background" / "%06d.png"});
  d.truth = directory / "truth" / "joints.json";
  saveDataset(d, directory / "manifest.json");
}

}  // namespace hulltrack
