// Silhouette cleanup by connected regions (the paper's contour routine, Section 2):
// remove small foreground specks, then fill small enclosed holes. Unlike morphological
// opening/closing this leaves every pixel of a kept region, and every pixel of a kept
// hole, exactly as the background stage classified it, so the outline does not move.
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "hulltrack/background.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

// Relabels every pixel of `mask` whose value is `region_value` and whose region (in
// `labels`) is marked in `flip` to `new_value`.
void applyFlips(cv::Mat& mask, const cv::Mat& labels, const std::vector<uint8_t>& flip,
                uint8_t new_value) {
  for (int y = 0; y < mask.rows; ++y) {
    uint8_t* m = mask.ptr<uint8_t>(y);
    const int32_t* l = labels.ptr<int32_t>(y);
    for (int x = 0; x < mask.cols; ++x)
      if (flip[std::size_t(l[x])]) m[x] = new_value;
  }
}

}  // namespace

bool CleanupOptions::isValid(std::string* why) const {
  if (min_blob_area < 0) {
    if (why)
      *why = "CleanupOptions: min_blob_area must be >= 0, got " + std::to_string(min_blob_area);
    return false;
  }
  if (max_hole_area < 0) {
    if (why)
      *why = "CleanupOptions: max_hole_area must be >= 0, got " + std::to_string(max_hole_area);
    return false;
  }
  return true;
}

void cleanupSilhouette(cv::Mat& mask, const CleanupOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw Error(why);
  if (mask.empty()) throw Error("cleanupSilhouette: the mask is empty");
  if (mask.type() != CV_8UC1)
    throw Error("cleanupSilhouette: the mask is not 8-bit single-channel (OpenCV type " +
                std::to_string(mask.type()) + ")");

  cv::Mat labels, stats, centroids;
  std::vector<uint8_t> flip;
  // Specks: 8-connected foreground regions, so a diagonal chain of pixels (a thin arm
  // seen at an angle) counts as one region and survives.
  if (options.min_blob_area > 0) {
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    flip.assign(std::size_t(n), 0);
    bool any = false;
    for (int i = 1; i < n; ++i)  // label 0 is the background
      if (stats.at<int32_t>(i, cv::CC_STAT_AREA) < options.min_blob_area) flip[i] = any = true;
    if (any) applyFlips(mask, labels, flip, 0);
  }
  // Holes: 4-connected background regions (the dual of 8-connected foreground, so a hole
  // is only a hole when the silhouette closes around it) that do not touch the border.
  if (options.max_hole_area > 0) {
    cv::Mat background = mask == 0;
    const int n = cv::connectedComponentsWithStats(background, labels, stats, centroids, 4, CV_32S);
    flip.assign(std::size_t(n), 0);
    bool any = false;
    for (int i = 1; i < n; ++i) {  // label 0 is the foreground here
      const int left = stats.at<int32_t>(i, cv::CC_STAT_LEFT);
      const int top = stats.at<int32_t>(i, cv::CC_STAT_TOP);
      const int right = left + stats.at<int32_t>(i, cv::CC_STAT_WIDTH);
      const int bottom = top + stats.at<int32_t>(i, cv::CC_STAT_HEIGHT);
      const bool enclosed = left > 0 && top > 0 && right < mask.cols && bottom < mask.rows;
      if (enclosed && stats.at<int32_t>(i, cv::CC_STAT_AREA) < options.max_hole_area)
        flip[i] = any = true;
    }
    if (any) applyFlips(mask, labels, flip, 255);
  }
}

}  // namespace hulltrack
