// BVH reading, writing, forward kinematics and joint roles.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "hulltrack/bvh.hpp"
#include "hulltrack/error.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

std::filesystem::path mocap(const char* file) { return test::dataRoot() / "mocap" / file; }

// A two-joint skeleton in ZXY order with an End Site and 6 root channels.
const char* kTinyBvh = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Arm
  {
    OFFSET 1 2 3
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 0 0 0 0 0 0 0 0
1 2 3 30 -20 10 40 50 -60
)";

Bvh parse(const std::string& text, double scale = 1.0) {
  std::istringstream in(text);
  return parseBvh(in, "test.bvh", scale);
}

std::string parseError(const std::string& text) {
  try {
    parse(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

Eigen::Matrix3d elementary(char axis, double degrees) {
  const double a = degrees * M_PI / 180, c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d m;
  if (axis == 'X') m << 1, 0, 0, 0, c, -s, 0, s, c;
  if (axis == 'Y') m << c, 0, s, 0, 1, 0, -s, 0, c;
  if (axis == 'Z') m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

TEST(Bvh, ReadsTheCmuFileWithMixedChannelOrders) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Bvh bvh = readBvh(mocap("cmu_131_01_metres.bvh"));
  EXPECT_EQ(bvh.frameCount(), 995);
  EXPECT_NEAR(bvh.frame_time, 1.0 / 120.0, 1e-6);
  EXPECT_EQ(bvh.joints[0].name, "Hips");
  EXPECT_EQ(bvh.joints[0].channels.size(), 6u);
  const BvhJoint& knee = bvh.joints[bvh.indexOf("LeftKnee")];
  const BvhJoint& elbow = bvh.joints[bvh.indexOf("LeftElbow")];
  EXPECT_EQ(knee.channels, (std::vector<BvhChannel>{BvhChannel::Zrotation, BvhChannel::Yrotation,
                                                    BvhChannel::Xrotation}));
  EXPECT_EQ(elbow.channels, (std::vector<BvhChannel>{BvhChannel::Zrotation, BvhChannel::Xrotation,
                                                     BvhChannel::Yrotation}));
  EXPECT_EQ(bvh.channel_count, 6 + 30 * 3);
  EXPECT_GE(bvh.indexOf("Head_End"), 0);
  EXPECT_TRUE(bvh.joints[bvh.indexOf("Head_End")].end_site);
}

TEST(Bvh, CmuUnitsScaledToMetresMatchTheMetresFile) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  // Same subject, two takes: one in metres, one in CMU units (0.45 in per unit).
  const Bvh metres = readBvh(mocap("cmu_131_01_metres.bvh"));
  const Bvh units = readBvh(mocap("cmu_131_02.bvh"), 0.0254 / 0.45);
  for (const char* name : {"LeftKnee", "LeftAnkle", "RightKnee", "LeftElbow", "LeftWrist"}) {
    const double a = metres.joints[metres.indexOf(name)].offset.norm();
    const double b = units.joints[units.indexOf(name)].offset.norm();
    EXPECT_NEAR(a, b, 0.002) << name;
  }
  // Thigh + shin about 0.8 m: an adult's leg, so the scale is right.
  const double leg = metres.joints[metres.indexOf("LeftKnee")].offset.norm() +
                     metres.joints[metres.indexOf("LeftAnkle")].offset.norm();
  EXPECT_GT(leg, 0.7);
  EXPECT_LT(leg, 0.95);
}

TEST(Bvh, RestPoseForwardKinematicsIsTheSumOfOffsets) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Bvh bvh = readBvh(mocap("cmu_131_01_metres.bvh"));
  const std::vector<Eigen::Vector3d> p = forwardKinematics(bvh, restPose(bvh));
  for (std::size_t i = 0; i < bvh.joints.size(); ++i) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int j = static_cast<int>(i); j >= 0; j = bvh.joints[j].parent) sum += bvh.joints[j].offset;
    EXPECT_LT((p[i] - sum).norm(), 1e-12) << bvh.joints[i].name;
  }
}

