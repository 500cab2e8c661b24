// BVH reading, writing and forward kinematics (see include/hulltrack/bvh.hpp).
#include "hulltrack/bvh.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

constexpr double kDegrees = M_PI / 180.0;
// Hip joint centre to ankle of an adult of about 1.75 m, for the unit guess.
constexpr double kHumanLegLength = 0.84;

std::string lowerCase(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Keywords compare without case, as Blender's importer reads them ("End site", "Hierarchy").
bool isKeyword(const std::string& word, const char* keyword) {
  return lowerCase(word) == lowerCase(keyword);
}

struct Token {
  std::string text;
  int line;
};

// The HIERARCHY part as tokens with their line numbers; the MOTION part as raw lines.
class BvhLexer {
 public:
  BvhLexer(std::istream& in, std::string source) : source_(std::move(source)) {
    std::string line;
    int number = 0;
    bool in_motion = false;
    while (std::getline(in, line)) {
      ++number;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (in_motion) {
        motion_lines_.push_back({line, number});
        continue;
      }
      std::istringstream words(line);
      std::string word;
      for (bool first = true; words >> word; first = false) {
        tokens_.push_back({word, number});
        if (first && isKeyword(word, "MOTION")) {
          in_motion = true;
          break;
        }
      }
    }
    last_line_ = number;
  }

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw Error(fmt::format("{}:{}: {}", source_, line, what));
  }
  bool done() const { return next_ >= tokens_.size(); }
  const Token& peek() const {
    if (done()) fail(last_line_, "unexpected end of file in HIERARCHY (missing '}' or MOTION?)");
    return tokens_[next_];
  }
  Token take() {
    Token t = peek();
    ++next_;
    return t;
  }
  Token expect(const std::string& word) {
    Token t = take();
    if (!isKeyword(t.text, word.c_str()))
      fail(t.line, "expected '" + word + "', found '" + t.text + "'");
    return t;
  }
  // A joint's name: the words after ROOT/JOINT on its line up to a '{', joined by '_' as
  // Blender's importer joins them ("Left Hip" -> "Left_Hip").
  std::string name(const Token& keyword) {
    std::string joined;
    while (!done() && peek().line == keyword.line && peek().text != "{") {
      if (!joined.empty()) joined += '_';
      joined += take().text;
    }
    if (joined.empty()) fail(keyword.line, keyword.text + " without a name");
    return joined;
  }
  // `where` (e.g. "Hips Xposition: ") prefixes the message of a bad number.
  double number(const Token& t, const std::string& where = "") const {
    double v = 0;
    const char* begin = t.text.data();
    const char* end = begin + t.text.size();
    if (begin != end && *begin == '+') ++begin;
    const auto [ptr, ec] = std::from_chars(begin, end, v);
    if (ec != std::errc() || ptr != end)
      fail(t.line, where + "expected a number, found '" + t.text + "'");
    if (!std::isfinite(v)) fail(t.line, where + "expected a finite number, found '" + t.text + "'");
    return v;
  }
  const std::vector<Token>& motionLines() const { return motion_lines_; }
  int lastLine() const { return last_line_; }

 private:
  std::string source_;
  std::vector<Token> tokens_;
  std::vector<Token> motion_lines_;  // whole lines after MOTION
  std::size_t next_ = 0;
  int last_line_ = 0;
};

BvhChannel parseChannel(const BvhLexer& lex, const Token& t) {
  static const std::array<const char*, 6> names = {"Xposition", "Yposition", "Zposition",
                                                   "Xrotation", "Yrotation", "Zrotation"};
  for (int i = 0; i < 6; ++i)
    if (isKeyword(t.text, names[i])) return static_cast<BvhChannel>(i);
  lex.fail(t.line, "unknown channel '" + t.text + "' (expected X/Y/Z position or rotation)");
}

const char* channelName(BvhChannel c) {
  static const std::array<const char*, 6> names = {"Xposition", "Yposition", "Zposition",
                                                   "Xrotation", "Yrotation", "Zrotation"};
  return names[static_cast<int>(c)];
}

bool isRotation(BvhChannel c) { return static_cast<int>(c) >= 3; }
int axisOf(BvhChannel c) { return static_cast<int>(c) % 3; }

