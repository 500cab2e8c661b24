#include <fmt/core.h>
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "hulltrack/dataset.hpp"
#include "hulltrack/dataset_reader.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/frame_source.hpp"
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

// A numbered image sequence with a gap: frame 2's file missing. The sequence runs to its
// highest number; reading the gap is an error naming the file it lacks, and the frames
// after it read again (a camera that comes back). A path with a '%' that is no %d / %0Nd
// is a plain path, never a format string.
TEST(FrameSource, NumberedPatternKeepsGapsAndIsNoFormatString) {
  const std::filesystem::path dir = test::tempDir();
  const cv::Mat image(6, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  for (int i : {0, 1, 3, 4}) cv::imwrite((dir / fmt::format("{:04d}.png", i)).string(), image);
  cv::imwrite((dir / "notes.png").string(), image);  // matches no number
  auto source = FrameSource::open((dir / "%04d.png").string());
  EXPECT_EQ(source->count(), 5);
  EXPECT_EQ(source->size(), cv::Size(8, 6));
  cv::Mat frame;
  EXPECT_TRUE(source->read(1, frame));
  try {
    source->read(2, frame);
    ADD_FAILURE() << "the gap was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("0002.png: missing"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(source->read(3, frame));
  EXPECT_EQ(frame.size(), cv::Size(8, 6));
  EXPECT_FALSE(source->read(5, frame));
  // Other widths are other names: %06d finds none of these.
  EXPECT_THROW(FrameSource::open((dir / "%06d.png").string()), Error);
  for (const char* bad : {"%s.png", "%04d_%d.png", "%n.png"}) {
    try {
      FrameSource::open((dir / bad).string());
      ADD_FAILURE() << bad << " opened";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

// DatasetReader reports each camera without a usable frame, with the reason, and goes on;
// a camera whose images are all of another size than its calibration is refused up front.
TEST(DatasetReader, ReportsEachMissingCameraWithItsReasonAndRefusesAWrongSizedCamera) {
  const std::filesystem::path dir = test::tempDir();
  Dataset d;
  d.rig = makeBenchRig(2);  // 640x480
  const cv::Mat full(480, 640, CV_8UC3, cv::Scalar(50, 60, 70)), small(240, 320, CV_8UC3);
  for (const char* cam : {"cam1", "cam2"}) {
    std::filesystem::create_directories(dir / cam);
    d.cameras.push_back({cam, dir / cam / "%06d.png", dir / cam / "%06d.png"});
  }
  for (int i = 0; i < 4; ++i) cv::imwrite((dir / fmt::format("cam1/{:06d}.png", i)).string(), full);
  cv::imwrite((dir / "cam2/000000.png").string(), full);  // then 1 missing, 2 wrong size
  cv::imwrite((dir / "cam2/000002.png").string(), small);
  DatasetReader reader(d);
  EXPECT_EQ(reader.frameCount(), 4);
  std::vector<cv::Mat> frames;
  std::vector<std::string> missing;
  ASSERT_TRUE(reader.read(0, frames, missing));
  EXPECT_EQ(missing, (std::vector<std::string>{"", ""}));
  ASSERT_TRUE(reader.read(1, frames, missing));
  EXPECT_FALSE(frames[0].empty());
  EXPECT_TRUE(frames[1].empty());
  EXPECT_NE(missing[1].find("000001.png: missing"), std::string::npos) << missing[1];
  ASSERT_TRUE(reader.read(2, frames, missing));
  EXPECT_TRUE(frames[1].empty());
  EXPECT_NE(missing[1].find("000002.png: image is 320x240"), std::string::npos) << missing[1];
  ASSERT_TRUE(reader.read(3, frames, missing));
  EXPECT_NE(missing[1].find("ended before frame 3"), std::string::npos) << missing[1];
  EXPECT_FALSE(reader.read(4, frames, missing));  // every camera past its end
  // The strict read names the camera.
  try {
    reader.read(1, frames);
    ADD_FAILURE() << "frame 1 read whole";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'cam2'"), std::string::npos) << e.what();
  }
  // A camera all of whose images are 320x240: the dataset does not fit its rig.
  for (int i = 0; i < 4; ++i)
    cv::imwrite((dir / fmt::format("cam2/{:06d}.png", i)).string(), small);
  try {
    DatasetReader wrong(d);
    ADD_FAILURE() << "a wrong-sized camera was opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'cam2'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("320x240"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hulltrack
