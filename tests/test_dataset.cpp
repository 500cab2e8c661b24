#include <gtest/gtest.h>

#include <fstream>

#include "hulltrack/dataset.hpp"
#include "hulltrack/error.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

TEST(Dataset, ManifestRoundTrip) {
  const auto dir = test::tempDir();
  Dataset d;
  d.rig = makeBenchRig(2);
  d.fps = 60;
  d.volume_min = Eigen::Vector3d(-1, -1, 0);
  d.volume_max = Eigen::Vector3d(1, 1, 2);
  for (const Camera& c : d.rig.cameras)
    d.cameras.push_back({c.name, dir / c.name / "%06d.png", dir / c.name / "background"});
  d.truth = dir / "truth" / "joints.json";
  saveDataset(d, dir / "manifest.json");
  const Dataset back = loadDataset(dir / "manifest.json");
  ASSERT_EQ(back.cameras.size(), 2u);
  EXPECT_EQ(back.cameras[1].name, "cam2");
  EXPECT_EQ(back.cameras[1].video, (dir / "cam2" / "%06d.png").lexically_normal());
  EXPECT_EQ(back.fps, 60);
  EXPECT_EQ(*back.volume_max, Eigen::Vector3d(1, 1, 2));
  EXPECT_EQ(*back.truth, (dir / "truth" / "joints.json").lexically_normal());
  EXPECT_LT((back.rig.cameras[0].R - d.rig.cameras[0].R).norm(), 1e-12);
}

TEST(Dataset, BadManifestNamesTheField) {
  const auto dir = test::tempDir();
  const auto write = [&](const std::string& text) {
    std::ofstream(dir / "m.json") << text;
    return dir / "m.json";
  };
  auto message = [&](const std::string& text) {
    try {
      loadDataset(write(text));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{ not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(message("{\"x\": 1}").find("hulltrack_dataset"), std::string::npos);
  EXPECT_NE(message("{\"hulltrack_dataset\": 1, \"cameras\": []}").find("cameras"),
            std::string::npos);
  EXPECT_NE(message("{\"hulltrack_dataset\": 1, \"volume\": {\"min\": [0,0], \"max\": [1,1,1]},"
                    " \"cameras\": [{\"name\": \"a\"}]}")
                .find("volume.min"),
            std::string::npos);
}

}  // namespace
}  // namespace hulltrack
