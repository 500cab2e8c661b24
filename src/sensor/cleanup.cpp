// Silhouette cleanup by connected regions (the paper's contour routine, Section 2):
// remove small foreground specks, then fill small enclosed holes. Unlike morphological
// opening/closing this leaves every pixel of a kept region, and every pixel of a kept
// hole, exactly as the background stage classified it, so the outline does not move.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "hulltrack/background.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

// A run of foreground pixels in one row of the box: columns [x0, x1), box coordinates.
struct Run {
  int x0, x1;
};

// The foreground runs of `mask`'s rows [box.y, box.y + box.height), columns within the
// box, row by row; starts[r] is where box row r's runs begin (box.height + 1 entries).
// Most of a row is one uniform stretch, skipped 8 bytes at a time.
void findRuns(const cv::Mat& mask, const cv::Rect& box, std::vector<Run>& runs,
              std::vector<int>& starts) {
  runs.clear();
  starts.assign(std::size_t(box.height) + 1, 0);
  for (int r = 0; r < box.height; ++r) {
    starts[std::size_t(r)] = int(runs.size());
    const uint8_t* row = mask.ptr<uint8_t>(box.y + r) + box.x;
    const int w = box.width;
    int x = 0;
    while (x < w) {
      // Background up to the next foreground pixel.
      for (uint64_t word; x + 8 <= w && (std::memcpy(&word, row + x, 8), word == 0);) x += 8;
      while (x < w && !row[x]) ++x;
      if (x == w) break;
      const int x0 = x;
      for (uint64_t word; x + 8 <= w && (std::memcpy(&word, row + x, 8), word == ~uint64_t(0));)
        x += 8;
      while (x < w && row[x]) ++x;
      runs.push_back({x0, x});
    }
  }
  starts[std::size_t(box.height)] = int(runs.size());
}

int findRoot(std::vector<int>& parent, int i) {
  while (parent[std::size_t(i)] != i)
    i = parent[std::size_t(i)] = parent[std::size_t(parent[std::size_t(i)])];
  return i;
}

// The connected regions of `runs` (rows as `starts` gives them): afterwards root[i] is
// the region of run i, the same index for every run of one region. 8-connected with
// `diagonal` (runs in adjacent rows meet when their columns are within one), else
// 4-connected (they share a column).
void connectRuns(const std::vector<Run>& runs, const std::vector<int>& starts, bool diagonal,
                 std::vector<int>& root) {
  root.resize(runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) root[i] = int(i);
  const int reach = diagonal ? 1 : 0;
  for (std::size_t r = 1; r + 1 < starts.size(); ++r) {
    int above = starts[r - 1];
    const int above_end = starts[r];
    for (int b = starts[r]; b < starts[r + 1]; ++b) {
      const Run& run = runs[std::size_t(b)];
      // The runs above that end before this one can reach end before the later ones too.
      while (above < above_end && runs[std::size_t(above)].x1 + reach <= run.x0) ++above;
      for (int k = above; k < above_end && runs[std::size_t(k)].x0 < run.x1 + reach; ++k) {
        const int p = findRoot(root, k), q = findRoot(root, b);
        if (p != q) root[std::size_t(std::max(p, q))] = std::min(p, q);
      }
    }
  }
  for (std::size_t i = 0; i < runs.size(); ++i) root[i] = findRoot(root, int(i));
}

