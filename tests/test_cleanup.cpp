// Silhouette cleanup by regions: specks out, small holes filled, the outline untouched.
#include <opencv2/imgproc.hpp>

#include "hulltrack/background.hpp"
#include "hulltrack/error.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

int count(const cv::Mat& mask) { return cv::countNonZero(mask); }

TEST(Cleanup, RemovesSpecksSmallerThanTheMinimumArea) {
  cv::Mat mask = cv::Mat::zeros(60, 80, CV_8U);
  mask(cv::Rect(10, 10, 30, 30)) = 255;  // the silhouette, 900 px
  mask(cv::Rect(60, 5, 2, 2)) = 255;     // a 4-px speck
  mask(cv::Rect(60, 40, 5, 1)) = 255;    // a 5-px speck
  CleanupOptions o;
  o.max_hole_area = 0;
  o.min_blob_area = 5;  // areas below 5 go: the 4-px speck only
  cv::Mat m = mask.clone();
  cleanupSilhouette(m, o);
  EXPECT_EQ(m.at<uint8_t>(5, 60), 0);
  EXPECT_EQ(m.at<uint8_t>(40, 60), 255);
  EXPECT_EQ(count(m), 900 + 5);
  o.min_blob_area = 6;
  m = mask.clone();
  cleanupSilhouette(m, o);
  EXPECT_EQ(count(m), 900);
}

TEST(Cleanup, FillsEnclosedHolesSmallerThanTheMaximumArea) {
  cv::Mat mask = cv::Mat::zeros(60, 80, CV_8U);
  mask(cv::Rect(10, 10, 40, 40)) = 255;
  mask(cv::Rect(15, 15, 3, 3)) = 0;  // 9-px hole
  mask(cv::Rect(30, 30, 5, 4)) = 0;  // 20-px hole
  CleanupOptions o;
  o.min_blob_area = 0;
  o.max_hole_area = 10;  // holes below 10 px are filled: the 9-px one
  cv::Mat m = mask.clone();
  cleanupSilhouette(m, o);
  EXPECT_EQ(m.at<uint8_t>(16, 16), 255);
  EXPECT_EQ(m.at<uint8_t>(31, 31), 0);
  EXPECT_EQ(count(m), 1600 - 20);
  o.max_hole_area = 9;
  m = mask.clone();
  cleanupSilhouette(m, o);
  EXPECT_EQ(count(m), 1600 - 29);
}

TEST(Cleanup, LeavesBackgroundThatTouchesTheBorder) {
  // A U-shaped silhouette whose 2-px-wide notch reaches the top edge: not a hole,
  // however small it is.
  cv::Mat mask = cv::Mat::zeros(40, 40, CV_8U);
  mask(cv::Rect(0, 0, 20, 20)) = 255;
  mask(cv::Rect(9, 0, 2, 5)) = 0;
  CleanupOptions o;
  o.min_blob_area = 0;
  o.max_hole_area = 1000;
  cleanupSilhouette(mask, o);
  EXPECT_EQ(count(mask), 400 - 10);
  EXPECT_EQ(mask.at<uint8_t>(0, 9), 0);
}

TEST(Cleanup, DiagonalChainIsOneRegionAndItsGapsAreNotHoles) {
  // An 8-connected diagonal line of 12 px survives a minimum area of 10 (as one region),
  // and the background on either side of it stays one 4-connected region, not a hole.
  cv::Mat mask = cv::Mat::zeros(30, 30, CV_8U);
  for (int i = 0; i < 12; ++i) mask.at<uint8_t>(5 + i, 5 + i) = 255;
  CleanupOptions o;
  o.min_blob_area = 10;
  o.max_hole_area = 1000;
  cleanupSilhouette(mask, o);
  EXPECT_EQ(count(mask), 12);
}

TEST(Cleanup, KeepsTheOutlineExactly) {
  // A body with a one-pixel-wide "finger" and a sharp corner: morphological opening
  // would erase the finger and round the corner; region cleanup leaves every pixel.
  cv::Mat mask = cv::Mat::zeros(100, 100, CV_8U);
  cv::circle(mask, {50, 55}, 25, 255, cv::FILLED);
  mask(cv::Rect(50, 5, 1, 30)) = 255;  // the finger, joined to the disc
  mask(cv::Rect(5, 5, 20, 20)) = 255;  // a square with sharp corners
  const cv::Mat before = mask.clone();
  cleanupSilhouette(mask, {});
  EXPECT_EQ(cv::countNonZero(mask != before), 0);
}

TEST(Cleanup, SpeckInsideASmallHoleIsRemovedThenTheHoleFilled) {
  cv::Mat mask = cv::Mat::zeros(50, 50, CV_8U);
  mask(cv::Rect(10, 10, 30, 30)) = 255;
  mask(cv::Rect(20, 20, 6, 6)) = 0;  // a 36-px hole ...
  mask.at<uint8_t>(22, 22) = 255;    // ... with a 1-px speck inside
  CleanupOptions o;
  o.min_blob_area = 2;
  o.max_hole_area = 40;
  cleanupSilhouette(mask, o);
  EXPECT_EQ(count(mask), 900);
}

