// The accuracy suite's motions: the recorded ones under ../shared/data/mocap, clipped, and
// motions composed from key poses on the built-in CMU 131 skeleton.
#include <fmt/core.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <limits>

#include "accuracy/suite.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/pipeline.hpp"

namespace hulltrack::accuracy {
namespace {

namespace fs = std::filesystem;

// A key pose of a composed motion, in the body's own frame at rest (forward, left, up;
// BVH axes: up = +Y): directions of the limb bones, the turn and lean of the whole body,
// and how far the lowest point of the body is above the floor.
struct KeyPose {
  double time = 0;      // seconds
  double yaw_deg = 0;   // turn about the vertical
  double lean_deg = 0;  // forward lean of the whole body about its left axis
  double lift = 0;      // metres of the lowest joint above the floor (a jump's flight)
  // (forward, left, up) of the upper arm, forearm, thigh and shin; left side, then right
  // (the right side's "left" component points to the body's right, so that a symmetric
  // pose has the same numbers on both sides).
  Eigen::Vector3d upper_arm[2], forearm[2], thigh[2], shin[2];
};

// Standing, arms hanging a little away from the body, elbows slightly bent.
KeyPose standing(double time) {
  KeyPose k;
  k.time = time;
  for (int s = 0; s < 2; ++s) {
    k.upper_arm[s] = {0.0, 0.18, -1};
    k.forearm[s] = {0.25, 0.12, -1};
    k.thigh[s] = {0.0, 0.04, -1};
    k.shin[s] = {0.0, 0.02, -1};
  }
  return k;
}

void setArms(KeyPose& k, const Eigen::Vector3d& upper, const Eigen::Vector3d& fore) {
  for (int s = 0; s < 2; ++s) k.upper_arm[s] = upper, k.forearm[s] = fore;
}

// A knee bend of `degrees` with the thigh swung forward by `thigh_deg`.
void bendLeg(KeyPose& k, int side, double thigh_deg, double knee_deg) {
  const double t = thigh_deg * M_PI / 180, s = (thigh_deg - knee_deg) * M_PI / 180;
  k.thigh[side] = {std::sin(t), 0.04, -std::cos(t)};
  k.shin[side] = {std::sin(s), 0.02, -std::cos(s)};
}

struct Skeleton {
  Bvh bvh;
  JointRoles roles;
  Eigen::Vector3d forward, left, up;  // BVH axes, of the rest pose
  int joint(Joint j) const { return roles.joints[static_cast<int>(j)][0]; }
};

Skeleton builtInSkeleton() {
  Skeleton s;
  s.bvh = standardMotion();
  s.roles = recogniseJointRoles(s.bvh);
  const std::vector<Eigen::Vector3d> rest = forwardKinematics(s.bvh, restPose(s.bvh));
  s.up = Eigen::Vector3d::UnitY();
  s.left = rest[s.joint(Joint::LeftHip)] - rest[s.joint(Joint::RightHip)];
  s.left = (s.left - s.left.dot(s.up) * s.up).normalized();
  s.forward = s.left.cross(s.up);
  return s;
}

BvhPose keyPose(const Skeleton& s, const KeyPose& k) {
  BvhPose pose = restPose(s.bvh);
  // The lean about the body's left axis (positive tips the head forward), then the turn.
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(k.yaw_deg * M_PI / 180, s.up));
  const Eigen::Quaterniond root =
      yaw * Eigen::Quaterniond(Eigen::AngleAxisd(k.lean_deg * M_PI / 180, s.left));
  pose.rotations[0] = root * pose.rotations[0];
  // Limbs point in the turned (not leaned) frame, so that a leaning body keeps its legs
  // under it.
  const Eigen::Vector3d fh = yaw * s.forward, lh = yaw * s.left, world_up = s.up;
  auto dir = [&](const Eigen::Vector3d& v, int side) {
    const double sign = side == 0 ? 1 : -1;
    return Eigen::Vector3d(v.x() * fh + sign * v.y() * lh + v.z() * world_up);
  };
  const Joint shoulder[2] = {Joint::LeftShoulder, Joint::RightShoulder};
  const Joint elbow[2] = {Joint::LeftElbow, Joint::RightElbow};
  const Joint wrist[2] = {Joint::LeftWrist, Joint::RightWrist};
  const Joint hip[2] = {Joint::LeftHip, Joint::RightHip};
  const Joint knee[2] = {Joint::LeftKnee, Joint::RightKnee};
  const Joint ankle[2] = {Joint::LeftAnkle, Joint::RightAnkle};
  const std::vector<Eigen::Vector3d> rest = forwardKinematics(s.bvh, restPose(s.bvh));
  for (int side = 0; side < 2; ++side) {
    aimBone(s.bvh, pose, s.joint(shoulder[side]), s.joint(elbow[side]),
            dir(k.upper_arm[side], side));
    aimBone(s.bvh, pose, s.joint(elbow[side]), s.joint(wrist[side]), dir(k.forearm[side], side));
    aimBone(s.bvh, pose, s.joint(hip[side]), s.joint(knee[side]), dir(k.thigh[side], side));
    aimBone(s.bvh, pose, s.joint(knee[side]), s.joint(ankle[side]), dir(k.shin[side], side));
    // The foot flat and forward (a little down), whatever the shin does.
    const int toe = farthestDescendant(s.bvh, rest, s.joint(ankle[side]));
    aimBone(s.bvh, pose, s.joint(ankle[side]), toe, fh - 0.35 * world_up);
  }
  return pose;
}

// Samples key poses at `fps` (smoothstep between neighbours), the lowest joint of every
// frame `lift` above the floor (BVH y = 0).
Bvh compose(const Skeleton& s, const std::vector<KeyPose>& keys, double fps) {
  std::vector<BvhPose> poses;
  for (const KeyPose& k : keys) poses.push_back(keyPose(s, k));
  const double duration = keys.back().time;
  const int frames = static_cast<int>(std::lround(duration * fps)) + 1;
  Bvh bvh = s.bvh;
  bvh.frame_time = 1.0 / fps;
  bvh.motion.resize(frames, bvh.channel_count);
  std::size_t k = 0;
  for (int i = 0; i < frames; ++i) {
    const double t = i / fps;
    while (k + 2 < keys.size() && t > keys[k + 1].time) ++k;
    const double span = keys[k + 1].time - keys[k].time;
    const double w = std::clamp((t - keys[k].time) / span, 0.0, 1.0);
    const double smooth = w * w * (3 - 2 * w);
    BvhPose pose = blendPoses(poses[k], poses[k + 1], smooth);
    const double lift = keys[k].lift + (keys[k + 1].lift - keys[k].lift) * w;
    pose.translations[0] = Eigen::Vector3d::Zero();
    double lowest = std::numeric_limits<double>::max();
    for (const Eigen::Vector3d& p : forwardKinematics(bvh, pose)) lowest = std::min(lowest, p.y());
    pose.translations[0] = Eigen::Vector3d(0, lift - lowest, 0);
    bvh.motion.row(i) = poseToChannels(bvh, pose).transpose();
  }
  return bvh;
}

SuiteMotion composed(const Skeleton& s, const std::string& name, const std::string& what,
                     const std::vector<KeyPose>& keys) {
  SuiteMotion m;
  m.name = name;
  m.source = "composed: " + what + " (built-in CMU 131 skeleton)";
  m.bvh = compose(s, keys, 60);
  m.roles = s.roles;
  return m;
}

}  // namespace

