// Joint files: JSON and CSV (format in include/hulltrack/evaluation.hpp).
#include <fmt/core.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hulltrack/dataset.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"

namespace hulltrack {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Positions are stored to the micrometre: far below any error we measure, and it keeps the
// files readable.
double micrometres(double v) { return std::round(v * 1e6) / 1e6; }

json point(const Eigen::Vector3d& p) {
  return {micrometres(p.x()), micrometres(p.y()), micrometres(p.z())};
}

std::string lowerExtension(const fs::path& path) {
  std::string e = path.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

Eigen::Vector3d readPoint(const json& j, const fs::path& path, const std::string& where) {
  if (!j.is_array() || j.size() != 3)
    throw Error(path.string() + ": " + where + ": expected [x, y, z] or null");
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) throw Error(path.string() + ": " + where + ": expected numbers");
    p[i] = j[i].get<double>();
  }
  if (!p.allFinite()) throw Error(path.string() + ": " + where + ": not finite");
  return p;
}

// "right_shoulder, left_shoulder, ..., head", for messages.
std::string jointNameList() {
  std::string s;
  for (auto n : kJointNames) s += (s.empty() ? "" : ", ") + std::string(n);
  return "the joints are " + s;
}

int jointIndex(const std::string& name) {
  for (int r = 0; r < kJointCount; ++r)
    if (kJointNames[r] == name) return r;
  return -1;
}