// "column 7 (Arm Zrotation)" for a 0-based motion column.
std::string columnName(const Bvh& bvh, int column) {
  for (const BvhJoint& j : bvh.joints)
    if (column >= j.first_channel && column < j.first_channel + int(j.channels.size()))
      return fmt::format("column {} ({} {})", column + 1, j.name,
                         channelName(j.channels[column - j.first_channel]));
  return fmt::format("column {}", column + 1);
}

// Joint names already taken, with the line each was declared on.
using NameLines = std::map<std::string, int>;

void claimName(const BvhLexer& lex, NameLines& names, const std::string& name, int line) {
  const auto [it, fresh] = names.emplace(name, line);
  if (!fresh)
    lex.fail(line, fmt::format("joint name '{}' is used twice (first on line {}); every joint "
                               "needs its own name",
                               name, it->second));
}

// Parses "{ OFFSET ... [CHANNELS ...] (JOINT ... | End Site ...)* }" after a joint's name.
void parseJointBody(BvhLexer& lex, Bvh& bvh, NameLines& names, int index, int depth) {
  if (depth > 256) lex.fail(lex.peek().line, "hierarchy nested deeper than 256 joints");
  lex.expect("{");
  lex.expect("OFFSET");
  for (int i = 0; i < 3; ++i) bvh.joints[index].offset[i] = lex.number(lex.take());
  if (isKeyword(lex.peek().text, "CHANNELS")) {
    const Token keyword = lex.take();
    const Token count_token = lex.take();
    const double count = lex.number(count_token);
    if (bvh.joints[index].end_site) lex.fail(keyword.line, "an End Site has no CHANNELS");
    if (count != 3 && count != 6)
      lex.fail(count_token.line, "CHANNELS count must be 3 or 6, found " + count_token.text);
    for (int i = 0; i < static_cast<int>(count); ++i) {
      const Token name = lex.take();
      if (name.line != count_token.line)
        lex.fail(count_token.line,
                 fmt::format("CHANNELS {} lists only {} channel names", count_token.text, i));
      bvh.joints[index].channels.push_back(parseChannel(lex, name));
    }
    if (!lex.done() && lex.peek().line == count_token.line && lex.peek().text != "}")
      lex.fail(count_token.line, "CHANNELS " + count_token.text + " lists more channel names");
    int rotations = 0;
    for (BvhChannel c : bvh.joints[index].channels) rotations += isRotation(c);
    if (rotations != 3)
      lex.fail(count_token.line, "CHANNELS must include each of X/Y/Z rotation exactly once");
    unsigned seen = 0;
    for (BvhChannel c : bvh.joints[index].channels) {
      if (seen & (1u << static_cast<int>(c)))
        lex.fail(count_token.line, std::string("channel ") + channelName(c) + " listed twice");
      seen |= 1u << static_cast<int>(c);
    }
    bvh.joints[index].first_channel = bvh.channel_count;
    bvh.channel_count += static_cast<int>(count);
  } else if (!bvh.joints[index].end_site && depth == 0) {
    lex.fail(lex.peek().line, "the ROOT needs CHANNELS");
  }
  while (true) {
    const Token t = lex.take();
    if (t.text == "}") return;
    const bool joint = isKeyword(t.text, "JOINT");
    if (joint || isKeyword(t.text, "End")) {
      if (bvh.joints[index].end_site) lex.fail(t.line, "an End Site cannot have children");
      BvhJoint child;
      child.parent = index;
      if (joint) {
        child.name = lex.name(t);
        claimName(lex, names, child.name, t.line);
      } else {
        lex.expect("Site");
        // Some exporters name their End Sites ("End Site LeftToe"); the name is not kept.
        while (!lex.done() && lex.peek().line == t.line && lex.peek().text != "{") lex.take();
        // "<parent>_End", made unique should a joint of that name exist.
        child.name = bvh.joints[index].name + "_End";
        for (int k = 2; names.count(child.name); ++k)
          child.name = fmt::format("{}_End{}", bvh.joints[index].name, k);
        names.emplace(child.name, t.line);
        child.end_site = true;
      }
      bvh.joints.push_back(child);
      parseJointBody(lex, bvh, names, static_cast<int>(bvh.joints.size()) - 1, depth + 1);
    } else if (isKeyword(t.text, "ROOT") || isKeyword(t.text, "MOTION")) {
      lex.fail(t.line, "'" + t.text + "' inside joint '" + bvh.joints[index].name +
                           "': a '}' is missing above");
    } else {
      lex.fail(t.line, "expected JOINT, End Site or '}', found '" + t.text + "'");
    }
  }
}