std::vector<SuiteMotion> composedMotions() {
  const Skeleton s = builtInSkeleton();
  std::vector<SuiteMotion> out;
  {
    // Arms forward, overhead, out to the sides and up, down again.
    std::vector<KeyPose> k = {standing(0), standing(0.8), standing(1.5), standing(2.2),
                              standing(3.0)};
    setArms(k[1], {1, 0.1, 0}, {1, 0.05, 0.1});
    setArms(k[2], {0.1, 0.2, 1}, {0.1, 0.1, 1});
    setArms(k[3], {0.1, 1, 0.8}, {0.0, 0.6, 1});
    out.push_back(composed(s, "arms_raised", "arms forward, overhead, up to the sides", k));
  }
  {
    // A deep squat with the arms forward for balance, held, and up again.
    std::vector<KeyPose> k = {standing(0), standing(1.1), standing(1.7), standing(2.8)};
    for (int i : {1, 2}) {
      for (int side = 0; side < 2; ++side) bendLeg(k[i], side, 80, 120);
      k[i].lean_deg = 30;
      setArms(k[i], {1, 0.1, 0.1}, {1, 0.05, 0.1});
    }
    out.push_back(composed(s, "crouch", "a deep squat, arms forward", k));
  }
  {
    // Half a turn in place on small steps, one foot lifted every quarter second.
    std::vector<KeyPose> k;
    for (int i = 0; i <= 12; ++i) {
      KeyPose p = standing(0.25 * i);
      p.yaw_deg = 180.0 * std::clamp((i - 1) / 10.0, 0.0, 1.0);
      if (i >= 1 && i <= 11 && i % 2 == 1) bendLeg(p, (i / 2) % 2, 30, 55);
      k.push_back(p);
    }
    out.push_back(composed(s, "turn_in_place", "half a turn in place on small steps", k));
  }
  {
    // The right leg draws back and kicks forward to the height of the hips, arms swinging.
    std::vector<KeyPose> k = {standing(0),    standing(0.6), standing(1.0),
                              standing(1.25), standing(1.9), standing(2.5)};
    bendLeg(k[1], 1, -20, 70);
    bendLeg(k[2], 1, 75, 10);
    bendLeg(k[3], 1, 60, 40);
    k[2].upper_arm[0] = {0.6, 0.4, -0.4};
    k[2].upper_arm[1] = {-0.5, 0.4, -0.6};
    k[2].lean_deg = -8;
    out.push_back(composed(s, "kick", "a kick forward with the right leg", k));
  }
  {
    // Crouch, swing the arms up and jump 0.25 m, land in a crouch, stand.
    std::vector<KeyPose> k = {standing(0),    standing(0.6), standing(0.85), standing(1.0),
                              standing(1.15), standing(1.3), standing(1.5),  standing(2.3)};
    for (int i : {1, 6}) {
      for (int side = 0; side < 2; ++side) bendLeg(k[i], side, 55, 90);
      k[i].lean_deg = 20;
      setArms(k[i], {-0.6, 0.2, -0.8}, {-0.3, 0.1, -1});
    }
    setArms(k[2], {0.3, 0.3, 1}, {0.2, 0.2, 1});
    for (int i : {3, 4}) {
      setArms(k[i], {0.3, 0.5, 0.8}, {0.2, 0.4, 1});
      for (int side = 0; side < 2; ++side) bendLeg(k[i], side, 25, 40);
    }
    k[3].lift = 0.22, k[4].lift = 0.25;
    out.push_back(composed(s, "jump", "a jump of 0.25 m from a crouch", k));
  }
  return out;
}

