// The synthetic sequence: initialisation pose, blend, resampled motion, placed in a rig.
#include <fmt/core.h>

#include <Eigen/Geometry>
#include <cmath>

#include "hulltrack/error.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack {
namespace {

// Plates behind the person are cycled; 15 frames of real background keep memory small
// (15 x 4 cameras x 1 MB) while still varying the real sensor noise.
constexpr int kMaxPlates = 15;

double smoothstep(double w) { return w * w * (3 - 2 * w); }

}  // namespace

Eigen::Vector3d rigFocus(const Rig& rig) {
  // Least squares: sum over cameras of (I - a a^T)(x - c) = 0.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Camera& cam : rig.cameras) {
    const Eigen::Vector3d axis = cam.R.row(2).transpose();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - axis * axis.transpose();
    A += P;
    b += P * cam.centre();
  }
  if (rig.size() < 2 || std::abs(A.determinant()) < 1e-9) {
    // One camera (or parallel axes): 3 m in front of the first camera.
    const Camera& cam = rig.cameras.at(0);
    return cam.centre() + 3.0 * Eigen::Vector3d(cam.R.row(2).transpose());
  }
  return A.ldlt().solve(b);
}

Eigen::Vector3d rigUp(const Rig& rig) {
  double height = 0;
  for (const Camera& cam : rig.cameras) height += cam.centre().z();
  return height < 0 ? Eigen::Vector3d(-Eigen::Vector3d::UnitZ()) : Eigen::Vector3d::UnitZ();
}

struct SyntheticScene::Impl {
  Bvh bvh;
  JointRoles roles;
  Rig rig;
  SynthOptions options;
  std::unique_ptr<BodySurface> surface;
  std::unique_ptr<BodyRenderer> renderer;
  int first = 0, end = 0;  // BVH frames [first, end)
  int hold_frames = 0, blend_frames = 0, motion_frames = 0;
  Eigen::Matrix3d to_world;
  Eigen::Vector3d world_offset = Eigen::Vector3d::Zero();
  BvhPose initialisation;
  std::vector<std::vector<cv::Mat>> plates;       // [camera][k]
  std::vector<std::vector<cv::Mat>> empty_scene;  // [camera][k], real backgrounds only

  BvhPose pose(int frame, std::string* phase, double* bvh_frame) const {
    if (frame < 0 || frame >= hold_frames + blend_frames + motion_frames)
      throw Error(fmt::format("synthetic frame {} out of range [0, {})", frame,
                              hold_frames + blend_frames + motion_frames));
    *bvh_frame = first;
    if (frame < hold_frames) {
      *phase = "tpose";
      return initialisation;
    }
    if (frame < hold_frames + blend_frames) {
      *phase = "blend";
      const double w = double(frame - hold_frames + 1) / (blend_frames + 1);
      return blendPoses(initialisation, framePose(bvh, first), smoothstep(w));
    }
    *phase = "motion";
    const int m = frame - hold_frames - blend_frames;
    *bvh_frame = first + m / (options.fps * bvh.frame_time);
    return framePose(bvh, std::min(*bvh_frame, double(end - 1)));
  }

  std::vector<Eigen::Vector3d> worldJoints(const BvhPose& p) const {
    std::vector<Eigen::Vector3d> joints = forwardKinematics(bvh, p);
    for (Eigen::Vector3d& j : joints) j = to_world * j + world_offset;
    return joints;
  }

