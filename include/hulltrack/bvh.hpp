#pragma once
// BVH motion capture files (Biovision hierarchy): reading, writing, forward kinematics and
// the mapping of a skeleton's joints to hulltrack's joint roles (joints.hpp).
//
// Conventions:
//   * Lengths are metres after reading: OFFSET and position channels are multiplied by the
//     reader's `scale` (1 for files in metres, 0.0254/0.45 = 0.05644 for CMU units;
//     guessBvhUnits() tells which from the skeleton). Rotation channels stay in degrees.
//   * A joint's rotation channels compose in the order they are listed (CHANNELS 3
//     Zrotation Xrotation Yrotation gives R = Rz * Rx * Ry), and rotate the joint's children.
//     Position channels, where a joint has them (the root, in most files), are its position
//     in the parent and replace its OFFSET, which is then only the rest pose's:
//     parent_from_joint = Translation(position channels, or OFFSET without them) * R. This
//     is how Blender's importer (io_anim_bvh) reads them: a file whose root OFFSET is its
//     rest position and whose root channels are absolute (MotionBuilder's, Blender's own
//     exports) stands where it was captured, and files with a zero root OFFSET (CMU) read
//     the same either way.
//   * Forward kinematics works in Y-up axes, the BVH convention; a Z-up file is turned
//     into them on reading (BvhUp::Z). `bvhToWorld()` is the rotation that places them
//     into hulltrack's Z-up world: (x, y, z)_world = (x, -z, y)_bvh, a +90 degree turn
//     about x (right-handed, det +1).
//   * Keywords and channel names are read without regard to case ("Zposition",
//     "ZPosition"); a joint name of several words is joined by '_' as Blender joins it.
//   * End Sites are joints too (end_site = true, no channels, named "<parent>_End"), so
//     that every point of the skeleton has a world position.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "hulltrack/joints.hpp"

namespace hulltrack {

enum class BvhChannel : int { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

struct BvhJoint {
  std::string name;
  int parent = -1;                                   // index into Bvh::joints, -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // from the parent, metres, BVH axes
  std::vector<BvhChannel> channels;                  // 0, 3 or 6 entries
  int first_channel = 0;  // column of the joint's first channel in Bvh::motion
  bool end_site = false;
};

struct Bvh {
  std::vector<BvhJoint> joints;     // file (depth-first) order: a parent precedes its children
  double frame_time = 1.0 / 120.0;  // seconds
  int channel_count = 0;
  // frames x channel_count, file column order; positions in metres, rotations in degrees.
  Eigen::MatrixXd motion;

