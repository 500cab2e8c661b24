#pragma once
// Synthetic capture with ground truth (the protocol of the paper's Section 4, with the full
// camera model): a BVH skeleton dresses in capsules and ellipsoids, is ray cast into every
// camera of a rig through that camera's distortion, and comes out as images plus the
// world positions of its joints.
//
// Frames: world = the rig's world (metres), the floor is the plane z = 0. In a Z-up world
// (hulltrack's rigs) the BVH is placed by bvhToWorld() ((x, y, z)_world = (x, -z, y)_bvh);
// in a Z-down world (rigUp() = -Z, e.g. utrecht4) by (x, z, -y)_bvh. Then it is shifted
// over the floor so that the middle of its root trajectory sits below the rig's focus.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hulltrack/bvh.hpp"
#include "hulltrack/evaluation.hpp"
#include "hulltrack/joints.hpp"
#include "hulltrack/rig.hpp"

namespace hulltrack {

// The body segments of the rendered person (one colour each).
enum class BodyPart : int {
  Torso,
  Pelvis,
  Neck,
  Head,
  LeftUpperArm,
  RightUpperArm,
  LeftForearm,
  RightForearm,
  LeftHand,
  RightHand,
  LeftThigh,
  RightThigh,
  LeftShin,
  RightShin,
  LeftFoot,
  RightFoot,
};
inline constexpr int kBodyPartCount = 16;
inline constexpr std::array<std::string_view, kBodyPartCount> kBodyPartNames = {
    "torso",        "pelvis",        "neck",      "head",       "left_upper_arm", "right_upper_arm",
    "left_forearm", "right_forearm", "left_hand", "right_hand", "left_thigh",     "right_thigh",
    "left_shin",    "right_shin",    "left_foot", "right_foot"};
// Throws hulltrack::Error listing the valid names.
BodyPart bodyPartFromName(const std::string& name);

// One solid of the body surface. A capsule is every point within `radius` of segment
// [a, b]; an ellipsoid is centre + axes * diag(semi_axes) * unit sphere (axes orthonormal
// columns, world = centre + axes * local).
struct BodyPrimitive {
  enum class Shape { Capsule, Ellipsoid };
  Shape shape = Shape::Capsule;
  BodyPart part = BodyPart::Torso;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Zero();

  static BodyPrimitive capsule(BodyPart part, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               double radius);
  // A sphere is an ellipsoid with equal semi-axes.
  static BodyPrimitive sphere(BodyPart part, const Eigen::Vector3d& centre, double radius);
};

// The body surface of a skeleton: which joints bound each segment and how thick it is.
// Radii are an adult's (head 0.10 m, upper arm 0.05 m, thigh 0.075 m, ...) scaled by the
// skeleton's leg length against an adult's 0.84 m, so a child-sized skeleton gets a
// child-sized body.
class BodySurface {
 public:
  BodySurface(const Bvh& bvh, const JointRoles& roles);
  // Primitives for one pose, from the world positions of every BVH joint.
  std::vector<BodyPrimitive> primitives(const std::vector<Eigen::Vector3d>& world_joints) const;
  double scale() const { return scale_; }

 private:
  JointRoles roles_;
  std::array<int, 2> hand_end_{}, foot_end_{};  // left, right: ends of the hand/foot chains
  double scale_ = 1;
};

// How the renderer paints. Colours are BGR grey levels.
struct RenderOptions {
  double noise_sigma = 0;  // Gaussian sensor noise, grey levels, independent per channel
  bool shadows = false;    // cast shadow of the body on the floor (the plane up . x = 0)
  // The world's up direction; the floor is the plane through the origin normal to it.
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  // Direction towards the (distant) light that casts the shadow, world frame; must be
  // above the floor (up . light > 0.05). SyntheticScene turns it with a Z-down world.
  Eigen::Vector3d light_direction = Eigen::Vector3d(0.35, 0.25, 1.0).normalized();
  double shadow_factor = 0.6;  // a shadowed floor pixel is this times as bright (same hue)
  // This segment gets the background's own colour plus `camouflage_offset` grey levels:
  // the near-invisible segment the paper reports as its failure case.
  std::optional<BodyPart> camouflaged_part;
  double camouflage_offset = 8;
  std::uint64_t seed = 1;  // same seed, same noise
};

// Renders body primitives into every camera of a rig by ray casting. Each camera's rays
// (distortion included, through Camera::rayDirection) are tabulated once at construction;
// per frame, 16x16 pixel tiles are culled against each primitive's bounding sphere with the
// tile's ray cone, which is exact under any distortion, then every pixel of a surviving
// tile is intersected with the tile's primitives. Tiles run in parallel (cv::parallel_for_).
class BodyRenderer {
 public:
  BodyRenderer(const Rig& rig, const RenderOptions& options);
  ~BodyRenderer();
  BodyRenderer(const BodyRenderer&) = delete;
  BodyRenderer& operator=(const BodyRenderer&) = delete;

