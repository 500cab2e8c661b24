// Silhouette cleanup by connected regions (the paper's contour routine, Section 2):
// remove small foreground specks, then fill small enclosed holes. Unlike morphological
// opening/closing this leaves every pixel of a kept region, and every pixel of a kept
// hole, exactly as the background stage classified it, so the outline does not move.
#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "hulltrack/background.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

// Labels the non-zero pixels of `binary` and returns the pixel count of every label
// (label 0, the zero pixels, included). cv::connectedComponents without stats plus this
// one histogram pass costs about a third of cv::connectedComponentsWithStats, whose
// per-pixel bounding-box bookkeeping this cleanup does not need.
std::vector<int> labelAreas(const cv::Mat& binary, int connectivity, cv::Mat& labels) {
  // Grana's block-based algorithm for 8-connectivity; OpenCV falls back to SAUF for 4.
  const int n = cv::connectedComponents(binary, labels, connectivity, CV_32S,
                                        connectivity == 8 ? cv::CCL_GRANA : cv::CCL_DEFAULT);
  std::vector<int> area(std::size_t(n), 0);
  for (int y = 0; y < labels.rows; ++y) {
    const int32_t* l = labels.ptr<int32_t>(y);
    for (int x = 0; x < labels.cols; ++x) ++area[std::size_t(l[x])];
  }
  return area;
}

// Sets every pixel of `mask` whose label is marked in `flip` to `new_value`; with a
// non-empty `allowed` (same size as `mask`) only where it is non-zero.
void applyFlips(cv::Mat& mask, const cv::Mat& labels, const std::vector<uint8_t>& flip,
                uint8_t new_value, const cv::Mat& allowed) {
  for (int y = 0; y < mask.rows; ++y) {
    uint8_t* m = mask.ptr<uint8_t>(y);
    const int32_t* l = labels.ptr<int32_t>(y);
    const uint8_t* a = allowed.empty() ? nullptr : allowed.ptr<uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x)
      if (flip[std::size_t(l[x])] && (!a || a[x])) m[x] = new_value;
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

void cleanupSilhouette(cv::Mat& mask, const CleanupOptions& options, const cv::Mat& region) {
  std::string why;
  if (!options.isValid(&why)) throw Error(why);
  if (mask.empty()) throw Error("cleanupSilhouette: the mask is empty");
  if (mask.type() != CV_8UC1)
    throw Error("cleanupSilhouette: the mask is not 8-bit single-channel (OpenCV type " +
                std::to_string(mask.type()) + ")");
  if (!region.empty() && (region.type() != CV_8UC1 || region.size() != mask.size()))
    throw Error("cleanupSilhouette: the region is not an 8-bit mask of the mask's size");

  // Both passes label only the foreground's bounding box: every speck lies inside it, and
  // so does every hole. A background region that reaches the box's edge either reaches
  // the image border there or continues outside the box, where everything is background,
  // so it is no hole. (Labelling costs per pixel; the box is a fraction of the image.)
  cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return;
  cv::Mat labels;
  std::vector<uint8_t> flip;
  // Specks: 8-connected foreground regions, so a diagonal chain of pixels (a thin arm
  // seen at an angle) counts as one region and survives.
  if (options.min_blob_area > 0) {
    cv::Mat roi = mask(box);
    const std::vector<int> area = labelAreas(roi, 8, labels);
    flip.assign(area.size(), 0);
    bool any = false;
    for (std::size_t i = 1; i < area.size(); ++i)  // label 0 is the background
      if (area[i] < options.min_blob_area) flip[i] = any = true;
    if (any) {
      applyFlips(roi, labels, flip, 0, cv::Mat());
      box = cv::boundingRect(mask);  // the specks may have spanned it
      if (box.empty()) return;
    }
  }
  // Holes: 4-connected background regions (the dual of 8-connected foreground, so a hole
  // is only a hole when the silhouette closes around it) that do not touch the box's edge.
  if (options.max_hole_area > 0) {
    if (box.width < 3 || box.height < 3) return;  // too small to enclose anything
    cv::Mat roi = mask(box);
    const cv::Mat background = roi == 0;
    const std::vector<int> area = labelAreas(background, 4, labels);
    flip.assign(area.size(), 0);
    for (std::size_t i = 1; i < area.size(); ++i)  // label 0 is the foreground here
      flip[i] = area[i] < options.max_hole_area;
    // Regions on the box's edge are not holes.
    for (int x = 0; x < box.width; ++x)
      flip[std::size_t(labels.at<int32_t>(0, x))] =
          flip[std::size_t(labels.at<int32_t>(box.height - 1, x))] = 0;
    for (int y = 0; y < box.height; ++y)
      flip[std::size_t(labels.at<int32_t>(y, 0))] =
          flip[std::size_t(labels.at<int32_t>(y, box.width - 1))] = 0;
    flip[0] = 0;
    if (std::find(flip.begin(), flip.end(), 1) != flip.end())
      applyFlips(roi, labels, flip, 255, region.empty() ? cv::Mat() : region(box));
  }
}

}  // namespace hulltrack