  void buildInitialisationPose() {
    auto role = [&](Joint j) { return roles.joints[static_cast<int>(j)][0]; };
    const std::vector<Eigen::Vector3d> rest = forwardKinematics(bvh, restPose(bvh));
    const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
    Eigen::Vector3d lateral = rest[role(Joint::LeftHip)] - rest[role(Joint::RightHip)];
    lateral -= lateral.dot(up) * up;
    if (lateral.norm() < 1e-6)
      lateral = rest[role(Joint::LeftShoulder)] - rest[role(Joint::RightShoulder)];
    lateral -= lateral.dot(up) * up;
    if (lateral.norm() < 1e-6) throw Error("BVH skeleton: cannot tell its left from its right");
    lateral.normalize();

    // Arms stretched out sideways, legs straight and 8 degrees apart: the paper's
    // initialisation stance (standing erect, arms extended to the sides, legs separated).
    // For a skeleton whose rest pose already is that T-pose the arm aims change nothing.
    BvhPose t = restPose(bvh);
    const double splay = 8.0 * M_PI / 180.0;
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? 1 : -1;  // left is +lateral
      const Joint shoulder = side == 0 ? Joint::LeftShoulder : Joint::RightShoulder;
      const Joint elbow = side == 0 ? Joint::LeftElbow : Joint::RightElbow;
      const Joint wrist = side == 0 ? Joint::LeftWrist : Joint::RightWrist;
      const Joint hip = side == 0 ? Joint::LeftHip : Joint::RightHip;
      const Joint knee = side == 0 ? Joint::LeftKnee : Joint::RightKnee;
      const Joint ankle = side == 0 ? Joint::LeftAnkle : Joint::RightAnkle;
      const Eigen::Vector3d arm = sign * lateral;
      const Eigen::Vector3d leg = (-up * std::cos(splay) + sign * lateral * std::sin(splay));
      aimBone(bvh, t, role(shoulder), role(elbow), arm);
      aimBone(bvh, t, role(elbow), role(wrist), arm);
      aimBone(bvh, t, role(hip), role(knee), leg);
      aimBone(bvh, t, role(knee), role(ankle), leg);
    }
    // Root: the first frame's position and heading (rotation about the vertical only).
    const BvhPose first_pose = framePose(bvh, first);
    std::vector<Eigen::Quaterniond> global;
    const std::vector<Eigen::Vector3d> first_joints = forwardKinematics(bvh, first_pose, &global);
    Eigen::Vector3d heading_lateral = global[0] * lateral;
    heading_lateral -= heading_lateral.dot(up) * up;
    double yaw = 0;
    if (heading_lateral.norm() > 1e-6) {
      heading_lateral.normalize();
      yaw = std::atan2(lateral.cross(heading_lateral).dot(up), lateral.dot(heading_lateral));
    }
    t.rotations[0] = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, up)) * t.rotations[0];
    t.translations[0] = first_pose.translations[0];
    // Height: the lowest point of the T-pose stands where the first frame's lowest is.
    auto lowest = [&](const std::vector<Eigen::Vector3d>& p) {
      double m = std::numeric_limits<double>::max();
      for (const Eigen::Vector3d& x : p) m = std::min(m, x.dot(up));
      return m;
    };
    t.translations[0] += up * (lowest(first_joints) - lowest(forwardKinematics(bvh, t)));
    initialisation = t;
  }

  void placeInWorld() {
    // A Z-down world is the Z-up one turned by 180 degrees about x: (x, y, z) -> (x, -y, -z).
    const Eigen::Vector3d up = rigUp(rig);
    const Eigen::Matrix3d turn = up.z() > 0
                                     ? Eigen::Matrix3d::Identity()
                                     : Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal());
    to_world = turn * bvhToWorld();
    options.render.up = up;
    options.render.light_direction = turn * options.render.light_direction;
    world_offset.setZero();
    if (options.floor_motion) {
      // The lowest point of the body over every output frame (T-pose, blend, motion).
      double lowest = std::numeric_limits<double>::max();
      std::string phase;
      double bvh_frame;
      for (int f = 0; f < hold_frames + blend_frames + motion_frames; ++f)
        for (const BodyPrimitive& prim :
             surface->primitives(worldJoints(pose(f, &phase, &bvh_frame))))
          lowest = std::min(lowest, primitiveExtent(prim, up).first);
      world_offset = -lowest * up;
    }
    if (!options.centre_motion) return;
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
    Eigen::Vector2d hi = -lo;
    for (int f = first; f < end; ++f) {
      const BvhPose p = framePose(bvh, f);
      const Eigen::Vector3d root = to_world * forwardKinematics(bvh, p)[0];
      lo = lo.cwiseMin(root.head<2>());
      hi = hi.cwiseMax(root.head<2>());
    }
    const Eigen::Vector3d focus = rigFocus(rig);
    world_offset.head<2>() = focus.head<2>() + options.offset - 0.5 * (lo + hi);
  }

  void loadBackgrounds() {
    plates.assign(rig.size(), {});
    empty_scene.assign(rig.size(), {});
    if (options.background_paths.empty()) {
      for (std::size_t c = 0; c < rig.size(); ++c)
        plates[c].push_back(cv::Mat(rig.cameras[c].height, rig.cameras[c].width, CV_8UC3,
                                    options.background_colour));
      return;
    }
    if (options.background_paths.size() != rig.size())
      throw Error(fmt::format("{} background sources for {} cameras",
                              options.background_paths.size(), rig.size()));
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const Camera& cam = rig.cameras[c];
      auto source = FrameSource::open(options.background_paths[c]);
      std::vector<cv::Mat> frames;
      cv::Mat frame;
      for (int k = 0; k < options.empty_scene_frames + kMaxPlates && source->read(k, frame); ++k) {
        if (frame.cols < cam.width || frame.rows < cam.height)
          throw Error(fmt::format("background '{}' is {}x{}, smaller than camera '{}' ({}x{})",
                                  options.background_paths[c], frame.cols, frame.rows, cam.name,
                                  cam.width, cam.height));
        // Centred crop (resampling would smooth the footage's noise, which is the point).
        const cv::Rect crop((frame.cols - cam.width) / 2, (frame.rows - cam.height) / 2, cam.width,
                            cam.height);
        frames.push_back(frame(crop).clone());
      }
      if (frames.size() < 2)
        throw Error("background '" + options.background_paths[c] +
                    "' needs at least 2 frames (empty-scene frames and plates)");
      // The empty-scene frames and the plates behind the person are different frames, as
      // they would be in a real capture.
      const std::size_t empty_count =
          std::min<std::size_t>(options.empty_scene_frames, frames.size() / 2);
      empty_scene[c].assign(frames.begin(), frames.begin() + empty_count);
      plates[c].assign(frames.begin() + empty_count, frames.end());
    }
  }

  std::vector<cv::Mat> platesFor(int frame) const {
    std::vector<cv::Mat> b;
    for (const auto& p : plates) b.push_back(p[frame % p.size()]);
    return b;
  }
};