TEST(Bvh, ForwardKinematicsComposesChannelsInListedOrder) {
  const Bvh bvh = parse(kTinyBvh);
  const std::vector<Eigen::Vector3d> p = forwardKinematics(bvh, framePose(bvh, 1));
  // Root: translation (1,2,3), R = Rz(30) Ry(-20) Rx(10); arm: Rz(40) Rx(50) Ry(-60).
  const Eigen::Matrix3d root = elementary('Z', 30) * elementary('Y', -20) * elementary('X', 10);
  const Eigen::Matrix3d arm = elementary('Z', 40) * elementary('X', 50) * elementary('Y', -60);
  const Eigen::Vector3d hips(1, 2, 3);
  const Eigen::Vector3d arm_pos = hips + root * Eigen::Vector3d(1, 2, 3);
  const Eigen::Vector3d end = arm_pos + root * arm * Eigen::Vector3d(0, -1, 0);
  EXPECT_LT((p[0] - hips).norm(), 1e-12);
  EXPECT_LT((p[1] - arm_pos).norm(), 1e-12);
  EXPECT_LT((p[2] - end).norm(), 1e-12);
}

TEST(Bvh, PoseToChannelsInvertsFramePose) {
  const Bvh bvh = parse(kTinyBvh);
  const Eigen::VectorXd row = poseToChannels(bvh, framePose(bvh, 1));
  const std::vector<Eigen::Vector3d> a = forwardKinematics(bvh, framePose(bvh, 1));
  Bvh copy = bvh;
  copy.motion.row(0) = row.transpose();
  const std::vector<Eigen::Vector3d> b = forwardKinematics(copy, framePose(copy, 0));
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-9);
}

TEST(Bvh, RoundTripKeepsEveryChannel) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  for (const auto& [file, scale] :
       {std::pair{"cmu_131_01_metres.bvh", 1.0}, std::pair{"cmu_131_02.bvh", 0.0254 / 0.45}}) {
    const Bvh a = readBvh(mocap(file), scale);
    const auto path = test::tempDir() / "round_trip.bvh";
    writeBvh(a, path);
    const Bvh b = readBvh(path);
    ASSERT_EQ(a.joints.size(), b.joints.size());
    for (std::size_t i = 0; i < a.joints.size(); ++i) {
      EXPECT_EQ(a.joints[i].name, b.joints[i].name);
      EXPECT_EQ(a.joints[i].parent, b.joints[i].parent);
      EXPECT_EQ(a.joints[i].channels, b.joints[i].channels);
      EXPECT_LT((a.joints[i].offset - b.joints[i].offset).norm(), 1e-9);
    }
    ASSERT_EQ(a.motion.rows(), b.motion.rows());
    ASSERT_EQ(a.motion.cols(), b.motion.cols());
    EXPECT_LT((a.motion - b.motion).cwiseAbs().maxCoeff(), 1e-6) << file;
    EXPECT_DOUBLE_EQ(a.frame_time, b.frame_time);
  }
}

