#pragma once
// Which pixels of each camera the sensor reduces, uploads and classifies: its region (the
// image of the capture volume, in whole groups of 4 pixels, the GPU background stage's
// unit), and between the background model's update frames only the region's pixels near
// the last frame's silhouettes (SensorOptions::follow_margin). Both twins take their
// pixels from here, so they classify the same ones.
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "hulltrack/camera.hpp"
#include "hulltrack/hull.hpp"

namespace hulltrack::detail {

// A run of one camera's groups of 4 pixels, [first, end) in its row-major group order
// (group g is pixels 4g..4g+3).
struct GroupRun {
  std::size_t first, end;
};

// Pixels [x0, x1) of row y of one camera's (reduced) image.
struct RowSpan {
  int y, x0, x1;
};

// The spans covering `region` (a mask of `size`; empty: the whole image), one per row
// that has a pixel of it, from its first pixel to its last.
std::vector<RowSpan> regionRowSpans(const cv::Mat& region, cv::Size size);
// The groups of 4 pixels that hold a pixel of `region` (a continuous mask of `size`;
// empty: every group of the image), as runs.
std::vector<GroupRun> groupRuns(const cv::Mat& region, cv::Size size);
// The pixels of `runs` (of an image `width` wide with `area` pixels) as row spans, into
// `spans` (cleared first, its storage kept: the sensor calls it every frame).
void runSpans(const std::vector<GroupRun>& runs, int width, std::size_t area,
              std::vector<RowSpan>& spans);

// What bounds how far the image of a point in a camera moves when the point moves: the
// image's widest ray and the distortion's largest stretch (selection.cpp derives it),
// found once per camera.
struct ImageMotionBound {
  double pixels_per_unit = 0;  // pixels per metre of motion per metre of depth
  int image_extent = 0;        // the image's larger side: no useful radius is as wide
};
ImageMotionBound imageMotionBound(const Camera& camera);
// How far, in pixels, the image of a point at least `depth` metres in front of the camera
// can move when the point moves `margin` metres, rounded up, plus one pixel for where an
// image rounds to; -1 when the point may come so near the camera (depth at most twice
// the margin) that no useful bound holds.
int followRadius(const ImageMotionBound& bound, double depth, double margin);
// The least depth in `camera` of a point of `grid`'s box (at a corner: depth is linear
// in the point).
double nearestDepth(const Camera& camera, const VoxelGrid& grid);
// The least depth in `camera` of a point of `voxels` (cubes of side `voxel_size` about
// their positions); +infinity when there are none.
double nearestDepth(const Camera& camera, const VoxelList& voxels, double voxel_size);
// followRadius() for every point of `grid`'s box.
int followRadius(const Camera& camera, const VoxelGrid& grid, double margin);

// followSilhouette()'s working rows, kept between frames so that a frame allocates nothing.
struct FollowScratch {
  std::vector<std::pair<int, int>> extent, head, tail, window;
};

// The groups of `region_runs` a frame classifies when it follows `mask`, the last frame's
// silhouette in this camera (CV_8U, non-zero = foreground, 0 outside the region, whose
// row spans are `region_spans`): in each row, from the first to the last foreground
// pixel among the rows within `radius`, widened by `radius` on either side. Returns
// false, leaving `runs` empty, when the mask has no foreground.
bool followSilhouette(const cv::Mat& mask, const std::vector<RowSpan>& region_spans,
                      const std::vector<GroupRun>& region_runs, int radius, FollowScratch& scratch,
                      std::vector<GroupRun>& runs);

}  // namespace hulltrack::detail
