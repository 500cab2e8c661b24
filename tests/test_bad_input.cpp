// The bad-input table: what a careless or hostile user gives the command line (issue 23),
// each a test of the exit code (exactly 1 for bad input) and of the message naming the
// culprit: the flag, the file, the field or the value as the user wrote it. Beside them,
// the inputs that look odd but are valid (a directory named `take%s`) must work.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/rig_writer.hpp"
#include "hulltrack/camera.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/hull.hpp"
#include "hulltrack/rig.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

namespace fs = std::filesystem;
using test::expectRefused;

// The path in single quotes for the shell (no path here holds a quote).
std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

// A small synthetic dataset in `dir` (4 cameras, 14 frames, 5 empty-scene frames each).
fs::path smallDataset(const fs::path& dir) {
  std::string log;
  const std::string motion = (test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh").string();
  EXPECT_EQ(
      test::runCli("synth --quiet --motion " + q(motion) +
                       " --frames 0:20 --empty-frames 5 --hold 0.2 --blend 0.1 --out " + q(dir),
                   &log),
      0)
      << log;
  return dir / "manifest.json";
}

nlohmann::json readJson(const fs::path& p) { return nlohmann::json::parse(std::ifstream(p)); }
void writeJson(const nlohmann::json& j, const fs::path& p) { std::ofstream(p) << j.dump(2); }

// --- A '%' in a path is part of the name; only one %d / %0Nd in a file name is a pattern.

TEST(BadInput, FramePatternIsOnePercentDInTheFileName) {
  auto p = FramePattern::parse("take%s/cam1/%06d.png");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->name(7), "take%s/cam1/000007.png");
  EXPECT_EQ(p->name(1234567), "take%s/cam1/1234567.png");
  p = FramePattern::parse("frames/img%d.jpg");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->name(12), "frames/img12.jpg");
  for (const char* literal :
       {"cam1/%s.png", "%.0s000000.png", "a/%d_%d.png", "a/%5d.png", "a/%0d.png", "a/%0123d.png",
        "a/%%d.png", "take_100%done/cam1.avi", "a/%n.png", "a/%06x.png", "a/video.avi"})
    EXPECT_FALSE(FramePattern::parse(literal)) << literal;
}

TEST(BadInput, PercentInAPathIsNeverAFormat) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const fs::path dir = test::tempDir();
  const fs::path manifest = smallDataset(dir / "ds");
  const std::string background = q(dir / "ds" / "cam1" / "background");
  // Once a crash (exit 139) and a hang with memory growing.
  expectRefused("silhouettes --cpu --background " + background + " --input 'cam1/%s.png' --out " +
                    q(dir / "m1"),
                "cam1/%s.png");
  expectRefused("silhouettes --cpu --background " + background + " --input " +
                    q(dir / "ds" / "cam1" / "%.0s000000.png") + " --out " + q(dir / "m2"),
                "%.0s000000.png");
  expectRefused("silhouettes --cpu --background " + background + " --input " +
                    q(dir / "ds" / "cam1" / "%07d.png") + " --out " + q(dir / "m3"),
                "no image matches this pattern");
  // A manifest is input from anyone.
  nlohmann::json j = readJson(manifest);
  j["cameras"][1]["video"] = "cam2/%s.png";
  writeJson(j, dir / "ds" / "percent.json");
  expectRefused("hull --cpu " + q(dir / "ds" / "percent.json") + " --out " + q(dir / "h1"),
                {"cameras[1].video", "cam2/%s.png"});
  // A valid dataset in directories with '%' in their names works.
  for (const char* name : {"take%s", "take_100%done", "%n%n%n%n"}) {
    fs::create_directories(dir / name);
    fs::copy(dir / "ds", dir / name / "ds", fs::copy_options::recursive);
    std::string log;
    EXPECT_EQ(test::runCli("hull --cpu --voxel two-inch " + q(dir / name / "ds" / "manifest.json") +
                               " --out " + q(dir / name / "hull"),
                           &log),
              0)
        << name << "\n"
        << log;
    EXPECT_TRUE(fs::exists(dir / name / "hull" / "hull.json")) << name;
  }
  // The run goes through (the clip is too short for the T-pose: exit 2, voxels written).
  std::string log;
  const int rc =
      test::runCli("run --quick --quiet --cpu " + q(dir / "take%s" / "ds" / "manifest.json") +
                       " --out " + q(dir / "take%s" / "run"),
                   &log);
  EXPECT_TRUE(rc == 0 || rc == 2) << log;
  EXPECT_TRUE(fs::exists(dir / "take%s" / "run" / "report.json")) << log;
}

