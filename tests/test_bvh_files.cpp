// The BVH files users bring: the fixtures of tests/data/bvh (written by make_fixtures.py
// from the shared mocap as Mixamo, MotionBuilder, Second Life, a Z-up tool and a neckless
// rig would have written them) read back to the source's motion, stand on the floor, name
// their units, and bad files are refused with the line.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hulltrack/bvh.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

namespace fs = std::filesystem;

fs::path fixture(const char* file) {
  return fs::path(HULLTRACK_SOURCE_DIR) / "tests" / "data" / "bvh" / file;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Role positions (world, metres) of frame `f`.
std::array<Eigen::Vector3d, kJointCount> roleWorld(const Bvh& bvh, const JointRoles& roles, int f) {
  std::vector<Eigen::Vector3d> p = forwardKinematics(bvh, framePose(bvh, f));
  for (Eigen::Vector3d& x : p) x = bvhToWorld() * x;
  return roles.positions(p);
}

// The lowest point of frame `f` (any joint or End Site), world z.
double lowestPoint(const Bvh& bvh, int f) {
  double low = 1e9;
  for (const Eigen::Vector3d& x : forwardKinematics(bvh, framePose(bvh, f)))
    low = std::min(low, (bvhToWorld() * x).z());
  return low;
}

struct Fixture {
  const char* file;
  BvhUp up;
  const char* units;  // the guessed unit's name
  double metres_per_unit;
  const char* source;  // under mocap/
  double source_scale;
  int source_first;  // fixture frame k is source frame source_first + 4 k
  bool head_moved;   // the head is not the source's (the neck folded into it)
};

const Fixture kFixtures[] = {
    {"mixamo_cm.bvh", BvhUp::Y, "centimetres", 0.01, "cmu_131_01_metres.bvh", 1, 480, false},
    {"motionbuilder_offset_cm.bvh", BvhUp::Y, "centimetres", 0.01, "xia/neutral_01_000.bvh",
     0.0254 / 0.45, 0, false},
    {"second_life_inches.bvh", BvhUp::Y, "inches", 0.0254, "cmu_131_01_metres.bvh", 1, 480, false},
    {"z_up_cm.bvh", BvhUp::Z, "centimetres", 0.01, "cmu_131_01_metres.bvh", 1, 480, false},
    {"no_neck_m.bvh", BvhUp::Y, "metres", 1, "cmu_131_01_metres.bvh", 1, 480, true},
};

// Every fixture: parsed, its roles found by name, its units guessed, and every role where
// the source motion has it, frame by frame; the body stands on the floor at a person's
// height. A reader that adds the root OFFSET to absolute position channels (the Mixamo
// and MotionBuilder files) lifts the body by the OFFSET, 0.87 m and 0.96 m.
TEST(BvhFiles, EachFixtureReadsAsItsSourceMotionOnTheFloor) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  for (const Fixture& fx : kFixtures) {
    SCOPED_TRACE(fx.file);
    Bvh bvh = readBvh(fixture(fx.file), 1.0, fx.up);
    ASSERT_EQ(bvh.frameCount(), 40);
    EXPECT_NEAR(bvh.frame_time, 1.0 / 30, 1e-6);
    const JointRoles roles = recogniseJointRoles(bvh);
    const BvhUnitGuess guess = guessBvhUnits(bvh, roles);
    EXPECT_EQ(guess.name, fx.units);
    EXPECT_DOUBLE_EQ(guess.metres_per_unit, fx.metres_per_unit);
    scaleBvh(bvh, guess.metres_per_unit);

    const Bvh source = readBvh(test::dataRoot() / "mocap" / fx.source, fx.source_scale);
    const JointRoles source_roles = recogniseJointRoles(source);
    double worst = 0, lowest = 1e9;
    for (int k = 0; k < bvh.frameCount(); ++k) {
      const auto a = roleWorld(bvh, roles, k);
      const auto b = roleWorld(source, source_roles, fx.source_first + 4 * k);
      for (int r = 0; r < kJointCount; ++r) {
        if (r == int(Joint::Neck) || (fx.head_moved && r == int(Joint::Head))) continue;
        worst = std::max(worst, (a[r] - b[r]).norm());
      }
      lowest = std::min(lowest, lowestPoint(bvh, k));
      EXPECT_GT(a[int(Joint::Head)].z(), 1.2) << k;
      EXPECT_LT(a[int(Joint::Head)].z(), 1.9) << k;
    }
    EXPECT_LT(worst, 1e-3) << "joints away from the source's motion";
    EXPECT_NEAR(lowest, 0.0, 0.06) << "the lowest point of the walk is off the floor";
  }
}

