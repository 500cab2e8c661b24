#pragma once
// Silhouette coverage. The voxel springs ask the model to lie near the hull's surface, but
// not to explain all of it: where an arm can bend in two planes that both lie along the
// hull (one of them through the hull's phantom wedges, which no body part fills), the
// springs cannot tell them apart. The cameras can: the true arm covers silhouette pixels
// that the wrong one leaves bare, in every camera. This term asks every silhouette to be
// covered by the model. A camera's silhouette is read from the hull itself, as the cells
// (squares of about one voxel's image) that the boundary voxels project into; a cell is
// covered when one of its voxels lies within `tolerance` of the model's surface (half a
// voxel's diagonal: a surface through the cell passes that close to a voxel centre). For
// each bare cell, its voxel nearest to the model pulls its segment like a segment's weight
// of voxel springs, so a few bare pixels outweigh the many phantom voxels the wrong pose
// explains (the weights, and why the trunk gets none: TrackerOptions).
//
// Only the boundary voxels count (the tracker's), and only those within the association's
// reach can cover a cell or pull: a cell whose voxels are all beyond it is far from any
// part of the model and left alone, like the voxels themselves.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "hulltrack/body.hpp"
#include "hulltrack/camera.hpp"
#include "track/association.hpp"
#include "track/voxel_frame.hpp"

namespace hulltrack::detail {

class CoverageTerm {
 public:
  // Once per rig: the cameras and, for each, the part of the undistorted image plane its
  // image covers (cells are cut there: a ray's cell needs no distortion). Throws
  // hulltrack::Error for an invalid camera.
  void setCameras(const std::vector<Camera>& cameras);
  bool empty() const { return views_.empty(); }
  // The cameras (setCameras' order) to leave out from the next prepare() on: those that
  // have no frame, whose silhouettes the hull does not show. Empty: none.
  void setMissing(const std::vector<std::size_t>& missing);
  // Each frame, after frame.prepare(): the cell of every boundary voxel in every camera.
  // Cells are the image of a voxel, or of min_cell (m) where that is larger.
  void prepare(const VoxelFrame& frame, double min_cell);
  // Each iteration, after the association: for each bare cell, the pull of its voxel
  // nearest to the model on that voxel's segment s, by the distance beyond the tolerance
  // (m), as stiff as weight[s] voxel springs (0: none), added to the segment's Gauss-Newton
  // sums (not to its count: the voxel already counts once). Returns the bare cells' number;
  // `energy`, when given, gets the pulls' energy, sum weight e^2 / 2 (m^2).
  int accumulate(const BodyModel& model, const BodyData& data, const VoxelFrame& frame,
                 const Associator& association, const std::array<double, kSegmentCount>& weight,
                 double tolerance, AllSegmentSums& sums, double* energy = nullptr);

 private:
  struct View {
    Eigen::Matrix3f rotation;  // world -> camera
    Eigen::Vector3f translation;
    Eigen::Vector2f low, high;  // the image's undistorted normalised coordinates
    // This frame's voxels seen by the camera, grouped by cell (a counting sort): the k-th
    // cell that has any holds order[runs[k]] .. order[runs[k + 1] - 1]. Each iteration reads the
    // voxels' distances in runs, where scattering them over a per-cell table cost more
    // than the association itself.
    std::vector<int> order;
    std::vector<int> runs;
    bool missing = false;  // setMissing(): no cells this frame
  };
  std::vector<View> views_;
  std::vector<int> cell_;     // per voxel, its cell in the camera being sorted, or -1
  std::vector<int> count_;    // per cell of the voxels' bounding box, then its run's fill
  Eigen::ArrayXf x_, y_, z_;  // camera-frame coordinates of the voxels, one camera
  std::vector<float> far_;    // per voxel, its distance to the model (infinite: beyond reach)
  int voxels_ = 0;
};

}  // namespace hulltrack::detail