// Rotation of a joint from its channel values (degrees), in its listed channel order.
Eigen::Quaterniond channelRotation(const BvhJoint& joint, const double* values) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (std::size_t i = 0; i < joint.channels.size(); ++i) {
    if (!isRotation(joint.channels[i])) continue;
    q = q *
        Eigen::AngleAxisd(values[i] * kDegrees, Eigen::Vector3d::Unit(axisOf(joint.channels[i])));
  }
  return q;
}

// The translation from the joint's OFFSET: position channels are the joint's position in
// its parent and replace the OFFSET, as Blender's importer reads them.
Eigen::Vector3d channelTranslation(const BvhJoint& joint, const double* values) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < joint.channels.size(); ++i)
    if (!isRotation(joint.channels[i])) {
      const int a = axisOf(joint.channels[i]);
      p[a] = values[i] - joint.offset[a];
    }
  return p;
}

std::string formatNumber(double v) {
  if (v == 0) return "0";  // also folds -0
  return fmt::format("{}", v);
}

void writeJoint(const Bvh& bvh, int index, int depth, std::ostream& out) {
  const BvhJoint& j = bvh.joints[index];
  const std::string indent(depth, '\t');
  if (j.end_site) {
    out << indent << "End Site\n";
  } else {
    out << indent << (j.parent < 0 ? "ROOT " : "JOINT ") << j.name << "\n";
  }
  out << indent << "{\n";
  out << indent << "\tOFFSET " << formatNumber(j.offset.x()) << " " << formatNumber(j.offset.y())
      << " " << formatNumber(j.offset.z()) << "\n";
  if (!j.end_site) {
    out << indent << "\tCHANNELS " << j.channels.size();
    for (BvhChannel c : j.channels) out << " " << channelName(c);
    out << "\n";
  }
  for (std::size_t c = index + 1; c < bvh.joints.size(); ++c)
    if (bvh.joints[c].parent == index) writeJoint(bvh, static_cast<int>(c), depth + 1, out);
  out << indent << "}\n";
}

// A Z-up file in Y-up axes: (x, y, z)_yup = (x, z, -y)_zup, a -90 degree turn about x.
// Offsets turn; each channel is relabelled onto its turned axis, negated where that axis
// points the other way (a turn about +y_zup is one about -z_yup), in the listed order, so
// the composed rotations are exactly the turned ones.
void zUpToYUp(Bvh& bvh) {
  // Per file axis: the Y-up axis it becomes and the sign.
  const std::array<int, 3> axis = {0, 2, 1};
  const std::array<double, 3> sign = {1, -1, 1};
  for (BvhJoint& j : bvh.joints) {
    j.offset = Eigen::Vector3d(j.offset.x(), j.offset.z(), -j.offset.y());
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      const int from = axisOf(j.channels[c]);
      const int base = isRotation(j.channels[c]) ? 3 : 0;
      j.channels[c] = static_cast<BvhChannel>(base + axis[from]);
      bvh.motion.col(j.first_channel + c) *= sign[from];
    }
  }
}

// Normalises a joint name for recognition: drops a "namespace:" prefix ("mixamorig:") and
// a 3ds Max biped's "Bip01" ("Bip01_L_Thigh"), lower-cases, and drops the separators
// ' ', '_', '.' and '-' ("thigh_l" -> "thighl", "upperarm01.L" -> "upperarm01l").
std::string canonicalName(const std::string& name) {
  const auto colon = name.find_last_of(':');
  std::string n;
  for (char c : name.substr(colon == std::string::npos ? 0 : colon + 1))
    if (c != ' ' && c != '_' && c != '.' && c != '-')
      n += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* biped : {"bip001", "bip01"})
    if (n.rfind(biped, 0) == 0 && n.size() > std::string(biped).size()) {
      n = n.substr(std::string(biped).size());
      break;
    }
  return n;
}