JointTrack readJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot be opened");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number overflow
    throw Error(path.string() + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("hulltrack_joints"))
    throw Error(path.string() + ": not a hulltrack joint file (no \"hulltrack_joints\")");
  if (j["hulltrack_joints"] != 1) throw Error(path.string() + ": unsupported joint file version");
  if (j.contains("units") && j["units"] != "metres")
    throw Error(path.string() + ": field 'units' must be \"metres\"");
  JointTrack track;
  track.fps_known = j.contains("fps");
  if (j.contains("fps")) {
    if (!j["fps"].is_number() || !(j["fps"].get<double>() > 0))
      throw Error(path.string() + ": field 'fps' must be a positive number");
    track.fps = j["fps"].get<double>();
  }
  if (!j.contains("joints") || !j["joints"].is_array())
    throw Error(path.string() + ": field 'joints' (the list of joint names) missing");
  // Column of each known joint in this file (files may list them in any order).
  std::array<int, kJointCount> column;
  column.fill(-1);
  for (std::size_t k = 0; k < j["joints"].size(); ++k) {
    if (!j["joints"][k].is_string())
      throw Error(path.string() + ": field 'joints': names must be strings");
    const std::string name = j["joints"][k].get<std::string>();
    const int r = jointIndex(name);
    if (r < 0)
      throw Error(
          fmt::format("{}: field 'joints': '{}' is not a joint name ({}; other joints "
                      "go in \"extra_joints\")",
                      path.string(), name, jointNameList()));
    if (column[r] >= 0)
      throw Error(fmt::format("{}: field 'joints': '{}' is listed twice (entries {} and {})",
                              path.string(), name, column[r], k));
    column[r] = static_cast<int>(k);
  }
  {
    std::string missing;
    for (int r = 0; r < kJointCount; ++r)
      if (column[r] < 0) missing += (missing.empty() ? "" : ", ") + std::string(kJointNames[r]);
    if (!missing.empty())
      throw Error(path.string() + ": field 'joints' lacks " + missing +
                  " (a joint file lists every joint; one not tracked in a frame is null there)");
  }
  if (j.contains("extra_joints")) {
    for (const json& n : j["extra_joints"]) {
      if (!n.is_string())
        throw Error(path.string() + ": field 'extra_joints': names must be strings");
      track.extra_joint_names.push_back(n.get<std::string>());
    }
  }
  if (!j.contains("frames") || !j["frames"].is_array())
    throw Error(path.string() + ": field 'frames' missing or not an array");
  for (std::size_t f = 0; f < j["frames"].size(); ++f) {
    const json& fr = j["frames"][f];
    const std::string where = fmt::format("frames[{}]", f);
    if (!fr.is_object() || !fr.contains("index") || !fr["index"].is_number_integer())
      throw Error(path.string() + ": " + where + ": needs an integer \"index\"");
    JointFrame jf;
    jf.index = fr["index"].get<int>();
    if (fr.contains("time") && fr["time"].is_number())
      jf.time = fr["time"].get<double>();
    else
      jf.time = jf.index / track.fps;
    if (fr.contains("phase") && fr["phase"].is_string()) jf.phase = fr["phase"].get<std::string>();
    if (!fr.contains("joints") || !fr["joints"].is_array() ||
        fr["joints"].size() != j["joints"].size())
      throw Error(path.string() + ": " + where + ".joints: needs one entry per joint name (" +
                  std::to_string(j["joints"].size()) + ")");
    for (int r = 0; r < kJointCount; ++r) {
      if (column[r] < 0) continue;
      const json& p = fr["joints"][column[r]];
      if (p.is_null()) continue;
      jf.joints[r] = readPoint(p, path, where + ".joints." + std::string(kJointNames[r]));
    }
    if (fr.contains("extra_joints")) {
      if (!fr["extra_joints"].is_array() ||
          fr["extra_joints"].size() != track.extra_joint_names.size())
        throw Error(path.string() + ": " + where + ".extra_joints: needs one entry per name");
      for (std::size_t k = 0; k < fr["extra_joints"].size(); ++k)
        jf.extra_joints.push_back(readPoint(fr["extra_joints"][k], path, where + ".extra_joints"));
    }
    if (fr.contains("missing_cameras")) {
      if (!fr["missing_cameras"].is_array())
        throw Error(path.string() + ": " + where + ".missing_cameras: must be a list of names");
      for (const json& n : fr["missing_cameras"]) {
        if (!n.is_string())
          throw Error(path.string() + ": " + where + ".missing_cameras: names must be strings");
        jf.missing_cameras.push_back(n.get<std::string>());
      }
    }
    if (!track.frames.empty() && jf.index <= track.frames.back().index)
      throw Error(path.string() + ": " + where + ": frame indices must increase");
    track.frames.push_back(std::move(jf));
  }
  return track;
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const auto b = field.find_first_not_of(" \t\r");
    const auto e = field.find_last_not_of(" \t\r");
    fields.push_back(b == std::string::npos ? "" : field.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

JointTrack readCsv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot be opened");
  std::string line;
  if (!std::getline(in, line)) throw Error(path.string() + ": empty file (expected a header)");
  const std::vector<std::string> header = splitCsv(line);
  std::map<std::string, int> col;
  for (std::size_t i = 0; i < header.size(); ++i)
    if (!col.emplace(header[i], static_cast<int>(i)).second)
      throw Error(fmt::format("{}:1: column '{}' appears twice (columns {} and {})", path.string(),
                              header[i], col[header[i]] + 1, i + 1));
  if (!col.count("frame")) throw Error(path.string() + ":1: header needs a 'frame' column");
  std::array<std::array<int, 3>, kJointCount> joint_col;
  bool any = false;
  for (int r = 0; r < kJointCount; ++r)
    for (int a = 0; a < 3; ++a) {
      const std::string name = std::string(kJointNames[r]) + "_" + "xyz"[a];
      joint_col[r][a] = col.count(name) ? col[name] : -1;
      any |= joint_col[r][a] >= 0;
    }
  if (!any) throw Error(path.string() + ":1: header names no joint column (e.g. right_shoulder_x)");
  // Extra joints: any other "<name>_x" with matching _y, _z, in header order.
  JointTrack track;
  std::vector<std::array<int, 3>> extra_col;
  for (const std::string& h : header) {
    if (h.size() < 3 || h.substr(h.size() - 2) != "_x") continue;
    const std::string base = h.substr(0, h.size() - 2);
    bool known = false;
    for (auto n : kJointNames) known |= base == n;
    if (known || !col.count(base + "_y") || !col.count(base + "_z")) continue;
    track.extra_joint_names.push_back(base);
    extra_col.push_back({col[h], col[base + "_y"], col[base + "_z"]});
  }
  // Every other column is a mistake (a misspelt joint would otherwise be dropped unseen).
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string& h = header[i];
    if (h == "frame" || h == "time" || h == "phase") continue;
    bool used = false;
    for (const auto& c : joint_col) used |= std::find(c.begin(), c.end(), int(i)) != c.end();
    for (const auto& c : extra_col) used |= std::find(c.begin(), c.end(), int(i)) != c.end();
    if (!used)
      throw Error(
          fmt::format("{}:1: column {} '{}' is not frame, time, phase or a joint's "
                      "_x/_y/_z ({}; an extra joint needs all three)",
                      path.string(), i + 1, h, jointNameList()));
  }
  std::string missing;
  for (int r = 0; r < kJointCount; ++r)
    for (int a = 0; a < 3; ++a)
      if (joint_col[r][a] < 0)
        missing += (missing.empty() ? "" : ", ") + std::string(kJointNames[r]) + "_" + "xyz"[a];
  if (!missing.empty())
    throw Error(path.string() + ":1: header lacks " + missing +
                " (a joint file has every joint's _x, _y and _z; one not tracked in a frame is "
                "empty there)");
  int number = 1;
  auto parse = [&](const std::string& text, bool* missing) {
    *missing = text.empty() || text == "nan" || text == "NaN";
    if (*missing) return 0.0;
    double v = 0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
      throw Error(fmt::format("{}:{}: '{}' is not a number", path.string(), number, text));
    return v;
  };
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() != header.size())
      throw Error(fmt::format("{}:{}: {} fields, the header has {}", path.string(), number,
                              f.size(), header.size()));
    JointFrame jf;
    bool missing;
    const double index = parse(f[col["frame"]], &missing);
    if (missing || index != std::floor(index))
      throw Error(fmt::format("{}:{}: 'frame' must be an integer", path.string(), number));
    jf.index = static_cast<int>(index);
    jf.time = col.count("time") ? parse(f[col["time"]], &missing) : jf.index / track.fps;
    if (col.count("phase")) jf.phase = f[col["phase"]];
    for (int r = 0; r < kJointCount; ++r) {
      if (joint_col[r][0] < 0 || joint_col[r][1] < 0 || joint_col[r][2] < 0) continue;
      Eigen::Vector3d p;
      bool gone = false;
      for (int a = 0; a < 3; ++a) {
        p[a] = parse(f[joint_col[r][a]], &missing);
        gone |= missing;
      }
      if (!gone) jf.joints[r] = p;
    }
    for (const auto& c : extra_col) {
      Eigen::Vector3d p;
      for (int a = 0; a < 3; ++a) p[a] = parse(f[c[a]], &missing);
      jf.extra_joints.push_back(p);
    }
    if (!track.frames.empty() && jf.index <= track.frames.back().index)
      throw Error(fmt::format("{}:{}: frame indices must increase", path.string(), number));
    track.frames.push_back(std::move(jf));
  }
  // The frame rate from the time column when it has two frames.
  track.fps_known = false;
  if (track.frames.size() >= 2 && col.count("time")) {
    track.fps_known = true;
    const JointFrame& a = track.frames.front();
    const JointFrame& b = track.frames.back();
    if (b.time > a.time) track.fps = (b.index - a.index) / (b.time - a.time);
  }
  return track;
}

}  // namespace