// The same skeleton written in metres, centimetres, millimetres, inches and CMU units:
// each is named for what it is.
TEST(BvhFiles, UnitGuessTellsEveryUnitOfOneSkeleton) {
  const Bvh cm = readBvh(fixture("mixamo_cm.bvh"));
  const JointRoles roles = recogniseJointRoles(cm);
  for (const auto& [name, metres] :
       {std::pair{"metres", 1.0}, std::pair{"centimetres", 0.01}, std::pair{"millimetres", 0.001},
        std::pair{"inches", 0.0254}, std::pair{"CMU units (0.45 inch)", 0.0254 / 0.45}}) {
    Bvh bvh = cm;
    scaleBvh(bvh, 0.01 / metres);  // now in `name`
    std::stringstream file;
    writeBvh(bvh, file);
    const Bvh read = parseBvh(file, "variant.bvh");
    const BvhUnitGuess guess = guessBvhUnits(read, recogniseJointRoles(read));
    EXPECT_EQ(guess.name, name);
    EXPECT_DOUBLE_EQ(guess.metres_per_unit, metres) << name;
    EXPECT_NEAR(guess.leg_length * metres, guessBvhUnits(cm, roles).leg_length * 0.01, 1e-9);
  }
}

// A Z-up file read as Y-up lies on its back: the up axis matters, and Z turns it exactly.
TEST(BvhFiles, ZUpFileStandsOnlyWhenReadZUp) {
  Bvh lying = readBvh(fixture("z_up_cm.bvh"), 0.01, BvhUp::Y);
  Bvh standing = readBvh(fixture("z_up_cm.bvh"), 0.01, BvhUp::Z);
  const JointRoles roles = recogniseJointRoles(standing);
  const auto up = roleWorld(standing, roles, 0), flat = roleWorld(lying, roles, 0);
  EXPECT_GT(up[int(Joint::Head)].z() - up[int(Joint::LeftAnkle)].z(), 1.2);
  EXPECT_LT(std::abs(flat[int(Joint::Head)].z() - flat[int(Joint::LeftAnkle)].z()), 0.5);
  // Written back, the Z-up read is an ordinary Y-up file of the same motion.
  std::stringstream file;
  writeBvh(standing, file);
  const Bvh again = parseBvh(file, "y_up.bvh");
  for (int k = 0; k < again.frameCount(); k += 13) {
    const auto a = roleWorld(again, roles, k), b = roleWorld(standing, roles, k);
    for (int r = 0; r < kJointCount; ++r) EXPECT_LT((a[r] - b[r]).norm(), 1e-6);
  }
}

// Position channels replace the OFFSET of the joint that has them (as Blender reads them):
// the root of the Mixamo file stands at its channels, not 87 cm above them; the 6-channel
// joints of the MotionBuilder file sit at their position channels.
TEST(BvhFiles, PositionChannelsReplaceTheOffset) {
  const Bvh bvh = readBvh(fixture("mixamo_cm.bvh"));
  ASSERT_GT(bvh.joints[0].offset.y(), 80);  // the rest position
  const std::vector<Eigen::Vector3d> p = forwardKinematics(bvh, framePose(bvh, 3));
  EXPECT_LT((p[0] - bvh.motion.row(3).head<3>().transpose()).norm(), 1e-12);
  // The rest pose stands at the OFFSET; poseToChannels gives the file's positions back.
  EXPECT_LT((forwardKinematics(bvh, restPose(bvh))[0] - bvh.joints[0].offset).norm(), 1e-12);
  EXPECT_LT(
      (poseToChannels(bvh, framePose(bvh, 3)).head<3>() - bvh.motion.row(3).head<3>().transpose())
          .cwiseAbs()
          .maxCoeff(),
      1e-9);

  // Every joint of the MotionBuilder file has position channels; they repeat its OFFSET,
  // so the skeleton is the one with rotation channels alone.
  const Bvh mb = readBvh(fixture("motionbuilder_offset_cm.bvh"));
  Bvh rotations_only = mb;
  rotations_only.channel_count = 0;
  std::vector<int> keep;
  for (std::size_t i = 0; i < mb.joints.size(); ++i) {
    BvhJoint& j = rotations_only.joints[i];
    if (j.end_site) continue;
    const bool root = j.parent < 0;
    for (std::size_t c = 0; c < j.channels.size(); ++c)
      if (root || c >= 3) keep.push_back(mb.joints[i].first_channel + int(c));
    if (!root) j.channels.erase(j.channels.begin(), j.channels.begin() + 3);
    j.first_channel = rotations_only.channel_count;
    rotations_only.channel_count += int(j.channels.size());
  }
  rotations_only.motion.resize(mb.frameCount(), rotations_only.channel_count);
  for (std::size_t c = 0; c < keep.size(); ++c)
    rotations_only.motion.col(Eigen::Index(c)) = mb.motion.col(keep[c]);
  for (int f = 0; f < mb.frameCount(); f += 7) {
    const auto a = forwardKinematics(mb, framePose(mb, f));
    const auto b = forwardKinematics(rotations_only, framePose(rotations_only, f));
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-3) << i;
  }
}

