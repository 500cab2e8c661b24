#pragma once
// Model acquisition from an initialisation T-pose (the paper's 3.1) and the
// force-dynamics tracker (its 3.2): voxels pull the articulated body like springs.
//
// Input voxels are world-frame voxel centres (metres) on one regular grid of cubic
// voxels of side voxel_size; the order does not matter.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hulltrack/body.hpp"
#include "hulltrack/camera.hpp"

namespace hulltrack {

// ---------------------------------------------------------------------------------
// Tracking

struct TrackerOptions {
  enum class Solver {
    // The paper's force dynamics (3.2) over the whole body at once: the voxel springs'
    // forces give joint torques through the Jacobian transpose, tau = J^T F, and
    // tau = M theta'' is solved over all DOF with the torso as a floating base, M the
    // joint-space inertia of the voxels' masses at their segments (a segment's mass is its
    // voxel count, at least minimumSegmentMass, at the voxels' centroid). A limb's pull so
    // moves the torso as far as the masses share it. Each iteration adjusts the pose by
    // theta'' t^2 / 2 (stepGain) and is checked: where the energy (half the squared
    // spring lengths, voxels beyond the reach counting the reach, plus the priors') rose,
    // the step is undone and taken again half as long. The priors act as forces whose
    // virtual voxels carry mass: hidden-arm holds, hull containment, silhouette coverage.
    ForceDynamics,
    // Levenberg-Marquardt on the same point-to-surface residuals, priors and Jacobians,
    // all DOF at once.
    GaussNewton,
    // The paper's scheme as written (3.2.1-3.2.3), for comparison: torso a = F/m,
    // alpha = I^-1 tau about the centroid; each limb tau = J^T F over its own 4 DOF,
    // alpha = M^-1 tau; head alpha = I^-1 tau about the neck; adjustments a t^2/2 and
    // alpha t^2/2, unchecked; no priors. The limbs' pull never reaches the torso.
    PaperForceDynamics,
  };
  Solver solver = Solver::ForceDynamics;
  // Iterations per frame (the paper's "several small adjustments"), in [1, 1000]; stops
  // earlier once no point of the body moved more than convergenceDistance (m, >= 0) in an
  // iteration, and flags kTrackNotConverged when the iterations ran out first. The cap
  // bounds a frame's cost; the distance ends a frame whose steps no longer matter.
  int maxIterations = 10;
  double convergenceDistance = 2e-4;  // m
  // Voxels farther than maxAssociationDistance plus half a voxel from every segment
  // surface exert no pull (the paper's distance beyond which voxels are taken to be
  // erroneous; half a voxel is how far a boundary voxel centre strays either side of the
  // surface moved in by half a voxel, so the tolerance left for the model's misfit is the
  // same at every voxel size). A frame starts at the longer reach initialAssociationDistance,
  // shrunk linearly to the converged one over the first three iterations: far data then
  // catches a limb that moved fast, while the converged fit ignores the hull's phantom
  // wedges (voxels no body part fills, where an arm meets the torso or the legs cross).
  double maxAssociationDistance = 0.035;     // m, plus half the voxel size; in (0, 2)
  double initialAssociationDistance = 0.12;  // m, in [maxAssociationDistance, 2)
  // A segment weighs at least this many voxels, so that one or two stray voxels cannot
  // fling a segment whose own data is missing (the paper's mass is the voxel count). For
  // Levenberg-Marquardt it is a stiffness on the segment's own joint. >= 0.
  double minimumSegmentMass = 20;
  // Hidden arms (not PaperForceDynamics). An arm segment that pulls fewer voxels than this
  // fraction of the boundary voxels its shape shows in full view (surface area over a
  // voxel face's area) is taken as hidden, e.g. a forearm against the torso, whose hull
  // swallows it; the few voxels left are then mostly the hull's phantom wedges. Each
  // missing voxel holds the segment where the frame started, relative to its parent (a
  // forearm also keeps its upper arm's twist, the plane it bends in). In [0, 1]; 0 turns
  // it off.
  double hiddenSegmentFraction = 0.5;
  // A hidden forearm's hold gives way towards a relaxed elbow: each frame the held elbow
  // angle moves this fraction ([0, 1]) of the way to hiddenElbowRestAngle (rad, [0, 2.5]:
  // an arm hanging at rest), since the hull cannot show a forearm it swallows and the
  // angle of the frame it disappeared in is often mid-swing. 0 holds the angle as it was.
  double hiddenElbowRelaxation = 0.05;
  double hiddenElbowRestAngle = 0.35;
  // Hull containment (not PaperForceDynamics): the body lies inside its visual hull, so
  // a point on an arm segment's axis with no occupied voxel within half a voxel's diagonal
  // is pulled towards the nearest one, with the stiffness of this many voxel springs. It
  // brings back a hidden forearm the hold would keep bent off the body. Arms only (see
  // track/containment.hpp). >= 0; 0 turns it off.
  double hullContainmentWeight = 10;
  // Silhouette coverage (not PaperForceDynamics; needs Tracker::setCameras): the model
  // should cover each camera's image of the hull. That image is cut into cells of about a
  // voxel's image, at least coverageMinCell (m) wide at the body; a cell none of whose
  // voxels lies within coverageTolerance voxels of the model's surface is bare, and its
  // voxel nearest to the model pulls that voxel's segment like silhouetteCoverageWeight
  // voxel springs on an arm, silhouetteCoverageLegWeight on a leg (see track/coverage.hpp).
  // It tells apart what the voxel springs cannot: an arm bent in the wrong plane lying
  // along the hull's phantom wedges. The trunk and head get none. Weights >= 0 (0 turns
  // that part off); the tolerance in [0, 100) voxels (0.87: half a voxel's diagonal, the
  // farthest a surface through a cell passes from its centre); coverageMinCell in [0, 1).
  double silhouetteCoverageWeight = 7;
  double silhouetteCoverageLegWeight = 0.7;
  double coverageTolerance = 0.87;  // voxels
  double coverageMinCell = 0.0254;  // m
  // k t^2 / 2: spring constant times the virtual time step squared over two (the
  // paper's time is arbitrary). With 1 a segment pulled by all its voxels along one
  // direction moves by their mean pull in one iteration; a surface pulls only along its
  // normal, so 1 under-steps in the directions few normals share. PaperForceDynamics uses
  // it throughout; ForceDynamics starts each frame with it, multiplies it by
  // stepGainGrowth after every step the energy check accepts, up to maxStepGain, and
  // halves it with every step it undoes: a longer virtual time step where the springs
  // allow one, never one that raises the energy. stepGain in (0, 2), stepGainGrowth in
  // [1, 10], maxStepGain in [stepGain, 10].
  double stepGain = 1.4;
  double stepGainGrowth = 1.5;
  double maxStepGain = 3;
  // Levenberg-Marquardt damping (GaussNewton only): the Hessian diagonal is scaled by
  // 1 + damping, >= 0, so that directions the residuals barely constrain take short steps
  // instead of the undamped solve's overshoot.
  double damping = 1e-3;
  // Velocity limits: the largest change from the pose the frame started in (the previous
  // frame's), each > 0; a step beyond one is scaled back to it and flagged
  // kTrackVelocityLimit. A body moves only so far in a frame, so a larger change is the
  // springs pulling a segment onto data that is not its own.
  double maxTorsoTranslationPerFrame = 0.25;  // m
  double maxTorsoRotationPerFrame = 0.6;      // rad
  double maxJointRotationPerFrame = 1.2;      // rad, ball joints and hinges
  // Self-collision: forearms may not enter the torso or the other arm, shins may not
  // enter the other leg, by more than collisionTolerance (surface overlap, m, >= 0). The
  // shapes are rigid stand-ins (the torso a slab as wide at the hips as at the chest,
  // the limbs capsules), so real poses overlap them by centimetres (a hand resting at the
  // hip sits inside the slab): the tolerance must exceed that, or the guard refuses the
  // true pose and, with it, the steps of the limb that led there.
  bool selfCollision = true;
  double collisionTolerance = 0.08;
  // Voxel buffers are sized for this many voxels up front; a larger frame grows them
  // once (the only allocation outside construction).
  int expectedVoxelCount = 60000;
  // A hull that is not the body: a frame with more than implausibleVoxelRatio times, or
  // fewer than its inverse, the median voxel count of the last frames tracked (a blank
  // frame, a frame of noise, a camera's frame from another time, a light switched on) is
  // not tracked: the pose is held and kTrackImplausibleHull set, because one such frame
  // pulls the model off the body and the frames after it start from there. After
  // maxImplausibleFrames of them in a row the count is taken as the body's again (the
  // person did change, or a second one came in). 0 turns the test off; at least 1.5.
  double implausibleVoxelRatio = 3.0;
  int maxImplausibleFrames = 10;