// --- Outputs: checked before the work, never mixed with an earlier command's.

// Entries of `dir` whose name holds ".hulltrack-" (staging left behind).
int stagingLeft(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += e.path().filename().string().find(".hulltrack-") != std::string::npos;
  return n;
}

TEST(BadInput, RunAndSynthNeverMixOldOutputsWithNew) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const fs::path dir = test::tempDir();
  const fs::path manifest = smallDataset(dir / "ds");
  const std::string motion = q(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh");
  // synth into an existing dataset: refused; with --force the old frames past the new end
  // are gone.
  const std::string synth = "synth --quiet --motion " + motion + " --empty-frames 5 --out " +
                            q(dir / "ds") + " --hold 0.2 --blend 0.1 --frames 0:10";
  expectRefused(synth, "is not empty");
  std::string log;
  ASSERT_EQ(test::runCli(synth + " --force", &log), 0) << log;
  const auto truth = readJson(dir / "ds" / "truth" / "joints.json");
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(dir / "ds" / "cam1")) pngs += e.is_regular_file();
  EXPECT_EQ(std::size_t(pngs), truth["frames"].size());
  EXPECT_LT(pngs, 14);

  // run --out: a finished run's directory is refused; --force replaces it whole, so a
  // new run without a skeleton (exit 2) leaves no motion.bvh, eval.json or truth.json.
  const fs::path out = dir / "run";
  ASSERT_EQ(test::runCli("run --quick --quiet --out " + q(out), &log), 0) << log;
  ASSERT_TRUE(fs::exists(out / "motion.bvh"));
  // An eval of that run writes eval/ beside its joints, its own output directory: --force
  // counts it as hulltrack's, and replaces it with the rest (it scored the old run).
  ASSERT_EQ(test::runCli("eval " + q(out / "joints.json") + " --truth " + q(out / "truth.json") +
                             " --no-plots",
                         &log),
            0)
      << log;
  ASSERT_TRUE(fs::exists(out / "eval" / "eval.json"));
  // Frames 10-12 are the walk, after the T-pose and the blend: no initialisation pose.
  const std::string run =
      "run --quick --quiet --cpu --frames 10:13 " + q(manifest) + " --out " + q(out);
  expectRefused(run, "--out " + out.string());
  EXPECT_TRUE(fs::exists(out / "motion.bvh"));  // refused before anything was touched
  EXPECT_EQ(test::runCli(run + " --force", &log), 2) << log;
  for (const char* stale : {"motion.bvh", "eval.json", "truth.json", "eval"})
    EXPECT_FALSE(fs::exists(out / stale)) << stale;
  EXPECT_TRUE(fs::exists(out / "joints.json"));
  // --force never deletes what hulltrack did not write.
  std::ofstream(out / "notes.txt") << "mine";
  expectRefused(run + " --force", "notes.txt");
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  EXPECT_EQ(stagingLeft(dir), 0);
}