// Names as the conventions write them, in any case: each role lands on the joint that
// plays it in the CMU source.
TEST(BvhFiles, RecognisesEveryNamingConventionInAnyCase) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Bvh cmu = readBvh(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh");
  const JointRoles expected = recogniseJointRoles(cmu);
  auto renamed = [&](const std::map<std::string, std::string>& names,
                     char (*change)(char) = nullptr) {
    Bvh b = cmu;
    for (BvhJoint& j : b.joints) {
      const auto it = names.find(j.name);
      if (it != names.end()) j.name = it->second;
      if (change)
        for (char& c : j.name) c = change(c);
    }
    return b;
  };
  // DAZ-friendly (MakeHuman's CMU export): rshoulder, relbow, rhand, rhip, rknee, rfoot.
  const std::map<std::string, std::string> daz = {{"LeftShoulder", "lshoulder"},
                                                  {"LeftElbow", "lelbow"},
                                                  {"LeftWrist", "lhand"},
                                                  {"lhand", "lpalm"},
                                                  {"LeftHip", "lhip"},
                                                  {"LeftKnee", "lknee"},
                                                  {"LeftAnkle", "lfoot"},
                                                  {"RightShoulder", "rshoulder"},
                                                  {"RightElbow", "relbow"},
                                                  {"RightWrist", "rhand"},
                                                  {"rhand", "rpalm"},
                                                  {"RightHip", "rhip"},
                                                  {"RightKnee", "rknee"},
                                                  {"RightAnkle", "rfoot"},
                                                  {"Hips", "hip"},
                                                  {"Neck", "neck"},
                                                  {"lowerneck", "neck0"},
                                                  {"Head", "head"}};
  // Second Life / Poser: lShldr, lForeArm, lHand, lThigh, lShin, lFoot.
  const std::map<std::string, std::string> sl = {
      {"LeftShoulder", "lShldr"}, {"LeftElbow", "lForeArm"},   {"LeftWrist", "lHand"},
      {"lhand", "lMid1"},         {"LeftHip", "lThigh"},       {"LeftKnee", "lShin"},
      {"LeftAnkle", "lFoot"},     {"RightShoulder", "rShldr"}, {"RightElbow", "rForeArm"},
      {"RightWrist", "rHand"},    {"rhand", "rMid1"},          {"RightHip", "rThigh"},
      {"RightKnee", "rShin"},     {"RightAnkle", "rFoot"},     {"Hips", "hip"},
      {"LeftCollar", "lCollar"},  {"RightCollar", "rCollar"},  {"lowerneck", "chest3"}};
  // Unreal / MakeHuman game rig with a root namespace, and a 3ds Max biped.
  const std::map<std::string, std::string> unreal = {{"LeftShoulder", "rig:upperarm_l"},
                                                     {"LeftElbow", "rig:lowerarm_l"},
                                                     {"LeftWrist", "rig:hand_l"},
                                                     {"lhand", "rig:middle_01_l"},
                                                     {"LeftHip", "rig:thigh_l"},
                                                     {"LeftKnee", "rig:calf_l"},
                                                     {"LeftAnkle", "rig:foot_l"},
                                                     {"RightShoulder", "rig:upperarm_r"},
                                                     {"RightElbow", "rig:lowerarm_r"},
                                                     {"RightWrist", "rig:hand_r"},
                                                     {"rhand", "rig:middle_01_r"},
                                                     {"RightHip", "rig:thigh_r"},
                                                     {"RightKnee", "rig:calf_r"},
                                                     {"RightAnkle", "rig:foot_r"},
                                                     {"Hips", "rig:pelvis"},
                                                     {"Neck", "rig:neck_01"},
                                                     {"lowerneck", "rig:spine_04"},
                                                     {"Head", "rig:head"}};
  const std::map<std::string, std::string> biped = {{"LeftShoulder", "Bip01_L_UpperArm"},
                                                    {"LeftElbow", "Bip01_L_Forearm"},
                                                    {"LeftWrist", "Bip01_L_Hand"},
                                                    {"lhand", "Bip01_L_Finger2"},
                                                    {"LeftHip", "Bip01_L_Thigh"},
                                                    {"LeftKnee", "Bip01_L_Calf"},
                                                    {"LeftAnkle", "Bip01_L_Foot"},
                                                    {"RightShoulder", "Bip01_R_UpperArm"},
                                                    {"RightElbow", "Bip01_R_Forearm"},
                                                    {"RightWrist", "Bip01_R_Hand"},
                                                    {"rhand", "Bip01_R_Finger2"},
                                                    {"RightHip", "Bip01_R_Thigh"},
                                                    {"RightKnee", "Bip01_R_Calf"},
                                                    {"RightAnkle", "Bip01_R_Foot"},
                                                    {"Hips", "Bip01_Pelvis"},
                                                    {"Neck", "Bip01_Neck"},
                                                    {"lowerneck", "Bip01_Spine3"},
                                                    {"Head", "Bip01_Head"}};
  // Second Life's own skeleton: mShoulderLeft, mElbowLeft, mWristLeft, mHipLeft, ...
  const std::map<std::string, std::string> bento = {{"LeftShoulder", "mShoulderLeft"},
                                                    {"LeftElbow", "mElbowLeft"},
                                                    {"LeftWrist", "mWristLeft"},
                                                    {"LeftHip", "mHipLeft"},
                                                    {"LeftKnee", "mKneeLeft"},
                                                    {"LeftAnkle", "mAnkleLeft"},
                                                    {"RightShoulder", "mShoulderRight"},
                                                    {"RightElbow", "mElbowRight"},
                                                    {"RightWrist", "mWristRight"},
                                                    {"RightHip", "mHipRight"},
                                                    {"RightKnee", "mKneeRight"},
                                                    {"RightAnkle", "mAnkleRight"},
                                                    {"Hips", "mPelvis"},
                                                    {"Neck", "mNeck"},
                                                    {"Head", "mHead"},
                                                    {"LeftCollar", "mCollarLeft"},
                                                    {"RightCollar", "mCollarRight"}};
  auto upper = [](char c) {
    return static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  };
  auto lower = [](char c) {
    return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  };
  int variant = 0;
  for (const Bvh& b : {renamed(daz), renamed(sl), renamed(sl, +upper), renamed(sl, +lower),
                       renamed(unreal), renamed(biped), renamed(bento), renamed({}, +lower)}) {
    SCOPED_TRACE(variant++);
    const JointRoles roles = recogniseJointRoles(b);
    for (int r = 0; r < kJointCount; ++r)
      EXPECT_EQ(b.joints[roles.joints[r][0]].name, b.joints[expected.joints[r][0]].name)
          << kJointNames[r];
  }
}