// The first joint (not an End Site) whose canonical name is `wanted`, or -1.
int findCanonical(const Bvh& bvh, const std::string& wanted) {
  for (std::size_t i = 0; i < bvh.joints.size(); ++i)
    if (!bvh.joints[i].end_site && canonicalName(bvh.joints[i].name) == wanted)
      return static_cast<int>(i);
  return -1;
}

// A limb joint of one side under any of the side spellings: "left"/"l" before or after
// the base name ("LeftArm", "lShldr", "thigh_l", "upperarm01.L", "Bip01 L Thigh"), and
// Second Life's "m" + base + side ("mShoulderLeft").
int findSided(const Bvh& bvh, bool left, const std::string& base) {
  for (const char* side :
       left ? std::array<const char*, 2>{"left", "l"} : std::array<const char*, 2>{"right", "r"})
    for (const std::string& name : {side + base, base + side, "m" + base + side})
      if (const int i = findCanonical(bvh, name); i >= 0) return i;
  return -1;
}

// A naming convention of the limbs: per limb role (shoulder, elbow, wrist, hip, knee,
// ankle) the base names that play it, in order of preference.
struct LimbNaming {
  std::array<std::vector<const char*>, 6> bases;
};
// In CMU and DAZ-friendly files "shoulder" is the shoulder joint; in MotionBuilder's,
// Mixamo's and HumanIK's it is the clavicle and the shoulder is "Arm". In the Second
// Life / Poser / DAZ files the shoulder is "Shldr" (their "Collar" is the clavicle), in
// Unreal's, MakeHuman's and 3ds Max's "UpperArm". "Hand" is the wrist where no joint is
// called wrist (CMU's "lhand" below its "LeftWrist" is a hand bone).
const std::array<LimbNaming, 4> kLimbNamings = {{
    // CMU, DAZ-friendly, "rshoulder, relbow, rhip, rknee"
    {{{{"shoulder"}, {"elbow"}, {"wrist", "hand"}, {"hip"}, {"knee"}, {"ankle", "foot"}}}},
    // MotionBuilder, Mixamo, HumanIK
    {{{{"arm"}, {"forearm"}, {"hand"}, {"upleg"}, {"leg"}, {"foot"}}}},
    // Second Life, Poser, DAZ (Genesis: "ShldrBend", "ForearmBend", "ThighBend")
    {{{{"shldr", "shldrbend"},
       {"forearm", "forearmbend"},
       {"hand"},
       {"thigh", "thighbend"},
       {"shin"},
       {"foot"}}}},
    // Unreal, MakeHuman, 3ds Max biped
    {{{{"upperarm", "upperarm01"},
       {"lowerarm", "forearm", "lowerarm01"},
       {"hand", "wrist"},
       {"thigh", "upperleg", "upperleg01"},
       {"calf", "lowerleg", "shin", "lowerleg01"},
       {"foot"}}}},
}};

// The limb roles in LimbNaming order for one side.
std::array<Joint, 6> limbRoles(bool left) {
  if (left)
    return {Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist,
            Joint::LeftHip,      Joint::LeftKnee,  Joint::LeftAnkle};
  return {Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist,
          Joint::RightHip,      Joint::RightKnee,  Joint::RightAnkle};
}