TEST(BadInput, OutputPathsAreCheckedBeforeTheWork) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const fs::path dir = test::tempDir();
  const fs::path manifest = smallDataset(dir / "ds");
  const fs::path file = dir / "existing_file";
  std::ofstream(file) << "x";
  const std::string motion = q(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh");
  for (const std::string& command :
       {std::string("run --quick --quiet --out "), "hull --cpu " + q(manifest) + " --out ",
        "synth --quiet --motion " + motion + " --out ",
        "silhouettes --cpu --background " + q(dir / "ds" / "cam1" / "background") + " --input " +
            q(dir / "ds" / "cam1") + " --out ",
        "eval " + q(dir / "ds" / "truth" / "joints.json") + " --truth " + q(dir / "ds") +
            " --out "})
    expectRefused(command + q(file), "is a file, not a directory");
  expectRefused("bench --quick --quiet --json /proc/x", "--json /proc/x");
  expectRefused("bench --quick --quiet --json " + q(dir), "is a directory");
  expectRefused("rig --out /proc/nowhere/rig.yml", "/proc/nowhere/rig.yml");
  expectRefused("calibrate convert --from " + q(dir / "ds" / "rig.yml") + " --to /proc/x.yml",
                "--to /proc/x.yml");
  expectRefused("hull --cpu " + q(manifest) + " --out /proc/hull", "--out /proc/hull");
  // A command that fails after the check leaves neither the directory nor its staging.
  expectRefused("hull --cpu " + q(manifest) + " --frame 999 --out " + q(dir / "h"), "frame 999");
  EXPECT_FALSE(fs::exists(dir / "h"));
  EXPECT_EQ(stagingLeft(dir), 0);
  // eval's outputs too: a second eval into the same directory is refused.
  const std::string eval = "eval " + q(dir / "ds" / "truth" / "joints.json") + " --truth " +
                           q(dir / "ds") + " --no-plots --out " + q(dir / "e");
  std::string log;
  ASSERT_EQ(test::runCli(eval, &log), 0) << log;
  expectRefused(eval, "is not empty");
  EXPECT_EQ(test::runCli(eval + " --force", &log), 0) << log;
}

// --- eval: a joint file that is not what it claims is refused, never averaged over.

// A small joint file in `dir` as `name` (.json or .csv), written by hulltrack itself.
fs::path jointFile(const fs::path& dir, const std::string& name, double fps = 30) {
  JointTrack t;
  t.fps = fps;
  for (int f = 0; f < 5; ++f) {
    JointFrame jf;
    jf.index = f;
    jf.time = f / fps;
    for (int j = 0; j < kJointCount; ++j) jf.joints[j] = Eigen::Vector3d(0.1 * j, 0.01 * f, 1);
    t.frames.push_back(jf);
  }
  writeJointFile(t, dir / name);
  return dir / name;
}

// `file`'s text with the first `from` replaced by `to`, written to `out`.
fs::path edited(const fs::path& file, const std::string& from, const std::string& to,
                const fs::path& out) {
  std::stringstream text;
  text << std::ifstream(file).rdbuf();
  std::string s = text.str();
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  std::ofstream(out) << s;
  return out;
}