// A skeleton without a neck joint (Spine -> Head): the neck is the middle of the shoulder
// joints, a few centimetres from where the source's neck joint is.
TEST(BvhFiles, NecklessSkeletonTakesTheNeckOnTheShoulderLine) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Bvh bvh = readBvh(fixture("no_neck_m.bvh"));
  const JointRoles roles = recogniseJointRoles(bvh);
  const auto& neck = roles.joints[int(Joint::Neck)];
  EXPECT_EQ(bvh.joints[neck[0]].name, "LeftUpperArm");
  EXPECT_EQ(bvh.joints[neck[1]].name, "RightUpperArm");
  EXPECT_EQ(bvh.joints[roles.joints[int(Joint::Head)][0]].name, "Head");
  const Bvh source = readBvh(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh");
  const JointRoles source_roles = recogniseJointRoles(source);
  double worst = 0;
  for (int k = 0; k < bvh.frameCount(); ++k) {
    const auto a = roleWorld(bvh, roles, k);
    const auto b = roleWorld(source, source_roles, 480 + 4 * k);
    worst = std::max(worst, (a[int(Joint::Neck)] - b[int(Joint::Neck)]).norm());
  }
  EXPECT_LT(worst, 0.05);
}

std::string parseError(const std::string& text) {
  try {
    std::istringstream in(text);
    parseBvh(in, "user.bvh");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

// The line of `text` (1-based) where `needle` first occurs.
int lineOf(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  return at == std::string::npos ? -1 : 1 + int(std::count(text.begin(), text.begin() + at, '\n'));
}

// Bad files, each from a real one: the error names the line and what is wrong there.
TEST(BvhFiles, BadFilesAreRefusedWithTheLine) {
  const std::string good = slurp(fixture("mixamo_cm.bvh"));
  ASSERT_EQ(parseError(good), "no error");
  auto replaced = [&](const std::string& from, const std::string& to, std::size_t nth = 0) {
    std::string t = good;
    std::size_t at = t.find(from);
    for (std::size_t k = 0; k < nth; ++k) at = t.find(from, at + 1);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  auto expectError = [](const std::string& error, const std::string& wanted) {
    EXPECT_NE(error.find(wanted), std::string::npos) << "wanted: " << wanted << "\ngot: " << error;
  };

  // Two joints of one name: both lines.
  const std::string twice = replaced("JOINT mixamorig:RightUpLeg", "JOINT mixamorig:LeftUpLeg");
  expectError(parseError(twice),
              fmt::format("user.bvh:{}: joint name 'mixamorig:LeftUpLeg' is used twice (first "
                          "on line {})",
                          lineOf(twice, "JOINT mixamorig:LeftUpLeg\n\t{\n\t\tOFFSET -"),
                          lineOf(twice, "JOINT mixamorig:LeftUpLeg")));
  // The MOTION cut short: a row missing, a row cut in the middle.
  const std::size_t last_row = good.rfind('\n', good.size() - 2);
  const int rows_end = lineOf(good, "Frame Time") + 40;
  expectError(
      parseError(good.substr(0, last_row + 1)),
      fmt::format("user.bvh:{}: missing motion row 40 of 40 (file ends early)", rows_end - 1));
  expectError(parseError(good.substr(0, last_row + 40)),
              fmt::format("user.bvh:{}: motion row has", rows_end));
  expectError(parseError(good.substr(0, last_row + 40)), "(is the file cut short?)");
  // A frame count far beyond the rows the file holds: refused at the first missing row,
  // without allocating for the claim (10^8 rows of this skeleton would be tens of GB).
  const std::string claimed = replaced("Frames: 40", "Frames: 99999999");
  expectError(parseError(claimed), "missing motion row 41 of 99999999 (file ends early)");
  // A channel count that does not match its names, a channel nobody knows.
  const std::string hips_channels =
      "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation";
  const int channels_line = lineOf(good, hips_channels);
  expectError(parseError(replaced(hips_channels, "CHANNELS 6 Xposition Yposition Zposition")),
              fmt::format("user.bvh:{}: CHANNELS 6 lists only 3 channel names", channels_line));
  expectError(parseError(replaced(hips_channels,
                                  "CHANNELS 6 Xposition Yposition Zposition "
                                  "Zrotation Yrotation Wrotation")),
              fmt::format("user.bvh:{}: unknown channel 'Wrotation'", channels_line));
  // More channels in the hierarchy than in the rows.
  std::istringstream good_in(good);
  const int channels = parseBvh(good_in, "user.bvh").channel_count;
  expectError(parseError(replaced("CHANNELS 3 Zrotation Yrotation Xrotation",
                                  "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
                                  "Xrotation")),
              fmt::format("user.bvh:{}: motion row has {} values, the HIERARCHY declares {}",
                          lineOf(good, "Frame Time") + 1, channels, channels + 3));
  // NaN in a row: the column and its channel.
  const int first_row = lineOf(good, "Frame Time") + 1;
  std::string with_nan = good;
  const std::size_t row_start = with_nan.find('\n', with_nan.find("Frame Time")) + 1;
  const std::size_t third = with_nan.find(' ', with_nan.find(' ', row_start) + 1) + 1;
  with_nan.replace(third, with_nan.find(' ', third) - third, "nan");
  expectError(parseError(with_nan),
              fmt::format("user.bvh:{}: column 3 (mixamorig:Hips Zposition): expected a finite "
                          "number, found 'nan'",
                          first_row));
  // A brace missing: MOTION comes inside the root.
  expectError(parseError(replaced("\t\t}\n\t}\n\tJOINT mixamorig:RightUpLeg",
                                  "\t\t}\n\tJOINT mixamorig:RightUpLeg")),
              fmt::format("user.bvh:{}: 'MOTION' inside joint 'mixamorig:Hips': a '}}' is "
                          "missing above",
                          lineOf(good, "MOTION") - 1));
}

// Blender's own importer reads the files with a root OFFSET and absolute channels, and a
// 6-channel joint, as readBvh does: every bone head where forwardKinematics puts its joint.
TEST(BlenderImport, OffsetFixturesLandWhereReadBvhPutsThem) {
  HULLTRACK_BLENDER_OR_SKIP(blender);
  const fs::path out = test::tempDir();
  for (const auto& [file, prefix] :
       {std::pair{"mixamo_cm.bvh", "mixamorig:"}, std::pair{"motionbuilder_offset_cm.bvh", ""}}) {
    SCOPED_TRACE(file);
    const Bvh bvh = readBvh(fixture(file));  // file units, as Blender imports at scale 1
    std::vector<std::string> bones;
    for (const char* b : {"Hips", "LeftHand", "RightFoot", "Head", "LeftLeg"})
      bones.push_back(std::string(prefix) + b);
    const fs::path tracks = out / (std::string(file) + ".json");
    std::string command = "\"" + blender + "\" -b --factory-startup --python \"" +
                          HULLTRACK_SOURCE_DIR + "/tests/blender_bvh_track.py\" -- \"" +
                          fixture(file).string() + "\" \"" + tracks.string() + "\"";
    for (const std::string& b : bones) command += " \"" + b + "\"";
    std::string log;
    ASSERT_EQ(test::runCommand(command, &log), 0) << log;
    const auto imported = nlohmann::json::parse(std::ifstream(tracks));
    ASSERT_EQ(imported["first_frame"].get<int>(), 1);
    ASSERT_EQ(imported["last_frame"].get<int>(), bvh.frameCount());
    for (const std::string& bone : bones) {
      const auto& track = imported["tracks"][bone];
      ASSERT_EQ(int(track.size()), bvh.frameCount()) << bone;
      double worst = 0;
      for (int f = 0; f < bvh.frameCount(); ++f) {
        const Eigen::Vector3d ours =
            bvhToWorld() * forwardKinematics(bvh, framePose(bvh, f))[bvh.indexOf(bone)];
        const Eigen::Vector3d theirs(track[f][0].get<double>(), track[f][1].get<double>(),
                                     track[f][2].get<double>());
        worst = std::max(worst, (ours - theirs).norm());
      }
      EXPECT_LT(worst, 0.01) << bone << ": Blender puts it up to " << worst << " cm away";
    }
  }
}

}  // namespace
}  // namespace hulltrack

namespace hulltrack {
namespace {

// Of a synth truth's motion frames (the initialisation T-pose stands up whatever the
// motion does), over every BVH joint and End Site: the lowest point, the highest, and the
// tallest frame's height from its lowest point to its highest.
struct TruthExtent {
  double low = 1e9, high = -1e9, tallest = 0;
};
TruthExtent truthExtent(const fs::path& truth_file) {
  const JointTrack truth = readJointFile(truth_file);
  TruthExtent e;
  for (const JointFrame& f : truth.frames) {
    if (f.phase != "motion") continue;
    double low = 1e9, high = -1e9;
    for (const Eigen::Vector3d& j : f.extra_joints)
      low = std::min(low, j.z()), high = std::max(high, j.z());
    e.low = std::min(e.low, low), e.high = std::max(e.high, high);
    e.tallest = std::max(e.tallest, high - low);
  }
  return e;
}

// synth prints the units it read a file in and why, --bvh-scale overrides them, --bvh-up z
// stands a Z-up file up; the rendered person stands on the floor at a person's height.
TEST(BvhCli, SynthGuessesTheUnitsAndStandsTheFileOnTheFloor) {
  const fs::path dir = test::tempDir();
  const std::string common =
      " --cameras 2 --frames 0:8 --hold 0.1 --blend 0.1 --empty-frames 1 --quiet --out ";
  for (const auto& [file, flags, units] :
       {std::tuple{"mixamo_cm.bvh", "", "units: centimetres, guessed from its legs"},
        std::tuple{"motionbuilder_offset_cm.bvh", "", "units: centimetres, guessed"},
        std::tuple{"second_life_inches.bvh", "", "units: inches, guessed"},
        std::tuple{"z_up_cm.bvh", " --bvh-up z", "units: centimetres, guessed"},
        std::tuple{"no_neck_m.bvh", " --bvh-scale 1", "units: 1 m per unit (--bvh-scale)"}}) {
    SCOPED_TRACE(file);
    const fs::path out = dir / file;
    std::string log;
    ASSERT_EQ(test::runCli(
                  "synth --motion " + fixture(file).string() + flags + common + out.string(), &log),
              0)
        << log;
    EXPECT_NE(log.find(units), std::string::npos) << log;
    const TruthExtent e = truthExtent(out / "truth" / "joints.json");
    // synth puts the body's lowest surface point on the floor, so the lowest joint sits
    // above it by about a foot's thickness.
    EXPECT_NEAR(e.low, 0.0, 0.1) << "feet off the floor";
    EXPECT_GT(e.tallest, 1.3);
    EXPECT_LT(e.high, 2.0);
  }
  // A Z-up file read Y-up lies on the floor; bad flags are refused by name.
  std::string log;
  ASSERT_EQ(test::runCli("synth --motion " + fixture("z_up_cm.bvh").string() + common +
                             (dir / "lying").string(),
                         &log),
            0)
      << log;
  EXPECT_LT(truthExtent(dir / "lying" / "truth" / "joints.json").tallest, 0.6);
  EXPECT_NE(log.find("a Z-up file? (--bvh-up z)"), std::string::npos) << log;
  test::expectRefused("synth --motion " + fixture("z_up_cm.bvh").string() + " --bvh-up x" + common +
                          (dir / "x").string(),
                      "--bvh-up");
  test::expectRefused("synth --motion " + fixture("z_up_cm.bvh").string() + " --bvh-scale -1" +
                          common + (dir / "x").string(),
                      "--bvh-scale");
}

// run --motion reads a user's file as synth does: a Z-up file in centimetres, tracked.
TEST(BvhCli, RunMotionTakesTheUnitsAndTheUpAxis) {
  const fs::path out = test::tempDir();
  std::string log;
  ASSERT_EQ(test::runCli("run --quick --quiet --motion " + fixture("z_up_cm.bvh").string() +
                             " --bvh-up z --out " + out.string(),
                         &log),
            0)
      << log;
  EXPECT_NE(log.find("units: centimetres, guessed"), std::string::npos) << log;
  const auto report = nlohmann::json::parse(std::ifstream(out / "report.json"));
  EXPECT_LT(report["evaluation"]["mean_m"].get<double>(), 0.05);
  EXPECT_EQ(report["evaluation"]["lost_frames"], 0);
}

// run and hull take a dataset directory as well as its manifest; a directory without
// one is refused by name.
TEST(BvhCli, RunAndHullTakeADatasetDirectory) {
  const fs::path dir = test::tempDir();
  std::string log;
  ASSERT_EQ(test::runCli("synth --motion " + fixture("mixamo_cm.bvh").string() +
                             " --cameras 3 --frames 0:4 --hold 0.1 --blend 0 --empty-frames 2 "
                             "--quiet --out " +
                             (dir / "set").string(),
                         &log),
            0)
      << log;
  ASSERT_EQ(test::runCli("hull " + (dir / "set").string() +
                             " --cpu --voxel two-inch --frame 1 --out " + (dir / "hull").string(),
                         &log),
            0)
      << log;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "hull" / "hull.json"));
  EXPECT_GT(report["voxels"].get<int>(), 100);
  // The run reads the frames (a clip this short holds no initialisation pose: exit 2).
  const int rc = test::runCli(
      "run " + (dir / "set").string() + " --cpu --quiet --out " + (dir / "run").string(), &log);
  EXPECT_TRUE(rc == 0 || rc == 2) << log;
  EXPECT_TRUE(fs::exists(dir / "run" / "voxels.ply")) << log;
  fs::create_directories(dir / "empty");
  test::expectRefused("run " + (dir / "empty").string() + " --cpu --quiet", "manifest.json");
  test::expectRefused("hull " + (dir / "empty").string() + " --cpu --out " + (dir / "x").string(),
                      "manifest.json");
}

}  // namespace
}  // namespace hulltrack