// Role recognition by name; roles already set (from a mapping file) are kept, unmatched
// roles stay -1. The limbs take the naming convention that finds the most of them, so that
// one convention's name never stands in for another's joint.
void recogniseByName(const Bvh& bvh, JointRoles& roles) {
  std::array<std::array<int, 12>, kLimbNamings.size()> found;
  int best = 0, best_count = -1;
  for (std::size_t n = 0; n < kLimbNamings.size(); ++n) {
    int count = 0;
    for (int side = 0; side < 2; ++side)
      for (int k = 0; k < 6; ++k) {
        int& i = found[n][side * 6 + k];
        i = -1;
        for (const char* base : kLimbNamings[n].bases[k])
          if ((i = findSided(bvh, side == 0, base)) >= 0) break;
        count += i >= 0;
      }
    if (count > best_count) best_count = count, best = static_cast<int>(n);
  }
  for (int side = 0; side < 2; ++side) {
    const std::array<Joint, 6> role = limbRoles(side == 0);
    for (int k = 0; k < 6; ++k) {
      auto& slot = roles.joints[static_cast<int>(role[k])];
      const int i = found[best][side * 6 + k];
      if (slot[0] < 0 && i >= 0) slot = {i, i};
    }
  }
  auto first = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      if (const int i = findCanonical(bvh, n); i >= 0) return i;
    return -1;
  };
  // Pelvis: the hips joint, else the root (a skeleton may hang its hips from a root on
  // the floor).
  auto& pelvis = roles.joints[static_cast<int>(Joint::Pelvis)];
  if (pelvis[0] < 0 && !bvh.joints.empty()) {
    const int hips = first({"hips", "hip", "pelvis", "mpelvis"});
    pelvis = hips >= 0 ? std::array<int, 2>{hips, hips} : std::array<int, 2>{0, 0};
  }
  auto& head = roles.joints[static_cast<int>(Joint::Head)];
  if (head[0] < 0) {
    const int h = first({"head", "mhead"});
    if (h >= 0) head = {h, farthestDescendant(bvh, forwardKinematics(bvh, restPose(bvh)), h)};
  }
  // Neck: the joint of that name; a skeleton without one (Spine -> Head) takes the middle
  // of the shoulder joints, where the neck meets the shoulder line.
  auto& neck = roles.joints[static_cast<int>(Joint::Neck)];
  if (neck[0] < 0) {
    const int n = first({"neck", "mneck", "neck01", "neck1", "necklower", "lowerneck"});
    const auto& l = roles.joints[static_cast<int>(Joint::LeftShoulder)];
    const auto& r = roles.joints[static_cast<int>(Joint::RightShoulder)];
    if (n >= 0)
      neck = {n, n};
    else if (l[0] >= 0 && r[0] >= 0)
      neck = {l[0], r[0]};
  }
}

void requireAllRoles(const JointRoles& roles, const std::string& what) {
  std::string missing;
  for (int r = 0; r < kJointCount; ++r)
    if (roles.joints[r][0] < 0)
      missing += (missing.empty() ? "" : ", ") + std::string(kJointNames[r]);
  if (!missing.empty())
    throw Error(what + ": no joint found for the roles " + missing +
                " (give a joint mapping file: one \"<role> <bvh joint>\" per line)");
}

}  // namespace

int farthestDescendant(const Bvh& bvh, const std::vector<Eigen::Vector3d>& rest, int joint) {
  int best = joint;
  double best_distance = 0;
  for (std::size_t i = joint + 1; i < bvh.joints.size(); ++i) {
    int a = static_cast<int>(i);
    while (a > joint) a = bvh.joints[a].parent;
    if (a != joint) continue;
    const double d = (rest[i] - rest[joint]).norm();
    if (d > best_distance) best_distance = d, best = static_cast<int>(i);
  }
  return best;
}