  // Renders `body` over `backgrounds` (one BGR image of each camera's size, in rig order)
  // into `images` (reallocated when needed). `frame_key` selects the noise: the same key
  // and seed give the same images. `masks`, when given, receives per camera the exact
  // foreground (CV_8UC1, 255 where a pixel's ray hits the body, before noise).
  void render(const std::vector<BodyPrimitive>& body, const std::vector<cv::Mat>& backgrounds,
              std::uint64_t frame_key, std::vector<cv::Mat>& images,
              std::vector<cv::Mat>* masks = nullptr) const;
  // The empty scene: backgrounds plus noise only.
  void renderEmpty(const std::vector<cv::Mat>& backgrounds, std::uint64_t frame_key,
                   std::vector<cv::Mat>& images) const;
  const Rig& rig() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What the rendered sequence is made of.
struct SynthOptions {
  double fps = 30;          // output frame rate; the mocap is resampled to it
  int first_bvh_frame = 0;  // --frames A:B, B exclusive; -1 = to the end
  int end_bvh_frame = -1;
  double hold_seconds = 1.0;   // initialisation T-pose held this long ...
  double blend_seconds = 0.5;  // ... then slerped into the first motion frame over this
  // Staging, applied in this order when the scene is made (see also stagingWarnings):
  // Metres, > 0: the skeleton (OFFSETs and root positions) scaled about the BVH origin so
  // that the body stands this tall (bvhStature); 0 keeps the file's size. (0.5, 3] m.
  double stature = 0;
  // Radians: the motion turned about the vertical through the BVH origin (turnMotion),
  // counter-clockwise about the world's up seen from above. Finite.
  double yaw = 0;
  // Shift the motion along the up direction so that the lowest point of the body surface
  // over the scene's frames (T-pose, blend and motion) touches the floor (a jump keeps
  // its flight); false keeps the file's height.
  bool floor_motion = false;
  bool centre_motion = true;  // shift the root trajectory's middle to the rig's focus ...
  // ... plus this horizontal offset, world metres (x, y); must be zero without centring.
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  RenderOptions render;
  // Uniform background colour (BGR) when no background frames are given.
  cv::Scalar background_colour = cv::Scalar(128, 128, 128);
  // Per camera (rig order) a FrameSource path of real empty-scene frames of that camera's
  // size or larger (then their centred crop of the camera's size, so that footage of
  // another camera, say utrecht4's 644x486, can stand behind the bench rig's 640x480 with
  // its own noise and lighting); empty for the uniform colour. The first `empty_scene_frames`
  // frames become the dataset's empty-scene frames, the next ones (up to 30) the plates behind the
  // person.
  std::vector<std::string> background_paths;
  int empty_scene_frames = 30;
};

// Ground truth of one output frame.
struct FrameTruth {
  int index = 0;
  double time = 0;       // seconds from the first output frame
  std::string phase;     // "tpose", "blend" or "motion"
  double bvh_frame = 0;  // fractional BVH frame shown (first frame during tpose/blend)
  std::array<Eigen::Vector3d, kJointCount> joints;  // joints.hpp order, world metres
  std::vector<Eigen::Vector3d> bvh_joints;          // every BVH joint, world metres
};

// The 15 joint centres of a frame's truth as a joint-file frame (no extra joints), the
// form hulltrack eval compares against.
JointFrame truthJointFrame(const FrameTruth& truth);

// A rendered sequence in memory: per frame the camera images and the truth. Thread-safe
// for concurrent truth(); render() uses the renderer's own threads.
class SyntheticScene {
 public:
  SyntheticScene(Bvh motion, JointRoles roles, Rig rig, SynthOptions options);
  ~SyntheticScene();

