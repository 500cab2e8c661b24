#pragma once
// Classifying at the resolution the voxel needs. Carving reads one pixel per voxel per
// camera (the voxel centre's, through the LUT), so at coarse voxels most of the pixels a
// 640x480 camera delivers are classified for nothing. An image scale s (1, 2 or 4) runs
// the sensor on cameras at 1/s of the real ones' resolution, on frames reduced by an
// s x s box average:
//
//   real camera (W x H, fx fy cx cy) -> scaleCamera(s) -> (W/s x H/s, fx/s fy/s cx' cy')
//   frame (W x H, BGR8)              -> reduceImage(s) -> (W/s x H/s, BGR8)
//
// Pixel (0,0) is the centre of the top-left pixel (camera.hpp), so reduced pixel u'
// covers full-resolution pixels s u' .. s u' + s - 1, whose centre is s u' + (s-1)/2:
// u' = (u + 0.5)/s - 0.5, hence cx' = (cx + 0.5)/s - 0.5 (likewise cy). The distortion
// acts on normalised coordinates and is unchanged.
#include <opencv2/core.hpp>

#include "hulltrack/background.hpp"
#include "hulltrack/hull.hpp"
#include "hulltrack/rig.hpp"

namespace hulltrack {

// SensorOptions::image_scale: let chooseImageScale() decide.
inline constexpr int kAutoImageScale = 0;
// The image scales a sensor runs at.
inline constexpr int kImageScales[] = {1, 2, 4};
bool isImageScale(int scale);  // 1, 2 or 4

// chooseImageScale()'s two bounds, both taken at the largest depth a voxel centre has in
// a camera, so that they hold for every voxel:
// - The footprint: a voxel's width in reduced pixels at least kMinVoxelFootprintPixels.
//   At 1 px no reduced pixel is wider than a voxel, so the silhouette edge, which
//   reduction and classification place to within one reduced pixel, moves by at most
//   the voxel grid's own quantisation of that edge.
// - The pixel pitch: a reduced pixel at most kMaxPixelPitch wide in the scene, so that a
//   forearm (7-8 cm across) still spans three pixels.
// On the bench rig a two-inch voxel is 5.3 px wide in a 640x480 camera at the far side of
// the box (a pixel 0.96 cm there): s = 2 keeps 2.6 px (1.9 cm pixels) and s = 4 would
// keep 1.3 px but 3.8 cm pixels (built-in scene 2.25 cm mean joint error against 2.10 at
// s = 2); a one-inch voxel is 2.6 px, so s = 2 keeps 1.3 px; a half-inch voxel keeps
// the full resolution. Measured on the built-in scene: README "End to end".
inline constexpr double kMinVoxelFootprintPixels = 1.0;
inline constexpr double kMaxPixelPitch = 0.025;  // m

// The camera at 1/scale resolution (header comment): image size rounded down, focal
// lengths divided, principal point by the pixel-centre rule. Throws hulltrack::Error for
// a scale that is not 1, 2 or 4, or an image smaller than scale pixels.
Camera scaleCamera(const Camera& camera, int scale);
Rig scaleRig(const Rig& rig, int scale);

// The image reduced by `scale`: each output pixel the rounded mean of an s x s block
// (cv::resize INTER_AREA, exact for integer factors); rows and columns past the last
// whole block are dropped, as scaleCamera() drops them. scale 1: `out` shares `image`.
void reduceImage(const cv::Mat& image, int scale, cv::Mat& out);

// The smallest full-resolution image footprint of a voxel of `grid` over the rig, in
// pixels: per camera voxel_size * min(fx, fy) / the largest depth of a voxel centre that
// projects into its image, the minimum over the cameras. Built in parallel over the grid.
double minVoxelFootprint(const Rig& rig, const VoxelGrid& grid);
// The largest scale of kImageScales within both bounds above (the footprint divided by
// the scale at least `min_footprint_px`, voxel_size / footprint * scale at most
// `max_pitch` metres); 1 when none is.
int chooseImageScale(const Rig& rig, const VoxelGrid& grid,
                     double min_footprint_px = kMinVoxelFootprintPixels,
                     double max_pitch = kMaxPixelPitch);

// Cleanup's area thresholds at `scale`: divided by scale^2 (rounded, at least 1 where
// the original is not 0), so that a speck or hole means the same area on the sensor.
CleanupOptions scaleCleanup(const CleanupOptions& options, int scale);

}  // namespace hulltrack