  int frameCount() const { return static_cast<int>(motion.rows()); }
  // Index of the joint with this name, or -1.
  int indexOf(const std::string& name) const;
};

// Which of the file's axes points up: Y, the BVH convention, or Z (files from Z-up tools).
enum class BvhUp { Y, Z };

// Parses BVH text. `source` names the input in error messages; every error is a
// hulltrack::Error of the form "<source>:<line>: <what>" (duplicate joint names, unknown
// channels, wrong channel counts, non-finite numbers, short or missing motion rows).
// `scale` multiplies lengths; `up` = Z turns the file into Y-up axes,
// (x, y, z)_bvh = (x, z, -y)_file: offsets turn and each channel moves onto its turned
// axis (Yrotation of the file becomes a negated Zrotation), so writeBvh() then writes
// the same motion as a Y-up file.
Bvh parseBvh(std::istream& in, const std::string& source, double scale = 1.0, BvhUp up = BvhUp::Y);
Bvh readBvh(const std::filesystem::path& path, double scale = 1.0, BvhUp up = BvhUp::Y);
// Multiplies every length (OFFSETs, position channels) by `factor` (> 0, else throws).
void scaleBvh(Bvh& bvh, double factor);
// Writes the skeleton and motion in the Bvh's units (metres unless it was read with a
// scale of 1 from a file in other units). Numbers are written in their shortest exact
// form, so a read-write-read round trip reproduces every channel bit for bit.
void writeBvh(const Bvh& bvh, std::ostream& out);
void writeBvh(const Bvh& bvh, const std::filesystem::path& path);

// One pose of the skeleton: per joint a local rotation and a translation added to its
// OFFSET (the position channels; zero for joints without them).
struct BvhPose {
  std::vector<Eigen::Quaterniond> rotations;
  std::vector<Eigen::Vector3d> translations;
};
BvhPose restPose(const Bvh& bvh);              // every channel zero
BvhPose framePose(const Bvh& bvh, int frame);  // throws for an out-of-range frame
// Pose at a fractional frame (clamped to the motion): rotations slerped, translations
// interpolated linearly between the two neighbouring frames.
BvhPose framePose(const Bvh& bvh, double frame);
// Joint-wise blend: slerp of rotations, linear translations; w = 0 gives a, 1 gives b.
BvhPose blendPoses(const BvhPose& a, const BvhPose& b, double w);
// Converts a pose back to channel values (one motion row); rotations are decomposed in
// each joint's own channel order.
Eigen::VectorXd poseToChannels(const Bvh& bvh, const BvhPose& pose);

// Positions (metres, BVH axes) of every joint; optionally the global rotations too.
std::vector<Eigen::Vector3d> forwardKinematics(const Bvh& bvh, const BvhPose& pose,
                                               std::vector<Eigen::Quaterniond>* global = nullptr);
// The rotation from BVH axes (Y up) to hulltrack's world (Z up): (x, -z, y).
Eigen::Matrix3d bvhToWorld();

// The descendant of `joint` farthest from it in the pose whose joint positions are `rest`
// (from forwardKinematics): the end of its chain, e.g. a hand's or foot's End Site.
int farthestDescendant(const Bvh& bvh, const std::vector<Eigen::Vector3d>& rest, int joint);

// Which BVH joint(s) play each of hulltrack's joint roles. A role's position is the
// midpoint of its two joints (first == second for all roles but "head", whose position is
// the centre of the head: the midpoint of the Head joint and the end of the head chain).
struct JointRoles {
  std::array<std::array<int, 2>, kJointCount> joints;
  // The role positions from all joint positions of forwardKinematics().
  std::array<Eigen::Vector3d, kJointCount> positions(
      const std::vector<Eigen::Vector3d>& joint_positions) const;
};
// Recognises the joints by name, ignoring case, separators (' ', '_', '.', '-') and
// prefixes ("mixamorig:", "Character1:", "Bip01"), a side written "Left"/"L" before or
// after the name. The limbs follow whichever of these conventions finds the most of them:
//   CMU, DAZ-friendly: LeftShoulder/LeftElbow/LeftWrist (or lHand), LeftHip/LeftKnee/
//     LeftAnkle (or lFoot); also "lshoulder, lelbow, lhip, lknee";
//   MotionBuilder, Mixamo, HumanIK: LeftArm/LeftForeArm/LeftHand, LeftUpLeg/LeftLeg/LeftFoot
//     (their "LeftShoulder" is the clavicle);
//   Second Life, Poser, DAZ: lShldr/lForeArm/lHand, lThigh/lShin/lFoot (lCollar is the
//     clavicle; Genesis' lShldrBend, lForearmBend, lThighBend; Second Life's own skeleton,
//     mShoulderLeft/mElbowLeft/mWristLeft, mHipLeft/mKneeLeft/mAnkleLeft, is CMU's);
//   Unreal, MakeHuman, 3ds Max: upperarm_l/lowerarm_l/hand_l, thigh_l/calf_l/foot_l.
// Pelvis is the joint named hips, hip or pelvis (mPelvis), else the root; neck the "Neck"
// joint (or mNeck, neck_01, neck1, neckLower, lowerneck), and for a skeleton without one
// (Spine -> Head) the middle of the two shoulder joints; head the centre of the "Head"
// joint and its chain's end. Throws naming the missing roles.
JointRoles recogniseJointRoles(const Bvh& bvh);
// Reads a mapping file for any other skeleton: one role per line, "<role> <joint> [joint2]"
// with a role name of joints.hpp ("left_shoulder LeftArm"); '#' starts a comment. Roles
// left out are recognised by name as above. Errors name the file and the line.
JointRoles loadJointRoles(const std::filesystem::path& mapping, const Bvh& bvh);

// The length unit of a BVH read with scale 1, guessed from its legs: of metres,
// CMU units (0.45 inch), inches, centimetres and millimetres, the unit that makes the mean
// rest-pose leg (hip to knee to ankle, as the roles place them) closest in ratio to an
// adult's 0.84 m. Neighbouring units differ by 2.2 times or more, so an adult skeleton is
// told right; a child's may not be (give the scale). Throws for legs of no length.
struct BvhUnitGuess {
  double metres_per_unit = 1;
  std::string name;       // "metres", "centimetres", "inches", "CMU units (0.45 inch)", ...
  double leg_length = 0;  // in file units
};
BvhUnitGuess guessBvhUnits(const Bvh& bvh, const JointRoles& roles);

}  // namespace hulltrack