int Bvh::indexOf(const std::string& name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

Bvh parseBvh(std::istream& in, const std::string& source, double scale, BvhUp up) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw Error(fmt::format("{}: the BVH scale must be a positive number, got {}", source, scale));
  BvhLexer lex(in, source);
  Bvh bvh;
  if (lex.done()) lex.fail(lex.lastLine(), "empty file (expected HIERARCHY)");
  lex.expect("HIERARCHY");
  const Token root_keyword = lex.expect("ROOT");
  BvhJoint root;
  root.name = lex.name(root_keyword);
  NameLines names;
  claimName(lex, names, root.name, root_keyword.line);
  bvh.joints.push_back(root);
  parseJointBody(lex, bvh, names, 0, 0);
  if (lex.done()) lex.fail(lex.lastLine(), "missing MOTION section");
  const Token motion = lex.take();
  if (isKeyword(motion.text, "ROOT")) lex.fail(motion.line, "only one ROOT is supported");
  if (!isKeyword(motion.text, "MOTION"))
    lex.fail(motion.line, "expected MOTION, found '" + motion.text + "'");

  // MOTION: "Frames: N", "Frame Time: T", then N rows of channel_count numbers.
  const std::vector<Token>& lines = lex.motionLines();
  std::size_t next = 0;
  auto nextLine = [&](const char* what) -> const Token& {
    while (next < lines.size() && lines[next].text.find_first_not_of(" \t") == std::string::npos)
      ++next;
    if (next >= lines.size()) lex.fail(lex.lastLine(), std::string("missing ") + what);
    return lines[next++];
  };
  auto headerValue = [&](const Token& line, const std::string& label) {
    const auto colon = line.text.find(':');
    std::istringstream words(line.text.substr(0, colon == std::string::npos ? 0 : colon));
    std::string word, joined;
    while (words >> word) joined += (joined.empty() ? "" : " ") + word;
    if (colon == std::string::npos || joined != label)
      lex.fail(line.line, "expected '" + label + ":', found '" + line.text + "'");
    std::istringstream rest(line.text.substr(colon + 1));
    std::string value, extra;
    if (!(rest >> value) || (rest >> extra))
      lex.fail(line.line, "expected one number after '" + label + ":'");
    return lex.number({value, line.line});
  };
  const Token& frames_line = nextLine("'Frames:'");
  const double frames = headerValue(frames_line, "Frames");
  if (frames < 0 || frames != std::floor(frames) || frames > 1e8)
    lex.fail(frames_line.line, "Frames must be a non-negative integer");
  const Token& time_line = nextLine("'Frame Time:'");
  bvh.frame_time = headerValue(time_line, "Frame Time");
  if (!(bvh.frame_time > 0)) lex.fail(time_line.line, "Frame Time must be positive");

  const int frame_count = static_cast<int>(frames);
  // Sized by the rows the file holds, never by its claim alone: a 'Frames: 100000000' over
  // a few rows fails at the first missing row below without allocating for the rest.
  const auto rows_left = std::count_if(lines.begin() + std::ptrdiff_t(next), lines.end(),
                                       [](const Token& t) {
                                         return t.text.find_first_not_of(" \t") != std::string::npos;
                                       });
  bvh.motion.resize(std::min<Eigen::Index>(frame_count, rows_left), bvh.channel_count);
  for (int f = 0; f < frame_count; ++f) {
    const Token& row =
        nextLine(fmt::format("motion row {} of {} (file ends early)", f + 1, frame_count).c_str());
    std::istringstream words(row.text);
    std::string word;
    int column = 0;
    while (words >> word) {
      if (column >= bvh.channel_count)
        lex.fail(row.line, fmt::format("motion row has more than the {} values the HIERARCHY "
                                       "declares",
                                       bvh.channel_count));
      bvh.motion(f, column) = lex.number({word, row.line}, columnName(bvh, column) + ": ");
      ++column;
    }
    if (column != bvh.channel_count) {
      const bool last = f + 1 == frame_count || &row == &lines.back();
      lex.fail(row.line,
               fmt::format("motion row has {} values, the HIERARCHY declares {}{}", column,
                           bvh.channel_count,
                           last && column < bvh.channel_count ? " (is the file cut short?)" : ""));
    }
  }
  while (next < lines.size()) {
    if (lines[next].text.find_first_not_of(" \t") != std::string::npos)
      lex.fail(lines[next].line, fmt::format("more motion rows than 'Frames: {}'", frame_count));
    ++next;
  }

  if (up == BvhUp::Z) zUpToYUp(bvh);
  scaleBvh(bvh, scale);
  return bvh;
}

Bvh readBvh(const std::filesystem::path& path, double scale, BvhUp up) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot be opened");
  return parseBvh(in, path.string(), scale, up);
}

void scaleBvh(Bvh& bvh, double factor) {
  if (!(factor > 0) || !std::isfinite(factor))
    throw Error(fmt::format("the BVH scale must be a positive number, got {}", factor));
  for (BvhJoint& j : bvh.joints) {
    j.offset *= factor;
    for (std::size_t c = 0; c < j.channels.size(); ++c)
      if (!isRotation(j.channels[c])) bvh.motion.col(j.first_channel + c) *= factor;
  }
}