TEST(BadInput, EvalRefusesJointFilesThatAreNotWhatTheyClaim) {
  const fs::path dir = test::tempDir();
  const fs::path truth = jointFile(dir, "truth.json");
  const fs::path json = jointFile(dir, "result.json");
  const fs::path csv = jointFile(dir, "result.csv");
  auto eval = [&](const fs::path& result) {
    return "eval " + q(result) + " --truth " + q(truth) + " --no-plots --out " +
           q(dir / ("out_" + result.filename().string()));
  };
  std::string log;
  ASSERT_EQ(test::runCli(eval(json), &log), 0) << log;  // the files themselves are fine
  ASSERT_EQ(test::runCli(eval(csv), &log), 0) << log;
  // JSON: a duplicated joint name, a name that is no joint, only 3 joints.
  expectRefused(eval(edited(json, "\"left_shoulder\"", "\"right_shoulder\"", dir / "dup.json")),
                "'right_shoulder' is listed twice");
  expectRefused(eval(edited(json, "\"right_shoulder\"", "\"rite_shoulder\"", dir / "typo.json")),
                "'rite_shoulder' is not a joint name");
  {
    nlohmann::json j = readJson(json);
    j["joints"] = {"right_shoulder", "left_shoulder", "head"};
    for (auto& f : j["frames"]) f["joints"] = {f["joints"][0], f["joints"][1], f["joints"][14]};
    writeJson(j, dir / "three.json");
  }
  expectRefused(eval(dir / "three.json"), "lacks right_elbow");
  // CSV: a misspelt column, a column twice, a joint's columns missing.
  expectRefused(eval(edited(csv, "right_shoulder_x", "rite_shoulder_x", dir / "typo.csv")),
                "'rite_shoulder_x'");
  expectRefused(eval(edited(csv, "left_hip_y", "left_hip_x", dir / "dup.csv")),
                "column 'left_hip_x' appears twice");
  expectRefused(
      eval(edited(csv, ",head_x,head_y,head_z", ",hair_x,hair_y,hair_z", dir / "nohead.csv")),
      "lacks head_x");
  // Frame rates that differ: index k is another moment in each.
  expectRefused(eval(jointFile(dir, "at60.json", 60)), "60 fps");
  expectRefused(eval(jointFile(dir, "at25.csv", 25)), "25 fps");
  // Flags.
  expectRefused(eval(json) + " --lost-threshold 0", "--lost-threshold");
  expectRefused(eval(json) + " --plot-joint rite_shoulder", "--plot-joint 'rite_shoulder'");
  expectRefused("eval " + q(dir / "none.json") + " --truth " + q(truth), "none.json");
}

// --- Messages name the flag, the file and the field as the user wrote them.

// Expects `args` refused, naming `named`, with our message as the first line (no library's
// lines before it) and no number of the type's limits (DBL_MAX printed as 309 digits).
void expectRefusedPlainly(const std::string& args, std::initializer_list<std::string> named) {
  std::string log;
  EXPECT_EQ(test::runCli(args, &log), 1) << args << "\n" << log;
  for (const std::string& n : named) EXPECT_NE(log.find(n), std::string::npos) << args << "\n" << log;
  EXPECT_EQ(log.find("179769313486"), std::string::npos) << args << "\n" << log;
  EXPECT_EQ(log.find("Options:"), std::string::npos) << args << "\n" << log;  // internals
  const std::string first = log.substr(0, log.find('\n'));
  EXPECT_TRUE(first.rfind("error: ", 0) == 0 || first.rfind("--", 0) == 0 ||
              first.rfind("Could not convert: --", 0) == 0)
      << args << "\n"
      << log;
}
void expectRefusedPlainly(const std::string& args, const std::string& named) {
  expectRefusedPlainly(args, {named});
}

TEST(BadInput, FlagsAndCommandsAreNamedAsWritten) {
  // An unknown or abbreviated flag is named (it was "dataset: File does not exist").
  expectRefusedPlainly("run --vox two-inch",
                       {"--vox is not an option of hulltrack run", "did you mean --voxel"});
  expectRefusedPlainly("hull --frmae 3 x.json --out y", "--frmae");
  // An unknown command is named, with the list (it was "A subcommand is required").
  expectRefusedPlainly("frobnicate", {"'frobnicate' is not a command of hulltrack",
                                      "silhouettes, hull, synth, eval, calibrate, run, bench"});
  expectRefusedPlainly("calibrate intrinsic",
                       "'intrinsic' is not a command of hulltrack calibrate");
  // Ranges in words, with the flag (they were DBL_MAX in 309 digits, or a struct's field).
  expectRefusedPlainly("run --quick --follow-margin -1", "--follow-margin: must be >= 0, got -1");
  expectRefusedPlainly("run --quick --follow-margin nan", "--follow-margin");
  expectRefusedPlainly("bench --quick --follow-margin inf", "--follow-margin");
  expectRefusedPlainly("run --quick --noise -1", "--noise: must be in [0, 100]");
  expectRefusedPlainly("run --quick --update-interval 1.5", "--update-interval");
  expectRefusedPlainly("run --quick --background-frames x", "--background-frames: 'x' is not");
  expectRefusedPlainly("hull x.json --out y --min-cameras -2", "--min-cameras");
  expectRefusedPlainly("calibrate intrinsics --board chess:9x6:0.025 --input x --out y --step -1",
                       "--step");
  for (const char* flag : {"--sigma -1", "--sigma 101", "--min-threshold 0", "--learning-rate 2",
                           "--update-interval 0", "--min-blob -1", "--max-hole -5"})
    expectRefusedPlainly(std::string("silhouettes --cpu --background a --input b --out c ") + flag,
                         std::string(flag).substr(0, std::string(flag).find(' ')) + ": must be");
}