TEST(Bvh, MalformedFilesGiveTheLineNumber) {
  std::string text = kTinyBvh;
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  // Missing closing brace of the End Site: the parser meets "}" where it wants one more,
  // and at the end finds MOTION where a '}' is due.
  EXPECT_NE(
      parseError(replaced("      OFFSET 0 -1 0\n    }", "      OFFSET 0 -1 0")).find("test.bvh:"),
      std::string::npos);
  EXPECT_NE(parseError(replaced("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation"))
                .find("test.bvh:9: CHANNELS count must be 3 or 6"),
            std::string::npos);
  EXPECT_NE(parseError(replaced("CHANNELS 3 Zrotation Xrotation Yrotation",
                                "CHANNELS 3 Zrotation Xrotation"))
                .find("test.bvh:9:"),
            std::string::npos);
  EXPECT_NE(parseError(replaced("1 2 3 30 -20 10 40 50 -60", "1 2 3 30 -20 10 40 50"))
                .find("test.bvh:20: motion row has 8 values, the HIERARCHY declares 9"),
            std::string::npos);
  EXPECT_NE(parseError(replaced("1 2 3 30 -20 10 40 50 -60", "1 2 3 30 -20 abc 40 50 -60"))
                .find("test.bvh:20: column 6 (Hips Xrotation): expected a number, found 'abc'"),
            std::string::npos);
  EXPECT_NE(
      parseError(replaced("OFFSET 1 2 3", "OFFSET 1 two 3")).find("test.bvh:8: expected a number"),
      std::string::npos);
  EXPECT_NE(parseError(replaced("Frames: 2", "Frames: 3")).find("motion row 3 of 3"),
            std::string::npos);
  EXPECT_NE(parseError(replaced("Frame Time: 0.5", "Frame Time: x")).find("test.bvh:18:"),
            std::string::npos);
  EXPECT_NE(parseError(replaced("Xrotation\n  JOINT", "Wrotation\n  JOINT"))
                .find("test.bvh:5: unknown channel"),
            std::string::npos);
  EXPECT_NE(parseError(text.substr(0, text.find("MOTION"))).find("missing MOTION"),
            std::string::npos);
  EXPECT_NE(parseError(text.substr(0, 60)).find("test.bvh:"), std::string::npos);
  EXPECT_NE(parseError("").find("empty file"), std::string::npos);
  EXPECT_NE(
      parseError("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n}\nMOTION\n").find("ROOT needs CHANNELS"),
      std::string::npos);
  // Every truncation is an Error, never a crash.
  for (std::size_t n = 0; n < text.size(); n += 7) {
    if (text.substr(0, n).find("0 0 0 0 0 0 0 0 0\n1 2") != std::string::npos) break;
    EXPECT_THROW(parse(text.substr(0, n)), Error) << n;
  }
}

TEST(Bvh, WorldMappingPutsBvhUpOntoWorldZ) {
  const Eigen::Matrix3d m = bvhToWorld();
  EXPECT_NEAR(m.determinant(), 1.0, 1e-12);
  EXPECT_EQ(m * Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ());
  EXPECT_EQ(m * Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, -3, 2));
}

TEST(Bvh, RecognisesCmuRoles) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Bvh bvh = readBvh(mocap("cmu_131_01_metres.bvh"));
  const JointRoles roles = recogniseJointRoles(bvh);
  auto name = [&](Joint j, int k = 0) { return bvh.joints[roles.joints[int(j)][k]].name; };
  EXPECT_EQ(name(Joint::LeftShoulder), "LeftShoulder");
  EXPECT_EQ(name(Joint::RightElbow), "RightElbow");
  EXPECT_EQ(name(Joint::LeftWrist), "LeftWrist");
  EXPECT_EQ(name(Joint::RightHip), "RightHip");
  EXPECT_EQ(name(Joint::LeftAnkle), "LeftAnkle");
  EXPECT_EQ(name(Joint::Pelvis), "Hips");
  EXPECT_EQ(name(Joint::Neck), "Neck");
  EXPECT_EQ(name(Joint::Head, 0), "Head");
  EXPECT_EQ(name(Joint::Head, 1), "Head_End");
}

