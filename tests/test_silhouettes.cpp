// `hulltrack silhouettes` end to end: Wallflower frames in, one PNG mask per frame out,
// GPU and CPU twins agreeing file for file; and its refusals of bad input.
#include <fmt/core.h>

#include <opencv2/imgcodecs.hpp>

#include "test_support.hpp"

namespace hulltrack {
namespace {

std::string wavingTrees() {
  return (test::dataRoot() / "wallflower" / "WavingTrees" / "b%05d.bmp").string();
}

TEST(Silhouettes, WritesOneMaskPerFrameAndTheTwinsAgree) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto dir = test::tempDir();
  const std::string common = fmt::format(
      "silhouettes --background \"{0}\" --background-frames 0:200 --input \"{0}\" --frames "
      "200:248",
      wavingTrees());
  std::string out;
  ASSERT_EQ(test::runCli(common + " --out \"" + (dir / "gpu").string() + "\"", &out), 0) << out;
  EXPECT_NE(out.find("GPU"), std::string::npos) << out;
  EXPECT_NE(out.find("wrote 48 masks"), std::string::npos) << out;
  ASSERT_EQ(test::runCli(common + " --cpu --out \"" + (dir / "cpu").string() + "\"", &out), 0)
      << out;
  EXPECT_NE(out.find("CPU"), std::string::npos) << out;

  for (int i = 200; i < 248; ++i) {
    const std::string name = fmt::format("{:06d}.png", i);
    const cv::Mat g = cv::imread((dir / "gpu" / name).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat c = cv::imread((dir / "cpu" / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(g.empty()) << name;
    ASSERT_FALSE(c.empty()) << name;
    ASSERT_EQ(g.type(), CV_8UC1);
    ASSERT_EQ(g.size(), cv::Size(160, 120));
    EXPECT_EQ(cv::countNonZero(g != c), 0) << name;
    EXPECT_EQ(cv::countNonZero((g != 0) & (g != 255)), 0) << name << " is not 0/255";
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "gpu" / "000199.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "gpu" / "000248.png"));

  // Frame 247 against the hand segmentation (the quality test proper is
  // tests/test_wallflower.cpp; here: the command writes the silhouette, not noise).
  const cv::Mat truth = cv::imread(
      (test::dataRoot() / "wallflower" / "WavingTrees" / "hand_segmented_00247.BMP").string(),
      cv::IMREAD_GRAYSCALE);
  const cv::Mat mask = cv::imread((dir / "gpu" / "000247.png").string(), cv::IMREAD_GRAYSCALE);
  const int tp = cv::countNonZero((truth > 127) & (mask == 255));
  const int fp = cv::countNonZero((truth <= 127) & (mask == 255));
  const int fn = cv::countNonZero((truth > 127) & (mask != 255));
  EXPECT_GT(2.0 * tp / (2.0 * tp + fp + fn), 0.9);
}

TEST(Silhouettes, RefusesBadInput) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto dir = test::tempDir();
  std::filesystem::create_directories(dir / "small");
  std::filesystem::create_directories(dir / "empty");
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir / "small" / fmt::format("{:03d}.png", i)).string(),
                cv::Mat(40, 50, CV_8UC3, cv::Scalar::all(90)));
  auto run = [&](const std::string& args, std::string* out) {
    return test::runCli("silhouettes --out \"" + (dir / "out").string() + "\" " + args, out);
  };
  std::string out;
  // Image sizes differ: both sizes and both sources are named.
  EXPECT_EQ(run(fmt::format("--background \"{}\" --input \"{}\"", wavingTrees(),
                            (dir / "small").string()),
                &out),
            1);
  EXPECT_NE(out.find("160x120"), std::string::npos) << out;
  EXPECT_NE(out.find("50x40"), std::string::npos) << out;
  // An empty input folder.
  EXPECT_EQ(run(fmt::format("--background \"{}\" --input \"{}\"", wavingTrees(),
                            (dir / "empty").string()),
                &out),
            1);
  EXPECT_NE(out.find("no image"), std::string::npos) << out;
  // Ranges: reversed, past the end, not a number.
  const std::string both = fmt::format("--background \"{0}\" --input \"{0}\"", wavingTrees());
  EXPECT_EQ(run(both + " --frames 20:10", &out), 1);
  EXPECT_NE(out.find("20:10"), std::string::npos) << out;
  EXPECT_EQ(run(both + " --frames 5000:5010", &out), 1);
  EXPECT_NE(out.find("5000:5010"), std::string::npos) << out;
  EXPECT_EQ(run(both + " --background-frames x:3", &out), 1);
  EXPECT_NE(out.find("x:3"), std::string::npos) << out;
  // One background frame gives no standard deviation.
  EXPECT_EQ(run(both + " --background-frames 0:1 --frames 0:1 --cpu", &out), 1);
  EXPECT_NE(out.find("at least 2"), std::string::npos) << out;
  // Invalid options are refused up front.
  EXPECT_EQ(run(both + " --learning-rate 2 --cpu", &out), 1);
  EXPECT_NE(out.find("--learning-rate"), std::string::npos) << out;  // the flag, not the field
  EXPECT_EQ(run(both + " --update-interval 0 --cpu", &out), 1);
  EXPECT_NE(out.find("--update-interval"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "000000.png"));
}

}  // namespace
}  // namespace hulltrack
