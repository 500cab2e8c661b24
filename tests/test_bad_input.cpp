// The bad-input table: what a careless or hostile user gives the command line (issue 23),
// each a test of the exit code (exactly 1 for bad input) and of the message naming the
// culprit: the flag, the file, the field or the value as the user wrote it. Beside them,
// the inputs that look odd but are valid (a directory named `take%s`) must work.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hulltrack/frame_source.hpp"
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
                "cameras[1].video");
  expectRefused("hull --cpu " + q(dir / "ds" / "percent.json") + " --out " + q(dir / "h1"),
                "cam2/%s.png");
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
  const std::string run = "run --quick --quiet --cpu " + q(manifest) + " --out " + q(out);
  expectRefused(run, "--out " + out.string());
  EXPECT_TRUE(fs::exists(out / "motion.bvh"));  // refused before anything was touched
  EXPECT_EQ(test::runCli(run + " --force", &log), 2) << log;
  for (const char* stale : {"motion.bvh", "eval.json", "truth.json"})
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

}  // namespace
}  // namespace hulltrack