std::vector<SuiteMotion> recordedMotions(const fs::path& mocap, double clip_seconds) {
  struct File {
    const char* path;
    const char* name;
    double scale;  // metres per unit: the metres file, or CMU units (data README)
  };
  const File files[] = {{"cmu_131_01_metres.bvh", "cmu_131_01", 1.0},
                        {"cmu_131_02.bvh", "cmu_131_02", 0.0254 / 0.45},
                        {"xia/angry_13_000.bvh", "xia_angry", 0.0254 / 0.45},
                        {"xia/neutral_01_000.bvh", "xia_neutral", 0.0254 / 0.45},
                        {"xia/old_13_000.bvh", "xia_old", 0.0254 / 0.45},
                        {"xia/strutting_01_000.bvh", "xia_strutting", 0.0254 / 0.45}};
  std::vector<SuiteMotion> out;
  for (const File& f : files) {
    const fs::path path = mocap / f.path;
    if (!fs::exists(path)) continue;
    SuiteMotion m;
    m.name = f.name;
    m.source = path.string();
    m.bvh = readBvh(path, f.scale);
    m.roles = recogniseJointRoles(m.bvh);
    // The clip: `clip_seconds` where the root travels farthest (the walking part), or the
    // whole file when it is shorter.
    const int n = m.bvh.frameCount();
    const int length = std::min(n, static_cast<int>(std::lround(clip_seconds / m.bvh.frame_time)));
    auto root = [&](int frame) {
      const Eigen::Vector3d p = forwardKinematics(m.bvh, framePose(m.bvh, frame))[0];
      return Eigen::Vector2d(p.x(), p.z());
    };
    int best = 0;
    double travel = -1;
    for (int a = 0; a + length <= n; a += std::max(1, length / 10)) {
      const double d = (root(a + length - 1) - root(a)).norm();
      if (d > travel) travel = d, best = a;
    }
    m.first_frame = best;
    m.end_frame = best + length;
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace hulltrack::accuracy