// A MotionBuilder-named skeleton: LeftShoulder is the clavicle, LeftArm the shoulder joint.
const char* kMotionBuilderBvh = R"(HIERARCHY
ROOT mixamorig:Hips
{
 OFFSET 0 1 0
 CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
 JOINT mixamorig:Spine { OFFSET 0 0.3 0 CHANNELS 3 Zrotation Xrotation Yrotation
  JOINT mixamorig:Neck { OFFSET 0 0.2 0 CHANNELS 3 Zrotation Xrotation Yrotation
   JOINT mixamorig:Head { OFFSET 0 0.1 0 CHANNELS 3 Zrotation Xrotation Yrotation
    End Site { OFFSET 0 0.2 0 } } }
  JOINT mixamorig:LeftShoulder { OFFSET 0.05 0.15 0 CHANNELS 3 Zrotation Xrotation Yrotation
   JOINT mixamorig:LeftArm { OFFSET 0.1 0 0 CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT mixamorig:LeftForeArm { OFFSET 0.28 0 0 CHANNELS 3 Zrotation Xrotation Yrotation
     JOINT mixamorig:LeftHand { OFFSET 0.25 0 0 CHANNELS 3 Zrotation Xrotation Yrotation
      End Site { OFFSET 0.1 0 0 } } } } }
  JOINT mixamorig:RightShoulder { OFFSET -0.05 0.15 0 CHANNELS 3 Zrotation Xrotation Yrotation
   JOINT mixamorig:RightArm { OFFSET -0.1 0 0 CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT mixamorig:RightForeArm { OFFSET -0.28 0 0 CHANNELS 3 Zrotation Xrotation Yrotation
     JOINT mixamorig:RightHand { OFFSET -0.25 0 0 CHANNELS 3 Zrotation Xrotation Yrotation
      End Site { OFFSET -0.1 0 0 } } } } } }
 JOINT mixamorig:LeftUpLeg { OFFSET 0.1 -0.05 0 CHANNELS 3 Zrotation Xrotation Yrotation
  JOINT mixamorig:LeftLeg { OFFSET 0 -0.42 0 CHANNELS 3 Zrotation Xrotation Yrotation
   JOINT mixamorig:LeftFoot { OFFSET 0 -0.42 0 CHANNELS 3 Zrotation Xrotation Yrotation
    End Site { OFFSET 0 -0.05 0.15 } } } }
 JOINT mixamorig:RightUpLeg { OFFSET -0.1 -0.05 0 CHANNELS 3 Zrotation Xrotation Yrotation
  JOINT mixamorig:RightLeg { OFFSET 0 -0.42 0 CHANNELS 3 Zrotation Xrotation Yrotation
   JOINT mixamorig:RightFoot { OFFSET 0 -0.42 0 CHANNELS 3 Zrotation Xrotation Yrotation
    End Site { OFFSET 0 -0.05 0.15 } } } }
}
MOTION
Frames: 1
Frame Time: 0.0333333
0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
)";

TEST(Bvh, RecognisesMotionBuilderRolesAndMappingFiles) {
  const Bvh bvh = parse(kMotionBuilderBvh);
  const JointRoles roles = recogniseJointRoles(bvh);
  auto name = [&](Joint j) { return bvh.joints[roles.joints[int(j)][0]].name; };
  EXPECT_EQ(name(Joint::LeftShoulder), "mixamorig:LeftArm");
  EXPECT_EQ(name(Joint::LeftElbow), "mixamorig:LeftForeArm");
  EXPECT_EQ(name(Joint::RightWrist), "mixamorig:RightHand");
  EXPECT_EQ(name(Joint::LeftHip), "mixamorig:LeftUpLeg");
  EXPECT_EQ(name(Joint::RightKnee), "mixamorig:RightLeg");
  EXPECT_EQ(name(Joint::LeftAnkle), "mixamorig:LeftFoot");

  // A mapping file overrides recognition; bad lines name file and line.
  const auto dir = test::tempDir();
  std::ofstream(dir / "map.txt") << "# shoulder at the clavicle for this test\n"
                                    "left_shoulder mixamorig:LeftShoulder\n";
  const JointRoles mapped = loadJointRoles(dir / "map.txt", bvh);
  EXPECT_EQ(bvh.joints[mapped.joints[int(Joint::LeftShoulder)][0]].name, "mixamorig:LeftShoulder");
  EXPECT_EQ(bvh.joints[mapped.joints[int(Joint::LeftElbow)][0]].name, "mixamorig:LeftForeArm");
  std::ofstream(dir / "bad.txt") << "\nleft_shoulder NoSuchJoint\n";
  try {
    loadJointRoles(dir / "bad.txt", bvh);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:2: the BVH has no joint 'NoSuchJoint'"),
              std::string::npos)
        << e.what();
  }
  // A skeleton without recognisable names asks for a mapping file.
  std::string odd = kMotionBuilderBvh;
  for (std::size_t p; (p = odd.find("Foot")) != std::string::npos;) odd.replace(p, 4, "Paw");
  try {
    recogniseJointRoles(parse(odd));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left_ankle"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mapping file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hulltrack