  bool isValid(std::string* why) const;
  // The solver and weights ask for the silhouette coverage (it then runs once the tracker
  // has cameras).
  bool usesSilhouetteCoverage() const {
    return solver != Solver::PaperForceDynamics &&
           (silhouetteCoverageWeight > 0 || silhouetteCoverageLegWeight > 0);
  }
};

// Bits of TrackSummary::flags.
enum TrackFlag : unsigned {
  kTrackNoVoxels = 1u << 0,              // empty voxel list: the pose was left unchanged
  kTrackSegmentWithoutVoxels = 1u << 1,  // some segment had no voxels (carried by others)
  kTrackJointLimit = 1u << 2,            // a joint limit stopped a step
  kTrackVelocityLimit = 1u << 3,         // a velocity limit stopped a step
  kTrackSelfCollision = 1u << 4,         // a limb step was refused to avoid interpenetration
  kTrackNotConverged = 1u << 5,          // maxIterations reached before convergence
  kTrackNonFiniteStep = 1u << 6,         // a step was not finite and was dropped
  kTrackBadVoxelSize = 1u << 7,          // voxel_size <= 0: the frame was not used
  kTrackNonFiniteVoxels = 1u << 8,       // voxels with a NaN or infinite coordinate, left out
  kTrackVoxelsTooSpread = 1u << 9,       // voxels over a box of more than 2^27 cells (or 4096
                                         // a side): the frame was not used
  kTrackImplausibleHull = 1u << 10,      // the voxel count jumped (implausibleVoxelRatio):
                                         // the frame was not used, the pose held
};

struct TrackSummary {
  int iterations = 0;
  bool converged = false;
  // Root mean square distance (m) between the voxels that pull and the model surface,
  // after the last iteration's association.
  double residual = 0;
  int voxelsInput = 0;
  int surfaceVoxels = 0;  // boundary voxels of the grid; interior ones do not pull
  std::array<int, kSegmentCount> voxelsPerSegment{};  // the final association
  // Cells of the cameras' images of the hull the model left bare in the last iteration
  // (silhouette coverage; 0 without cameras).
  int bareCells = 0;
  // ForceDynamics only: the energy (m^2: half the squared spring lengths plus the
  // priors') at the last pose the step control accepted, and the steps it undid.
  double energy = 0;
  int rejectedSteps = 0;
  unsigned flags = 0;
  std::string report() const;  // one line for logs
};

// Tracks one body through a stream of voxel frames. Not copyable; one per person.
class Tracker {
 public:
  // Throws hulltrack::Error when the options are invalid.
  Tracker(const BodyModel& model, const Pose& initial, const TrackerOptions& options = {});
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Moves the pose to fit this frame's voxels. Never throws, never yields NaN.
  TrackSummary track(const std::vector<Eigen::Vector3f>& voxels, double voxel_size);
  const Pose& pose() const;
  void setPose(const Pose& pose);
  // The cameras the voxels are carved from (any image scale), for the silhouette coverage;
  // without them (the default) the term is off. Throws hulltrack::Error for an invalid
  // camera.
  void setCameras(const std::vector<Camera>& cameras);
  // The cameras (indices into setCameras') that have no frame for the voxels of the next
  // track() calls: they carved nothing, so the silhouette coverage leaves them out. Empty
  // (the default): every camera.
  void setMissingCameras(const std::vector<std::size_t>& missing);
  const BodyModel& model() const;
  const TrackerOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------------
// Acquisition

struct AcquisitionOptions {
  // The direction the person roughly faces (world, horizontal part used), or none. A
  // T-pose is nearly symmetric front to back; acquireBody() tells front from back by the
  // feet, which point forwards, and uses this hint only where the feet do not show it
  // (then it is needed: without it such a body is refused). Where the feet clearly point
  // the other way the feet win and AcquisitionResult::note says so.
  std::optional<Eigen::Vector3d> facing;
  // Plausible standing heights, m (floor to the top of the head), 0 < minStature <
  // maxStature; a frame whose hull stands outside them is refused, since it is not a
  // person in the initialisation pose (a part of one, a crouch, or something else).
  double minStature = 1.2, maxStature = 2.2;
  // Largest angle between an arm and the horizontal, and a leg and the vertical, rad, in
  // (0, pi/2); beyond either the frame is refused with what to change. The limbs are
  // measured as straight parts sticking out of the trunk, which they are only near the
  // T-pose.
  double maxArmElevation = 0.62, maxLegTilt = 0.45;
  // The paper's rigid 25-DOF torso: a chest that cannot move on it (see body.hpp), for
  // comparing with the paper; off (the default) the chest turns on the lower trunk, as a
  // walker's shoulders do against the pelvis.
  bool rigidTorso = false;
  bool isValid(std::string* why) const;
};

struct AcquisitionResult {
  // Set when the voxels show a person in the initialisation pose; otherwise `reason`
  // says what was missing and what the person should change (e.g. "arms are not
  // extended to the sides (no left arm): raise the left arm to shoulder height").
  std::optional<BodyModel> model;
  Pose pose;  // the fitted initial pose (valid with `model`)
  std::string reason;
  // With a model: anything the caller should know, e.g. that the feet contradicted the
  // facing hint; empty otherwise.
  std::string note;
  explicit operator bool() const { return model.has_value(); }
};

// Measures a body from one frame of voxels of a person standing erect, arms out to the
// sides, legs apart: keeps the largest connected part of the grid, grows torso, head,
// arms and legs out from the centre, fits principal axes to each part and derives the
// segment lengths, radii and joint placements (limb splits into upper and lower
// segments follow the default model's proportions, since a straight limb shows none).
AcquisitionResult acquireBody(const std::vector<Eigen::Vector3f>& voxels, double voxel_size,
                              const AcquisitionOptions& options = {});

}  // namespace hulltrack