// Pixels per region of connectRuns()'s roots (indexed by root).
std::vector<int> regionAreas(const std::vector<Run>& runs, const std::vector<int>& root) {
  std::vector<int> area(runs.size(), 0);
  for (std::size_t i = 0; i < runs.size(); ++i)
    area[std::size_t(root[i])] += runs[i].x1 - runs[i].x0;
  return area;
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

void cleanupSilhouette(cv::Mat& mask, const CleanupOptions& options, const cv::Mat& region,
                       cv::Rect bounds) {
  std::string why;
  if (!options.isValid(&why)) throw Error(why);
  if (mask.empty()) throw Error("cleanupSilhouette: the mask is empty");
  if (mask.type() != CV_8UC1)
    throw Error("cleanupSilhouette: the mask is not 8-bit single-channel (OpenCV type " +
                std::to_string(mask.type()) + ")");
  if (!region.empty() && (region.type() != CV_8UC1 || region.size() != mask.size()))
    throw Error("cleanupSilhouette: the region is not an 8-bit mask of the mask's size");
  const cv::Rect whole(0, 0, mask.cols, mask.rows);
  if (bounds.empty()) bounds = whole;
  if ((bounds & whole) != bounds)
    throw Error("cleanupSilhouette: the bounds reach outside the mask");

  // Both passes label only the foreground's bounding box: every speck lies inside it, and
  // so does every hole. A background region that reaches the box's edge either reaches
  // the image border there or continues outside the box, where everything is background,
  // so it is no hole. Regions are found as runs of pixels joined row to row (union-find):
  // a silhouette row is a few runs, so this costs a fraction of labelling every pixel.
  cv::Rect box = cv::boundingRect(mask(bounds)) + bounds.tl();
  if (box.empty()) return;
  std::vector<Run> runs;
  std::vector<int> starts, root;
  findRuns(mask, box, runs, starts);
  // Specks: 8-connected foreground regions, so a diagonal chain of pixels (a thin arm
  // seen at an angle) counts as one region and survives.
  if (options.min_blob_area > 0) {
    connectRuns(runs, starts, true, root);
    const std::vector<int> area = regionAreas(runs, root);
    std::vector<Run> kept;
    std::vector<int> kept_starts(starts.size(), 0);
    int top = box.height, bottom = -1, left = box.width, right = 0;
    for (std::size_t r = 0; r + 1 < starts.size(); ++r) {
      kept_starts[r] = int(kept.size());
      for (int i = starts[r]; i < starts[r + 1]; ++i) {
        const Run& run = runs[std::size_t(i)];
        if (area[std::size_t(root[std::size_t(i)])] < options.min_blob_area) {
          std::memset(mask.ptr<uint8_t>(box.y + int(r)) + box.x + run.x0, 0,
                      std::size_t(run.x1 - run.x0));
          continue;
        }
        kept.push_back(run);
        top = std::min(top, int(r));
        bottom = int(r);
        left = std::min(left, run.x0);
        right = std::max(right, run.x1);
      }
    }
    kept_starts.back() = int(kept.size());
    if (kept.empty()) return;
    // The box around what is left (the specks may have spanned it), its runs shifted in.
    std::vector<Run> shifted;
    std::vector<int> shifted_starts;
    for (int r = top; r <= bottom; ++r) {
      shifted_starts.push_back(int(shifted.size()));
      for (int i = kept_starts[std::size_t(r)]; i < kept_starts[std::size_t(r) + 1]; ++i)
        shifted.push_back({kept[std::size_t(i)].x0 - left, kept[std::size_t(i)].x1 - left});
    }
    shifted_starts.push_back(int(shifted.size()));
    box = cv::Rect(box.x + left, box.y + top, right - left, bottom - top + 1);
    runs.swap(shifted);
    starts.swap(shifted_starts);
  }
  // Holes: 4-connected background regions (the dual of 8-connected foreground, so a hole
  // is only a hole when the silhouette closes around it) that do not touch the box's edge.
  if (options.max_hole_area > 0) {
    if (box.width < 3 || box.height < 3) return;  // too small to enclose anything
    // The background runs: the gaps between each row's foreground runs, within the box.
    std::vector<Run> gaps;
    std::vector<int> gap_starts;
    for (std::size_t r = 0; r + 1 < starts.size(); ++r) {
      gap_starts.push_back(int(gaps.size()));
      int x = 0;
      for (int i = starts[r]; i < starts[r + 1]; ++i) {
        if (runs[std::size_t(i)].x0 > x) gaps.push_back({x, runs[std::size_t(i)].x0});
        x = runs[std::size_t(i)].x1;
      }
      if (x < box.width) gaps.push_back({x, box.width});
    }
    gap_starts.push_back(int(gaps.size()));
    connectRuns(gaps, gap_starts, false, root);
    std::vector<int> area = regionAreas(gaps, root);
    // Regions on the box's edge are not holes: their area is made too large to fill.
    for (std::size_t r = 0; r + 1 < gap_starts.size(); ++r)
      for (int i = gap_starts[r]; i < gap_starts[r + 1]; ++i) {
        const Run& gap = gaps[std::size_t(i)];
        if (r == 0 || r + 2 == gap_starts.size() || gap.x0 == 0 || gap.x1 == box.width)
          area[std::size_t(root[std::size_t(i)])] = std::numeric_limits<int>::max();
      }
    for (std::size_t r = 0; r + 1 < gap_starts.size(); ++r) {
      uint8_t* m = mask.ptr<uint8_t>(box.y + int(r)) + box.x;
      const uint8_t* allowed =
          region.empty() ? nullptr : region.ptr<uint8_t>(box.y + int(r)) + box.x;
      for (int i = gap_starts[r]; i < gap_starts[r + 1]; ++i) {
        const Run& gap = gaps[std::size_t(i)];
        if (area[std::size_t(root[std::size_t(i)])] >= options.max_hole_area) continue;
        for (int x = gap.x0; x < gap.x1; ++x)
          if (!allowed || allowed[x]) m[x] = 255;
      }
    }
  }
}

}  // namespace hulltrack