// The definition, spelled out on the whole image with cv::connectedComponentsWithStats:
// cleanupSilhouette's faster labelling and its search for holes only inside the
// foreground's bounding box must give exactly this.
cv::Mat referenceCleanup(cv::Mat mask, const CleanupOptions& o, const cv::Mat& region = {}) {
  cv::Mat labels, stats, centroids;
  int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      const int l = labels.at<int32_t>(y, x);
      if (l > 0 && stats.at<int32_t>(l, cv::CC_STAT_AREA) < o.min_blob_area)
        mask.at<uint8_t>(y, x) = 0;
    }
  n = cv::connectedComponentsWithStats(mask == 0, labels, stats, centroids, 4, CV_32S);
  std::vector<bool> hole(std::size_t(n), false);
  for (int l = 1; l < n; ++l) {
    const int x0 = stats.at<int32_t>(l, cv::CC_STAT_LEFT),
              y0 = stats.at<int32_t>(l, cv::CC_STAT_TOP);
    const int x1 = x0 + stats.at<int32_t>(l, cv::CC_STAT_WIDTH);
    const int y1 = y0 + stats.at<int32_t>(l, cv::CC_STAT_HEIGHT);
    hole[l] = x0 > 0 && y0 > 0 && x1 < mask.cols && y1 < mask.rows &&
              stats.at<int32_t>(l, cv::CC_STAT_AREA) < o.max_hole_area;
  }
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x)
      if (hole[std::size_t(labels.at<int32_t>(y, x))] &&
          (region.empty() || region.at<uint8_t>(y, x)))
        mask.at<uint8_t>(y, x) = 255;
  return mask;
}

// Every third trial with a region, where holes may be filled only; some masks are parts
// of a larger image (rows not contiguous).
TEST(Cleanup, EqualsTheWholeImageDefinitionOnRandomMasks) {
  cv::RNG rng(9);
  int changed = 0;
  for (int trial = 0; trial < 300; ++trial) {
    cv::Mat mask = cv::Mat::zeros(rng.uniform(20, 90), rng.uniform(20, 90), CV_8U);
    // Blobs (some touching the border), then salt and pepper noise of varying density.
    for (int i = rng.uniform(0, 6); i > 0; --i)
      cv::ellipse(mask, {rng.uniform(0, mask.cols), rng.uniform(0, mask.rows)},
                  {rng.uniform(2, 25), rng.uniform(2, 25)}, rng.uniform(0, 180), 0, 360, 255,
                  cv::FILLED);
    const double density = rng.uniform(0.0, 0.3);
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x)
        if (rng.uniform(0.0, 1.0) < density) mask.at<uint8_t>(y, x) ^= 255;
    CleanupOptions o;
    o.min_blob_area = rng.uniform(0, 12);
    o.max_hole_area = rng.uniform(0, 40);
    cv::Mat region;
    if (trial % 3 == 0) {
      region = cv::Mat::zeros(mask.size(), CV_8U);
      cv::ellipse(region, {mask.cols / 2, mask.rows / 2}, {mask.cols / 3 + 1, mask.rows / 2},
                  rng.uniform(0, 180), 0, 360, 255, cv::FILLED);
    }
    const cv::Mat expected = referenceCleanup(mask.clone(), o, region);
    cv::Mat larger(mask.rows + 2, mask.cols + 5, CV_8U, cv::Scalar(255));
    cv::Mat got = trial % 2 ? larger(cv::Rect(3, 1, mask.cols, mask.rows)) : cv::Mat(mask.clone());
    mask.copyTo(got);
    cleanupSilhouette(got, o, region);
    ASSERT_EQ(cv::countNonZero(got != expected), 0) << "trial " << trial;
    changed += cv::countNonZero(got != mask) > 0;
    // Given bounds that hold the foreground (the foreground's box widened at random,
    // within the mask), the same.
    const cv::Rect box = cv::boundingRect(mask);
    const cv::Rect whole(0, 0, mask.cols, mask.rows);
    const int left = rng.uniform(0, 4), top = rng.uniform(0, 4);
    const cv::Rect bounds =
        box.empty() ? cv::Rect(0, 0, 1, 1)
                    : cv::Rect(box.x - left, box.y - top, box.width + left + rng.uniform(0, 4),
                               box.height + top + rng.uniform(0, 4)) &
                          whole;
    cv::Mat within = mask.clone();
    cleanupSilhouette(within, o, region, bounds);
    ASSERT_EQ(cv::countNonZero(within != expected), 0) << "trial " << trial << " with bounds";
  }
  EXPECT_GT(changed, 220);  // the cleanup did something in most trials
}

TEST(Cleanup, RefusesBadInput) {
  cv::Mat colour(10, 10, CV_8UC3, cv::Scalar::all(0));
  EXPECT_THROW(cleanupSilhouette(colour, {}), Error);
  cv::Mat empty;
  EXPECT_THROW(cleanupSilhouette(empty, {}), Error);
  cv::Mat mask = cv::Mat::zeros(10, 10, CV_8U);
  CleanupOptions o;
  o.min_blob_area = -1;
  std::string why;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("min_blob_area"), std::string::npos);
  EXPECT_THROW(cleanupSilhouette(mask, o), Error);
  EXPECT_THROW(cleanupSilhouette(mask, {}, cv::Mat(), cv::Rect(5, 5, 6, 2)), Error);  // outside
  o = {};
  o.max_hole_area = -5;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("max_hole_area"), std::string::npos);
  EXPECT_TRUE(CleanupOptions{}.isValid(nullptr));
}

}  // namespace
}  // namespace hulltrack