  int frameCount() const;
  double fps() const;
  const Rig& rig() const;
  const Bvh& motion() const;
  const SynthOptions& options() const;
  // Joint names of FrameTruth::bvh_joints, in order.
  std::vector<std::string> bvhJointNames() const;

  FrameTruth truth(int frame) const;
  std::vector<BodyPrimitive> body(int frame) const;
  // Images of output frame `frame`, one per camera in rig order (BGR8, camera size), and
  // optionally the exact foreground masks (see BodyRenderer::render).
  void render(int frame, std::vector<cv::Mat>& images, std::vector<cv::Mat>* masks = nullptr) const;
  // Empty-scene frame `index` (same noise model, independent noise).
  int emptySceneFrameCount() const;
  void renderEmptyScene(int index, std::vector<cv::Mat>& images) const;

  // The initialisation pose (arms stretched out sideways, legs apart) in BVH terms.
  const BvhPose& initialisationPose() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes a dataset directory (README "Synthetic datasets"): manifest.json and rig.yml
// (saveDataset), camN/%06d.png, camN/background/%06d.png, truth/joints.json and
// truth/joints.csv. `progress(done, total)` is called after each frame when given.
struct DatasetWriteOptions {
  int png_compression = 1;  // zlib level: 1 is fast and ~ as small for flat images
  std::optional<Eigen::Vector3d> volume_min, volume_max;  // written to the manifest
};
void writeSyntheticDataset(const SyntheticScene& scene, const std::filesystem::path& directory,
                           const DatasetWriteOptions& options,
                           const std::function<void(int, int)>& progress = {});

// ---------------------------------------------------------------------------------
// Staging a motion (SynthOptions' stature, yaw, floor and offset use these)

// Turns a motion about the vertical (BVH +Y) by `yaw` radians: the root's position and
// rotation channels of every frame (and its offset); the other joints keep their values.
void turnMotion(Bvh& motion, double yaw);
// Scales a skeleton and its motion by `factor` (> 0): every OFFSET and position channel.
void scaleMotion(Bvh& motion, double factor);
// Points the bone from `joint` to `child` along `target` (BVH axes) by changing the joint's
// local rotation in `pose` (the shortest turn); nothing when either vector is zero.
void aimBone(const Bvh& bvh, BvhPose& pose, int joint, int child, const Eigen::Vector3d& target);
// The standing height of the body that BodySurface dresses the skeleton in, metres: from
// the lowest point of its surface to the highest in the rest pose (every channel zero,
// BVH +Y up) with the legs straightened to hang plumb (a rest pose may splay them).
double bvhStature(const Bvh& bvh, const JointRoles& roles);
// Lowest and highest point of a primitive along unit direction `axis`.
std::pair<double, double> primitiveExtent(const BodyPrimitive& primitive,
                                          const Eigen::Vector3d& axis);
// Where the body of a scene leaves a capture volume (world box, metres) or a camera's view
// (any point of its outline outside the image or behind the camera), one line per problem
// naming the frames and how far, e.g. "the body leaves the capture volume in 12 of 90 frames
// (14-25), up to 0.08 m (the left hand, frame 20)"; empty when it stays inside.
std::vector<std::string> stagingWarnings(const SyntheticScene& scene,
                                         const Eigen::Vector3d& volume_min,
                                         const Eigen::Vector3d& volume_max);

// The world point the cameras of a rig look at: least-squares nearest point to all
// optical axes (for the bench rig, (0, 0, 1)).
Eigen::Vector3d rigFocus(const Rig& rig);
// The up direction of a rig's world: +Z, or -Z when the cameras sit below z = 0 on average
// (a Z-down world such as utrecht4's, whose floor checkerboard is z = 0 with Z down).
Eigen::Vector3d rigUp(const Rig& rig);

}  // namespace hulltrack