TEST(BadInput, ManifestAndFramesAreBlamedWhereTheyAreWrong) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const fs::path dir = test::tempDir();
  const fs::path manifest = smallDataset(dir / "ds");
  // A camera listed twice is the manifest's fault, not the rig's.
  nlohmann::json j = readJson(manifest);
  j["cameras"][2]["name"] = "cam1";
  writeJson(j, dir / "ds" / "twice.json");
  expectRefusedPlainly("hull --cpu " + q(dir / "ds" / "twice.json") + " --out " + q(dir / "h"),
                       {"cameras[2].name", "'cam1' is listed twice"});
  // Every frame of one camera at the wrong size: bad input (exit 1, naming the camera), not
  // "stopped early at frame 0" (exit 3) with a claim of voxels.ply (frame -1).
  const fs::path small = dir / "ds" / "cam3_small";
  fs::create_directories(small);
  for (const auto& e : fs::directory_iterator(dir / "ds" / "cam3")) {
    if (!e.is_regular_file()) continue;
    const cv::Mat img = cv::imread(e.path().string());
    cv::Mat half;
    cv::resize(img, half, img.size() / 2);
    cv::imwrite((small / e.path().filename()).string(), half);
  }
  j = readJson(manifest);
  j["cameras"][2]["video"] = "cam3_small/%06d.png";
  writeJson(j, dir / "ds" / "small.json");
  std::string log;
  for (const std::string& command :
       {"run --quick --quiet --cpu " + q(dir / "ds" / "small.json") + " --out " + q(dir / "r"),
        "hull --cpu " + q(dir / "ds" / "small.json") + " --out " + q(dir / "h")}) {
    EXPECT_EQ(test::runCli(command, &log), 1) << command << "\n" << log;
    EXPECT_NE(log.find("camera 'cam3'"), std::string::npos) << log;
    EXPECT_NE(log.find("320x240"), std::string::npos) << log;
    EXPECT_EQ(log.find("frame -1"), std::string::npos) << log;
  }
  EXPECT_FALSE(fs::exists(dir / "r"));
  // A PNG cut short is named without libpng's line before ours.
  fs::copy(dir / "ds" / "cam1" / "background", dir / "bg");
  {
    std::ifstream in(dir / "ds" / "cam1" / "000003.png", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(dir / "bg" / "000002.png", std::ios::binary) << bytes.substr(0, 3000);
  }
  expectRefusedPlainly("silhouettes --cpu --background " + q(dir / "bg") + " --input " +
                           q(dir / "ds" / "cam1") + " --out " + q(dir / "m"),
                       "000002.png: not a readable image");
  // A video that is none: no GStreamer or OpenCV lines before ours.
  std::ofstream(dir / "junk.avi") << "junk";
  expectRefusedPlainly("silhouettes --cpu --background " + q(dir / "junk.avi") + " --input " +
                           q(dir / "ds" / "cam1") + " --out " + q(dir / "m"),
                       "junk.avi: cannot be opened as a video");
}

// --- Absurd rigs and voxel sizes are refused up front, saying what they would need.