BvhUnitGuess guessBvhUnits(const Bvh& bvh, const JointRoles& roles) {
  const std::vector<Eigen::Vector3d> rest = forwardKinematics(bvh, restPose(bvh));
  auto at = [&](Joint j) { return rest.at(roles.joints[static_cast<int>(j)][0]); };
  const double leg = 0.5 * ((at(Joint::LeftHip) - at(Joint::LeftKnee)).norm() +
                            (at(Joint::LeftKnee) - at(Joint::LeftAnkle)).norm() +
                            (at(Joint::RightHip) - at(Joint::RightKnee)).norm() +
                            (at(Joint::RightKnee) - at(Joint::RightAnkle)).norm());
  if (!(leg > 0))
    throw Error("BVH skeleton: its legs have no length (hip, knee and ankle coincide)");
  // The units BVH files come in; the one that makes the legs closest to a human's (in
  // ratio) wins. Neighbours differ by a factor of 2.2 or more, a human's legs by less.
  struct Unit {
    double metres;
    const char* name;
  };
  static const std::array<Unit, 5> units = {{{1.0, "metres"},
                                             {0.0254 / 0.45, "CMU units (0.45 inch)"},
                                             {0.0254, "inches"},
                                             {0.01, "centimetres"},
                                             {0.001, "millimetres"}}};
  BvhUnitGuess best{units[0].metres, units[0].name, leg};
  double best_error = std::numeric_limits<double>::infinity();
  for (const Unit& u : units) {
    const double error = std::abs(std::log(leg * u.metres / kHumanLegLength));
    if (error < best_error) best_error = error, best.metres_per_unit = u.metres, best.name = u.name;
  }
  return best;
}

void writeBvh(const Bvh& bvh, std::ostream& out) {
  if (bvh.joints.empty()) throw Error("writeBvh: the skeleton has no joints");
  if (bvh.motion.cols() != bvh.channel_count)
    throw Error(fmt::format("writeBvh: motion has {} columns, the skeleton {} channels",
                            bvh.motion.cols(), bvh.channel_count));
  out << "HIERARCHY\n";
  writeJoint(bvh, 0, 0, out);
  out << "MOTION\nFrames: " << bvh.frameCount() << "\nFrame Time: " << formatNumber(bvh.frame_time)
      << "\n";
  std::string row;
  for (int f = 0; f < bvh.frameCount(); ++f) {
    row.clear();
    for (int c = 0; c < bvh.channel_count; ++c) {
      if (c) row += ' ';
      row += formatNumber(bvh.motion(f, c));
    }
    out << row << "\n";
  }
}

void writeBvh(const Bvh& bvh, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw Error(path.string() + ": cannot be written");
  writeBvh(bvh, out);
  if (!out) throw Error(path.string() + ": write failed");
}

BvhPose restPose(const Bvh& bvh) {
  BvhPose p;
  p.rotations.assign(bvh.joints.size(), Eigen::Quaterniond::Identity());
  p.translations.assign(bvh.joints.size(), Eigen::Vector3d::Zero());
  return p;
}

BvhPose framePose(const Bvh& bvh, int frame) {
  if (frame < 0 || frame >= bvh.frameCount())
    throw Error(fmt::format("BVH frame {} out of range [0, {})", frame, bvh.frameCount()));
  BvhPose p = restPose(bvh);
  for (std::size_t i = 0; i < bvh.joints.size(); ++i) {
    const BvhJoint& j = bvh.joints[i];
    if (j.channels.empty()) continue;
    const Eigen::VectorXd row = bvh.motion.row(frame).segment(j.first_channel, j.channels.size());
    p.rotations[i] = channelRotation(j, row.data());
    p.translations[i] = channelTranslation(j, row.data());
  }
  return p;
}

BvhPose framePose(const Bvh& bvh, double frame) {
  if (bvh.frameCount() == 0) throw Error("BVH has no motion frames");
  const double f = std::clamp(frame, 0.0, static_cast<double>(bvh.frameCount() - 1));
  const int below = static_cast<int>(std::floor(f));
  const double w = f - below;
  if (w < 1e-12 || below + 1 >= bvh.frameCount()) return framePose(bvh, below);
  return blendPoses(framePose(bvh, below), framePose(bvh, below + 1), w);
}

BvhPose blendPoses(const BvhPose& a, const BvhPose& b, double w) {
  if (a.rotations.size() != b.rotations.size())
    throw Error("blendPoses: poses of different skeletons");
  BvhPose p = a;
  for (std::size_t i = 0; i < a.rotations.size(); ++i) {
    p.rotations[i] = a.rotations[i].slerp(w, b.rotations[i]).normalized();
    p.translations[i] = (1 - w) * a.translations[i] + w * b.translations[i];
  }
  return p;
}