SyntheticScene::SyntheticScene(Bvh motion, JointRoles roles, Rig rig, SynthOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.bvh = std::move(motion);
  s.roles = roles;
  s.rig = std::move(rig);
  s.options = std::move(options);
  s.rig.validate();
  if (!(s.options.fps > 0 && s.options.fps <= 1000))
    throw Error(fmt::format("synth: fps {} must be in (0, 1000]", s.options.fps));
  if (!(s.options.hold_seconds >= 0) || !(s.options.blend_seconds >= 0))
    throw Error("synth: hold and blend durations must not be negative");
  if (s.options.empty_scene_frames < 1) throw Error("synth: at least 1 empty-scene frame");
  if (s.bvh.frameCount() == 0) throw Error("synth: the BVH has no motion frames");
  if (!(s.options.stature == 0 || (s.options.stature > 0.5 && s.options.stature <= 3.0)))
    throw Error(fmt::format("synth: stature {} m is not in (0.5, 3] (0 keeps the file's size)",
                            s.options.stature));
  if (!std::isfinite(s.options.yaw))
    throw Error(fmt::format("synth: yaw {} is not finite", s.options.yaw));
  if (!s.options.offset.allFinite())
    throw Error(fmt::format("synth: offset ({}, {}) m is not finite", s.options.offset.x(),
                            s.options.offset.y()));
  if (!s.options.centre_motion && !s.options.offset.isZero())
    throw Error("synth: an offset from the rig's focus needs the motion centred on it");
  if (s.options.stature > 0) scaleMotion(s.bvh, s.options.stature / bvhStature(s.bvh, s.roles));
  if (s.options.yaw != 0) turnMotion(s.bvh, s.options.yaw);
  s.first = s.options.first_bvh_frame;
  s.end = s.options.end_bvh_frame < 0 ? s.bvh.frameCount() : s.options.end_bvh_frame;
  if (s.first < 0 || s.end > s.bvh.frameCount() || s.first >= s.end)
    throw Error(fmt::format("synth: BVH frames {}:{} are not a non-empty range within [0, {})",
                            s.first, s.end, s.bvh.frameCount()));
  s.hold_frames = static_cast<int>(std::lround(s.options.hold_seconds * s.options.fps));
  s.blend_frames = static_cast<int>(std::lround(s.options.blend_seconds * s.options.fps));
  s.motion_frames = static_cast<int>(std::floor(
                        (s.end - 1 - s.first) * s.bvh.frame_time * s.options.fps + 1e-9)) +
                    1;
  s.surface = std::make_unique<BodySurface>(s.bvh, s.roles);
  s.buildInitialisationPose();
  s.placeInWorld();
  s.loadBackgrounds();
  s.renderer = std::make_unique<BodyRenderer>(s.rig, s.options.render);
}

