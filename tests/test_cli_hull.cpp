#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "hulltrack/dataset.hpp"
#include "hulltrack/ply.hpp"
#include "hulltrack/rig.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

TEST(CliHull, Utrecht4FrameWritesMasksPlyAndReport) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto out = test::tempDir();
  std::string log;
  const int rc = test::runCli(std::string("hull ") + HULLTRACK_SOURCE_DIR +
                                  "/tests/data/utrecht4.json --voxel one-inch --frame 10 --out " +
                                  out.string(),
                              &log);
  ASSERT_EQ(rc, 0) << log;
  const auto report = nlohmann::json::parse(std::ifstream(out / "hull.json"));
  EXPECT_EQ(report["frame"], 10);
  EXPECT_EQ(report["cameras"].size(), 4u);
  EXPECT_GT(report["voxels"].get<int>(), 5000);
  EXPECT_GE(report["mean_iou"].get<double>(), 0.85);
  for (const auto& cam : report["cameras"]) EXPECT_GE(cam["iou"].get<double>(), 0.75) << cam;
  EXPECT_EQ(readPly(out / "voxels.ply").size(), report["voxels"].get<std::size_t>());
  EXPECT_TRUE(std::filesystem::exists(out / "cam3_000010.png"));
}

TEST(CliHull, RigOverrideReplacesTheDatasetsCalibration) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto dir = test::tempDir();
  const std::string manifest = std::string(HULLTRACK_SOURCE_DIR) + "/tests/data/utrecht4.json";
  // The dataset's own rig through a rig file gives the same hull; a rig without one of the
  // dataset's cameras is refused with that camera's name.
  Rig rig = loadDataset(manifest).rig;
  saveRig(rig, dir / "same.yml");
  rig.cameras[2].name = "elsewhere";
  saveRig(rig, dir / "renamed.yml");
  std::string log;
  const std::string common = "hull " + manifest + " --cpu --voxel two-inch --frame 10 --out ";
  ASSERT_EQ(test::runCli(common + (dir / "a").string(), &log), 0) << log;
  ASSERT_EQ(
      test::runCli(common + (dir / "b").string() + " --rig " + (dir / "same.yml").string(), &log),
      0)
      << log;
  EXPECT_NE(log.find("instead of the dataset's"), std::string::npos) << log;
  const auto a = nlohmann::json::parse(std::ifstream(dir / "a" / "hull.json"));
  const auto b = nlohmann::json::parse(std::ifstream(dir / "b" / "hull.json"));
  EXPECT_EQ(a["voxels"], b["voxels"]);
  EXPECT_NEAR(a["mean_iou"].get<double>(), b["mean_iou"].get<double>(), 1e-9);
  EXPECT_EQ(test::runCli(common + (dir / "c").string() + " --rig " + (dir / "renamed.yml").string(),
                         &log),
            1);
  EXPECT_NE(log.find("cam3"), std::string::npos) << log;
}

TEST(CliHull, BadInputIsAClearErrorAndNonZeroExit) {
  const auto dir = test::tempDir();
  std::ofstream(dir / "broken.json") << "{\"hulltrack_dataset\": 1, \"cameras\": 3}";
  std::string log;
  EXPECT_EQ(
      test::runCli("hull " + (dir / "broken.json").string() + " --out " + (dir / "out").string(),
                   &log),
      1);
  EXPECT_NE(log.find("cameras"), std::string::npos) << log;
  EXPECT_EQ(test::runCli("hull " + (dir / "broken.json").string() + " --voxel huge --out x", &log),
            1);
  test::expectRefused("hull " + (dir / "broken.json").string() + " --background-frames -1 --out " +
                          (dir / "out").string(),
                      "--background-frames");
}

TEST(CliRig, WritesTheBenchRig) {
  const auto path = test::tempDir() / "rig.yml";
  std::string log;
  ASSERT_EQ(test::runCli("rig --cameras 6 --out " + path.string(), &log), 0) << log;
  EXPECT_EQ(loadRig(path).size(), 6u);
}

}  // namespace
}  // namespace hulltrack