JointTrack readJointFile(const fs::path& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".json") return readJson(path);
  if (ext == ".csv") return readCsv(path);
  throw Error(path.string() + ": a joint file must end in .json or .csv");
}

void writeJointFile(const JointTrack& track, const fs::path& path) {
  const std::string ext = lowerExtension(path);
  if (ext != ".json" && ext != ".csv")
    throw Error(path.string() + ": a joint file must end in .json or .csv");
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  std::ofstream out(path);
  if (!out) throw Error(path.string() + ": cannot be written");
  if (ext == ".json") {
    json j;
    j["hulltrack_joints"] = 1;
    j["units"] = "metres";
    j["frame"] = "world";
    j["fps"] = track.fps;
    j["joints"] = json::array();
    for (auto n : kJointNames) j["joints"].push_back(std::string(n));
    if (!track.extra_joint_names.empty()) j["extra_joints"] = track.extra_joint_names;
    j["frames"] = json::array();
    for (const JointFrame& f : track.frames) {
      json fr;
      fr["index"] = f.index;
      fr["time"] = std::round(f.time * 1e6) / 1e6;
      if (!f.phase.empty()) fr["phase"] = f.phase;
      fr["joints"] = json::array();
      for (const auto& p : f.joints) fr["joints"].push_back(p ? point(*p) : json(nullptr));
      if (!f.extra_joints.empty()) {
        fr["extra_joints"] = json::array();
        for (const auto& p : f.extra_joints) fr["extra_joints"].push_back(point(p));
      }
      if (!f.missing_cameras.empty()) fr["missing_cameras"] = f.missing_cameras;
      j["frames"].push_back(std::move(fr));
    }
    out << j.dump(1) << "\n";
  } else {
    std::string header = "frame,time,phase";
    for (auto n : kJointNames) header += fmt::format(",{0}_x,{0}_y,{0}_z", n);
    for (const std::string& n : track.extra_joint_names)
      header += fmt::format(",{0}_x,{0}_y,{0}_z", n);
    out << header << "\n";
    for (const JointFrame& f : track.frames) {
      std::string line = fmt::format("{},{:.6f},{}", f.index, f.time, f.phase);
      for (const auto& p : f.joints)
        line += p ? fmt::format(",{:.6f},{:.6f},{:.6f}", p->x(), p->y(), p->z()) : ",,,";
      for (const auto& p : f.extra_joints)
        line += fmt::format(",{:.6f},{:.6f},{:.6f}", p.x(), p.y(), p.z());
      out << line << "\n";
    }
  }
  if (!out) throw Error(path.string() + ": write failed");
}

JointTrack readTruth(const fs::path& path) {
  fs::path manifest;
  if (fs::is_directory(path)) {
    manifest = path / "manifest.json";
  } else if (lowerExtension(path) == ".json") {
    std::ifstream in(path);
    if (!in) throw Error(path.string() + ": cannot be opened");
    try {
      const json j = json::parse(in);
      if (j.is_object() && j.contains("hulltrack_dataset")) manifest = path;
    } catch (const json::exception& e) {  // parse_error, or out_of_range for a number overflow
      throw Error(path.string() + ": not valid JSON: " + e.what());
    }
  }
  if (manifest.empty()) return readJointFile(path);
  if (!fs::exists(manifest)) throw Error(path.string() + ": no manifest.json in this directory");
  const Dataset d = loadDataset(manifest);
  if (!d.truth) throw Error(manifest.string() + ": the dataset has no \"truth\"");
  return readJointFile(*d.truth);
}

}  // namespace hulltrack
