// Quality of the background stage on real video: the Wallflower "WavingTrees" sequence
// (Toyama et al., ICCV 1999), scored against its hand-segmented frame 247 and compared
// with OpenCV's MOG2 (with shadow detection) trained on the same frames.
#include <fmt/core.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/video/background_segm.hpp>

#include "hulltrack/background.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

struct Score {
  double precision = 0, recall = 0, f1 = 0;
  int tp = 0, fp = 0, fn = 0;
};

// `mask`: 255 = foreground; anything else (MOG2's 127 shadows included) is background.
Score score(const cv::Mat& mask, const cv::Mat& truth) {
  Score s;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x) {
      const bool t = truth.at<uint8_t>(y, x) > 127;
      const bool m = mask.at<uint8_t>(y, x) == 255;
      s.tp += t && m;
      s.fp += !t && m;
      s.fn += t && !m;
    }
  s.precision = s.tp + s.fp ? double(s.tp) / (s.tp + s.fp) : 0.0;
  s.recall = s.tp + s.fn ? double(s.tp) / (s.tp + s.fn) : 0.0;
  s.f1 = s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0;
  return s;
}

void print(const char* name, const Score& s) {
  fmt::print("  {:<22} precision {:.3f}  recall {:.3f}  F1 {:.3f}  (TP {} FP {} FN {})\n", name,
             s.precision, s.recall, s.f1, s.tp, s.fp, s.fn);
}

cv::Mat readFrame(const std::filesystem::path& dir, int i) {
  const auto path = dir / fmt::format("b{:05d}.bmp", i);
  cv::Mat img = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (img.empty()) ADD_FAILURE() << "cannot read " << path;
  return img;
}

TEST(Wallflower, WavingTreesBeatsMog2) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto dir = test::dataRoot() / "wallflower" / "WavingTrees";
  cv::Mat truth = cv::imread((dir / "hand_segmented_00247.BMP").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(truth.empty());

  // script.txt: frames 0-199 train, 200-247 run, 247 is evaluated.
  std::vector<cv::Mat> train;
  for (int i = 0; i < 200; ++i) train.push_back(readFrame(dir, i));
  std::vector<cv::Mat> run;
  for (int i = 200; i <= 247; ++i) run.push_back(readFrame(dir, i));
  ASSERT_EQ(truth.size(), train.front().size());

  BackgroundModel model;
  model.learn(train);
  cv::Mat mask;
  for (const cv::Mat& f : run) model.classify(f, mask);
  cv::Mat cleaned = mask.clone();
  // The default areas, scaled from the 640x480 they are set for to 160x120 (1/16).
  CleanupOptions cleanup;
  cleanup.min_blob_area = int(std::lround(CleanupOptions{}.min_blob_area / 16.0));
  cleanup.max_hole_area = int(std::lround(CleanupOptions{}.max_hole_area / 16.0));
  cleanupSilhouette(cleaned, cleanup);

  // MOG2 with its defaults (history 500, varThreshold 16) and shadow detection, fed the
  // same training and running frames with its automatic learning rate.
  auto mog2 = cv::createBackgroundSubtractorMOG2(500, 16.0, true);
  cv::Mat mog_mask;
  for (const cv::Mat& f : train) mog2->apply(f, mog_mask);
  for (const cv::Mat& f : run) mog2->apply(f, mog_mask);
  cv::Mat mog_cleaned = mog_mask == 255;  // shadows (127) are background
  cleanupSilhouette(mog_cleaned, cleanup);

  const Score ours = score(mask, truth), ours_clean = score(cleaned, truth);
  const Score mog = score(mog_mask, truth), mog_clean = score(mog_cleaned, truth);
  fmt::print("Wallflower WavingTrees, frame 247 (train 0-199, run 200-247):\n");
  print("hulltrack", ours);
  print("hulltrack + cleanup", ours_clean);
  print("MOG2 (shadows)", mog);
  print("MOG2 + same cleanup", mog_clean);

  // The comparison the issue asks for: the background stage against MOG2, both raw.
  // With the same cleanup after both the two end within a few thousandths of each other
  // (the remaining errors sit on the outline, where the hand labelling is itself
  // uncertain), so that pair is printed, not compared.
  EXPECT_GE(ours.f1, mog.f1);
  EXPECT_GT(ours.f1, 0.9);
  EXPECT_GT(ours_clean.f1, ours.f1) << "cleanup made the silhouette worse";
  EXPECT_LT(ours_clean.fp, ours.fp) << "cleanup removed no speck";
}

}  // namespace
}  // namespace hulltrack