Eigen::VectorXd poseToChannels(const Bvh& bvh, const BvhPose& pose) {
  Eigen::VectorXd row = Eigen::VectorXd::Zero(bvh.channel_count);
  for (std::size_t i = 0; i < bvh.joints.size(); ++i) {
    const BvhJoint& j = bvh.joints[i];
    std::array<int, 3> order{};
    int k = 0;
    for (BvhChannel c : j.channels)
      if (isRotation(c)) order[k++] = axisOf(c);
    if (k != 3) continue;
    // Euler angles in the listed (intrinsic) order.
    const Eigen::Vector3d angles =
        pose.rotations[i].toRotationMatrix().eulerAngles(order[0], order[1], order[2]);
    k = 0;
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      if (isRotation(j.channels[c])) {
        row[j.first_channel + c] = angles[k++] / kDegrees;
      } else {
        const int a = axisOf(j.channels[c]);
        row[j.first_channel + c] = j.offset[a] + pose.translations[i][a];
      }
    }
  }
  return row;
}

std::vector<Eigen::Vector3d> forwardKinematics(const Bvh& bvh, const BvhPose& pose,
                                               std::vector<Eigen::Quaterniond>* global) {
  const std::size_t n = bvh.joints.size();
  if (pose.rotations.size() != n || pose.translations.size() != n)
    throw Error("forwardKinematics: pose does not match the skeleton");
  std::vector<Eigen::Vector3d> position(n);
  std::vector<Eigen::Quaterniond> rotation(n);
  for (std::size_t i = 0; i < n; ++i) {
    const BvhJoint& j = bvh.joints[i];
    const Eigen::Vector3d local = j.offset + pose.translations[i];
    if (j.parent < 0) {
      position[i] = local;
      rotation[i] = pose.rotations[i];
    } else {
      position[i] = position[j.parent] + rotation[j.parent] * local;
      rotation[i] = rotation[j.parent] * pose.rotations[i];
    }
  }
  if (global) *global = std::move(rotation);
  return position;
}

Eigen::Matrix3d bvhToWorld() {
  Eigen::Matrix3d m;
  m << 1, 0, 0,  //
      0, 0, -1,  //
      0, 1, 0;
  return m;
}

std::array<Eigen::Vector3d, kJointCount> JointRoles::positions(
    const std::vector<Eigen::Vector3d>& joint_positions) const {
  std::array<Eigen::Vector3d, kJointCount> p;
  for (int r = 0; r < kJointCount; ++r)
    p[r] = 0.5 * (joint_positions.at(joints[r][0]) + joint_positions.at(joints[r][1]));
  return p;
}

JointRoles recogniseJointRoles(const Bvh& bvh) {
  JointRoles roles;
  for (auto& r : roles.joints) r = {-1, -1};
  recogniseByName(bvh, roles);
  requireAllRoles(roles,
                  "BVH skeleton (root '" + (bvh.joints.empty() ? "" : bvh.joints[0].name) + "')");
  return roles;
}

JointRoles loadJointRoles(const std::filesystem::path& mapping, const Bvh& bvh) {
  std::ifstream in(mapping);
  if (!in) throw Error(mapping.string() + ": cannot be opened");
  JointRoles roles;
  for (auto& r : roles.joints) r = {-1, -1};
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string role, first, second, extra;
    if (!(words >> role)) continue;
    auto fail = [&](const std::string& why) {
      throw Error(fmt::format("{}:{}: {}", mapping.string(), number, why));
    };
    if (!(words >> first)) fail("expected \"<role> <bvh joint> [second joint]\"");
    words >> second;
    if (words >> extra) fail("too many names (at most two joints per role)");
    int r = -1;
    for (int k = 0; k < kJointCount; ++k)
      if (kJointNames[k] == role) r = k;
    if (r < 0) fail("unknown role '" + role + "' (roles are the names of joints.hpp)");
    const int a = bvh.indexOf(first);
    if (a < 0) fail("the BVH has no joint '" + first + "'");
    const int b = second.empty() ? a : bvh.indexOf(second);
    if (b < 0) fail("the BVH has no joint '" + second + "'");
    roles.joints[r] = {a, b};
  }
  recogniseByName(bvh, roles);
  requireAllRoles(roles, mapping.string());
  return roles;
}

}  // namespace hulltrack