TEST(BadInput, ImplausibleRigsAreRefused) {
  const fs::path dir = test::tempDir();
  auto withCamera = [&](const std::string& name, const std::function<void(Camera&)>& change) {
    Rig rig = makeBenchRig(4);
    change(rig.cameras[1]);
    // saveRig validates: written without it.
    detail::writeRigFile(rig, dir / name);
    return dir / name;
  };
  const std::string motion = q(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh");
  auto synth = [&](const fs::path& rig) {
    return "synth --quiet --motion " + motion + " --rig " + q(rig) + " --out " + q(dir / "out");
  };
  expectRefused(synth(withCamera("k1.yml", [](Camera& c) { c.distortion[0] = 1e6; })),
                "camera 'cam2': field 'distortion_coefficients'");
  expectRefused(synth(withCamera("p1.yml", [](Camera& c) { c.distortion[2] = 5; })), "p1 5");
  expectRefused(synth(withCamera("f.yml", [](Camera& c) { c.fx = c.fy = 1e9; })),
                "focal length of 1e+09 px");
  expectRefused(synth(withCamera("f0.yml", [](Camera& c) { c.fx = 2; })), "focal length of 2 px");
  expectRefused(synth(withCamera("cx.yml", [](Camera& c) { c.cx = 5000; })), "principal point");
  // 1,000 cameras (synth grew to 5.5 GB): up to 64.
  {
    Rig many = makeBenchRig(64);
    saveRig(many, dir / "64.yml");
    EXPECT_EQ(loadRig(dir / "64.yml").size(), 64u);
    many.cameras.push_back(many.cameras[0]);
    many.cameras.back().name = "cam65";
    EXPECT_THROW(saveRig(many, dir / "65.yml"), Error);
  }
  {
    std::ofstream out(dir / "1000.yml");
    out << "%YAML:1.0\n---\ncameras:\n";
    const Camera c = makeBenchRig(1).cameras[0];
    for (int i = 0; i < 1000; ++i)
      out << fmt::format(
          "  - {{ name: c{}, image_width: 640, image_height: 480,\n"
          "      camera_matrix: !!opencv-matrix {{ rows: 3, cols: 3, dt: d, data: [ 520., 0., "
          "319.5, 0., 520., 239.5, 0., 0., 1. ] }},\n"
          "      distortion_coefficients: !!opencv-matrix {{ rows: 1, cols: 5, dt: d, data: [ "
          "0., 0., 0., 0., 0. ] }},\n"
          "      rotation: !!opencv-matrix {{ rows: 3, cols: 3, dt: d, data: [ 1., 0., 0., 0., "
          "1., 0., 0., 0., 1. ] }},\n"
          "      translation: !!opencv-matrix {{ rows: 3, cols: 1, dt: d, data: [ 0., 0., 3. ] "
          "}} }}\n",
          i);
  }
  expectRefused(synth(dir / "1000.yml"), "rig has 1000 cameras; hulltrack takes up to 64");
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(BadInput, VoxelSizesTheMachineCannotHoldAreRefusedUpFront) {
  // --voxel 0.002 over the bench box: 10^9 voxels, ended in std::bad_alloc after the work.
  for (const std::string& command : {std::string("run --quick --quiet --voxel 0.002"),
                                     std::string("run --quick --quiet --cpu --voxel 0.002"),
                                     std::string("bench --quick --quiet --voxels 0.002")}) {
    std::string log;
    EXPECT_EQ(test::runCli(command, &log), 1) << command << "\n" << log;
    EXPECT_NE(log.find("voxel size 0.002"), std::string::npos) << log;
    EXPECT_NE(log.find("GB"), std::string::npos) << log;
    EXPECT_EQ(log.find("bad_alloc"), std::string::npos) << log;
  }
  // The bound itself: the bench box at two-inch, four cameras, is well under a gigabyte.
  EXPECT_LT(VoxelLut::hostBytes(VoxelGrid::benchVolume(kTwoInch).count(), 4), std::size_t(1e9));
  EXPECT_GT(VoxelLut::hostBytes(VoxelGrid::benchVolume(0.002).count(), 4), std::size_t(50e9));
}

}  // namespace
}  // namespace hulltrack