SyntheticScene::~SyntheticScene() = default;

int SyntheticScene::frameCount() const {
  return impl_->hold_frames + impl_->blend_frames + impl_->motion_frames;
}
double SyntheticScene::fps() const { return impl_->options.fps; }
const Rig& SyntheticScene::rig() const { return impl_->rig; }
const Bvh& SyntheticScene::motion() const { return impl_->bvh; }
const SynthOptions& SyntheticScene::options() const { return impl_->options; }
const BvhPose& SyntheticScene::initialisationPose() const { return impl_->initialisation; }

std::vector<std::string> SyntheticScene::bvhJointNames() const {
  std::vector<std::string> names;
  for (const BvhJoint& j : impl_->bvh.joints) names.push_back(j.name);
  return names;
}

FrameTruth SyntheticScene::truth(int frame) const {
  FrameTruth t;
  t.index = frame;
  t.time = frame / impl_->options.fps;
  const BvhPose p = impl_->pose(frame, &t.phase, &t.bvh_frame);
  t.bvh_joints = impl_->worldJoints(p);
  t.joints = impl_->roles.positions(t.bvh_joints);
  return t;
}

std::vector<BodyPrimitive> SyntheticScene::body(int frame) const {
  std::string phase;
  double bvh_frame;
  return impl_->surface->primitives(impl_->worldJoints(impl_->pose(frame, &phase, &bvh_frame)));
}

void SyntheticScene::render(int frame, std::vector<cv::Mat>& images,
                            std::vector<cv::Mat>* masks) const {
  impl_->renderer->render(body(frame), impl_->platesFor(frame), static_cast<std::uint64_t>(frame),
                          images, masks);
}

int SyntheticScene::emptySceneFrameCount() const {
  return impl_->empty_scene[0].empty() ? impl_->options.empty_scene_frames
                                       : static_cast<int>(impl_->empty_scene[0].size());
}

void SyntheticScene::renderEmptyScene(int index, std::vector<cv::Mat>& images) const {
  if (index < 0 || index >= emptySceneFrameCount())
    throw Error(
        fmt::format("empty-scene frame {} out of range [0, {})", index, emptySceneFrameCount()));
  std::vector<cv::Mat> backgrounds;
  for (std::size_t c = 0; c < impl_->rig.size(); ++c)
    backgrounds.push_back(impl_->empty_scene[c].empty() ? impl_->plates[c][0]
                                                        : impl_->empty_scene[c][index]);
  // Keys far above any frame number, so the empty scene's noise is independent.
  impl_->renderer->renderEmpty(backgrounds, (std::uint64_t{1} << 40) + index, images);
}

}  // namespace hulltrack
