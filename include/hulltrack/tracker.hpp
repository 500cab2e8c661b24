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
    // The paper's scheme (3.2.1-3.2.3): torso a = F/m, alpha = I^-1 tau about the
    // centroid; limbs tau = J^T F with one resultant per segment, alpha = M^-1 tau;
    // head alpha = I^-1 tau about the neck; adjustments a t^2/2 and alpha t^2/2.
    ForceDynamics,
    // Levenberg-Marquardt on the same point-to-surface residuals and Jacobians, all
    // DOF at once: the limbs' pull reaches the torso and steps are second order.
    GaussNewton,
  };
  Solver solver = Solver::ForceDynamics;
  // Iterations per frame (the paper's "several small adjustments"); stops earlier
  // once no point of the body moved more than convergenceDistance in an iteration.
  int maxIterations = 10;
  double convergenceDistance = 2e-4;  // m
  // Voxels farther than this plus half a voxel from every segment surface exert no pull
  // (the paper's maximum distance beyond which voxels are taken to be erroneous; half a
  // voxel is how far a boundary voxel centre strays either side of the surface moved in
  // by half a voxel, so the tolerance left for the model's misfit is the same at every
  // voxel size). A frame starts with a longer reach, initialAssociationDistance (not
  // less than the converged one), shrunk linearly to the converged one over the first
  // three iterations: far data then catches a limb that moved fast, while the converged
  // fit ignores the hull's phantom wedges (voxels no body part fills, 5-10 cm out where
  // an arm meets the torso or the legs cross), which pull arms and feet aside. Standard
  // scene, the other defaults as here, mean joint error: a flat 0.12 m 3.05 cm at
  // two-inch, 2.87 cm at one-inch; a flat 0.08 m 2.75 / 2.53 cm; 0.035 m + half a voxel
  // (0.060 / 0.048 m) 2.54 / 2.17 cm. Flat, two-inch was best at 0.06 m and one-inch at
  // 0.045 m; 0.045 m lost accuracy at two-inch (3.16 cm) and 0.03 m at one-inch (2.87).
  double maxAssociationDistance = 0.035;     // m, plus half the voxel size
  double initialAssociationDistance = 0.12;  // m, >= maxAssociationDistance
  // A segment's inertia uses at least this many voxels of mass, so that one or two
  // stray voxels cannot fling a segment whose own data is missing (the paper sets the
  // mass to the voxel count; with a single voxel it takes the full pull).
  double minimumSegmentMass = 20;
  // Hidden arms (GaussNewton only). An arm segment that pulls fewer voxels than this
  // fraction of the boundary voxels its shape shows in full view (surface area over a
  // voxel face's area) is taken as hidden, e.g. a forearm against the torso, whose hull
  // swallows it; the few voxels left are then mostly the hull's phantom wedges, which a
  // forearm folded up along the upper arm explains as well as the true one. Each missing
  // voxel holds the segment where the frame started, relative to its parent (a forearm
  // also keeps its upper arm's twist, the plane it bends in, which the upper arm's own
  // voxels do not see). Standard scene, left hand: 10.8 -> 6.0 cm at two-inch, 9.9 ->
  // 4.0 cm at one-inch (the other defaults as here). 0 turns it off.
  double hiddenSegmentFraction = 0.5;
  // A hidden forearm's hold (GaussNewton only) gives way towards a relaxed elbow: each frame the
  // held elbow angle is this fraction of the way to hiddenElbowRestAngle (rad, 20 degrees: an arm
  // hanging at rest). The hull cannot show a forearm it swallows, and what the hold keeps is the
  // angle of the frame it disappeared in, often mid-swing. Standard scene, LM, default scale:
  // two-inch 2.10 -> 2.05 cm (left hand 4.3 -> 3.8), one-inch 1.71 -> 1.68 (3.7 -> 3.4), noise 4 +
  // shadows 2.11 -> 2.10 and 1.70 -> 1.68, over utrecht4's room 2.22 -> 2.14 and 1.75 -> 1.72;
  // fractions 0.03-0.1 and rest angles 0.15-0.6 rad all gave 2.05-2.06 / 1.68-1.69 cm (builds that
  // set these; the CLI has no flag for them). 0 holds the angle as it was.
  double hiddenElbowRelaxation = 0.05;
  double hiddenElbowRestAngle = 0.35;
  // Hull containment (GaussNewton only): the body lies inside its visual hull, so a
  // point on an arm segment's axis with no occupied voxel within half a voxel's diagonal
  // is pulled towards the nearest one, with the stiffness of this many voxel springs.
  // It brings back a hidden forearm that the hold would keep bent off the body while
  // the true one, swallowed by the torso's hull, moves (standard scene at full
  // resolution, left hand 5.4 -> 4.1 cm, mean 2.23 -> 2.12 cm at two-inch; one-inch
  // unchanged, 1.74; weights 3 and 30 gave 2.13 and 2.11). Arms only (see
  // track/containment.hpp). 0 turns it off.
  double hullContainmentWeight = 10;
  // Silhouette coverage (GaussNewton only; needs Tracker::setCameras): the model should
  // cover each camera's image of the hull. That image is cut into cells of about a voxel's
  // image; a cell none of whose voxels lies within coverageTolerance voxels of the model's
  // surface is bare, and its voxel nearest to the model pulls that voxel's segment like
  // silhouetteCoverageWeight voxel springs on an arm, silhouetteCoverageLegWeight on a leg
  // (see track/coverage.hpp). It tells apart what the voxel springs cannot: an arm bent in
  // the wrong plane lying along the hull's phantom wedges. Standard scene, LM, mean joint
  // error: two-inch 2.05 -> 1.93 cm (right hand 3.3 -> 2.5), one-inch 1.68 -> 1.50 (2.9 ->
  // 1.8); noise 4 + shadows 2.10 -> 1.97 and 1.68 -> 1.50; utrecht4's room 2.14 -> 2.07 and
  // 1.72 -> 1.57. Arm weights 3-10 all gave 1.95-1.99 / 1.49-1.52 cm. Legs: without their
  // pull a shin folded up in the room at one-inch from frame 93 on (3.85 cm; the same at arm
  // weights 3-10); at the arms' weight the legs lose accuracy (two-inch 2.02 cm); a tenth
  // keeps both. The trunk and head get none: pulled too, two-inch went to 2.04 cm, and at
  // weight 10 a hand was lost. 0 turns it off.
  double silhouetteCoverageWeight = 7;
  double silhouetteCoverageLegWeight = 0.7;
  double coverageTolerance = 0.87;  // voxels: half a voxel's diagonal (0.7: 1.96, 1.0: 2.00 cm)
  // The cells are at least this wide at the body (m): what the coverage must see is an arm
  // centimetres out of place, and finer cells only cost time. One inch leaves two-inch and
  // one-inch voxels as they were; at half-inch it took tracking from 5.1-5.4 to 4.2-4.5 ms
  // per frame and the mean from 1.54 to 1.51 cm (`hulltrack run --cpu --voxel 0.0127`,
  // alternated).
  double coverageMinCell = 0.0254;
  // k t^2 / 2: spring constant times the virtual time step squared over two (the
  // paper's time is arbitrary). With 1 a torso moves by the mean pull in one iteration;
  // but a surface pulls only along its normal (round a limb, half an offset on
  // average), so 1 under-steps and 1.4 converges in fewer iterations. In (0, 2).
  double stepGain = 1.4;
  // Levenberg-Marquardt damping (GaussNewton only): relative to the Hessian diagonal.
  double damping = 1e-3;
  // Velocity limits: the largest change from the previous frame's pose per frame.
  double maxTorsoTranslationPerFrame = 0.25;  // m
  double maxTorsoRotationPerFrame = 0.6;      // rad
  double maxJointRotationPerFrame = 1.2;      // rad, ball joints and hinges
  // Self-collision: forearms may not enter the torso or the other arm, shins may not
  // enter the other leg, by more than collisionTolerance (surface overlap, m). The
  // shapes are rigid stand-ins (the torso a slab as wide at the hips as at the chest,
  // the limbs capsules), so real poses overlap them by centimetres: a hand resting at
  // the hip sits inside the slab. At 0.02 m the guard refused such poses and, with
  // them, the steps of the limb that led there (standard scene, mean joint error 2.85
  // -> 2.75 cm at two-inch and 2.64 -> 2.53 cm at one-inch from 0.02 to 0.04 m; with
  // the voxel-scaled association reach, 2.54 -> 2.39 and 2.17 -> 2.05 cm from 0.04 to
  // 0.05 m, where it levels off: 0.07 m gave 2.38 and 2.05 cm). With the silhouette
  // coverage the standard scene's left wrist, which rests at the hip from frame ~120 on
  // about 5 cm inside the slab, was the guard's: 0.05 -> 0.08 m took the left hand from
  // 3.52 to 3.43 cm at two-inch (mean 1.93 -> 1.92; noise 4 + shadows 1.97 -> 1.96, the real
  // room 2.07 -> 2.06) and left one-inch and half-inch bit for bit as they were; 0.07 gave
  // 3.48, 0.1 3.43.
  bool selfCollision = true;
  double collisionTolerance = 0.08;
  // Voxel buffers are sized for this many voxels up front; a larger frame grows them
  // once (the only allocation outside construction).
  int expectedVoxelCount = 60000;

  bool isValid(std::string* why) const;
  // The solver and weights ask for the silhouette coverage (it then runs once the tracker
  // has cameras).
  bool usesSilhouetteCoverage() const {
    return solver == Solver::GaussNewton &&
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
  // Plausible standing heights, m (floor to the top of the head); anything else is not
  // an initialisation pose.
  double minStature = 1.2, maxStature = 2.2;
  // Largest angle between an arm and the horizontal, and a leg and the vertical, rad.
  double maxArmElevation = 0.62, maxLegTilt = 0.45;
  // The paper's rigid 25-DOF torso: a chest that cannot move on it (see body.hpp).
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
