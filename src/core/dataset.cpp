#include "hulltrack/dataset.hpp"

#include <fstream>
#include <nlohmann/json.hpp>

#include "hulltrack/error.hpp"
#include "hulltrack/frame_source.hpp"

namespace hulltrack {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

[[noreturn]] void fail(const fs::path& manifest, const std::string& field, const std::string& why) {
  throw Error(manifest.string() + ": field '" + field + "': " + why);
}

std::string requireString(const json& j, const char* key, const fs::path& manifest,
                          const std::string& where) {
  if (!j.contains(key) || !j[key].is_string())
    fail(manifest, where + key, "missing or not a string");
  return j[key].get<std::string>();
}

Eigen::Vector3d requireVector3(const json& j, const fs::path& manifest, const std::string& where) {
  if (!j.is_array() || j.size() != 3) fail(manifest, where, "must be an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) fail(manifest, where, "must be an array of 3 numbers");
    v[i] = j[i].get<double>();
    if (!std::isfinite(v[i])) fail(manifest, where, "is not finite");
  }
  return v;
}

}  // namespace

Dataset loadDataset(const fs::path& path) {
  fs::path manifest = path;
  if (fs::is_directory(path)) {
    manifest = path / "manifest.json";
    if (!fs::is_regular_file(manifest))
      throw Error(path.string() + ": a directory without a manifest.json (not a dataset?)");
  }
  std::ifstream in(manifest);
  if (!in) throw Error(manifest.string() + ": cannot be opened");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number overflow
    throw Error(manifest.string() + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("hulltrack_dataset"))
    throw Error(manifest.string() +
                ": not a hulltrack dataset manifest (no \"hulltrack_dataset\")");
  if (j["hulltrack_dataset"] != 1) fail(manifest, "hulltrack_dataset", "unsupported version");
  const fs::path dir = manifest.parent_path();
  auto resolve = [&](const std::string& p) { return (dir / p).lexically_normal(); };

  Dataset d;
  d.manifest = manifest;
  if (j.contains("fps")) {
    if (!j["fps"].is_number() || !(j["fps"].get<double>() > 0))
      fail(manifest, "fps", "must be a positive number");
    d.fps = j["fps"].get<double>();
  }
  if (j.contains("volume")) {
    const json& v = j["volume"];
    if (!v.is_object() || !v.contains("min") || !v.contains("max"))
      fail(manifest, "volume", "must be {\"min\": [x,y,z], \"max\": [x,y,z]}");
    d.volume_min = requireVector3(v["min"], manifest, "volume.min");
    d.volume_max = requireVector3(v["max"], manifest, "volume.max");
    if (((*d.volume_max - *d.volume_min).array() <= 0).any())
      fail(manifest, "volume", "max must exceed min on every axis");
  }
  if (j.contains("truth")) d.truth = resolve(requireString(j, "truth", manifest, ""));

  std::optional<Rig> rig;
  if (j.contains("rig")) rig = loadRig(resolve(requireString(j, "rig", manifest, "")));
  if (!j.contains("cameras") || !j["cameras"].is_array() || j["cameras"].empty())
    fail(manifest, "cameras", "missing, empty or not an array");
  for (std::size_t i = 0; i < j["cameras"].size(); ++i) {
    const json& c = j["cameras"][i];
    const std::string where = "cameras[" + std::to_string(i) + "].";
    if (!c.is_object()) fail(manifest, where, "must be an object");
    DatasetCamera cam;
    cam.name = requireString(c, "name", manifest, where);
    for (std::size_t k = 0; k < d.cameras.size(); ++k)
      if (d.cameras[k].name == cam.name)
        fail(manifest, where + "name",
             "camera '" + cam.name + "' is listed twice (also cameras[" + std::to_string(k) + "])");
    cam.video = resolve(requireString(c, "video", manifest, where));
    cam.background = resolve(requireString(c, "background", manifest, where));
    if (c.contains("calibration")) {
      const json& cal = c["calibration"];
      if (!cal.is_object() || !cal.contains("utrecht_config"))
        fail(manifest, where + "calibration", "must be {\"utrecht_config\": FILE}");
      cv::Size size;
      try {
        size = FrameSource::open(cam.video.string())->size();
      } catch (const Error& e) {
        fail(manifest, where + "video", e.what());
      }
      d.rig.cameras.push_back(loadUtrechtCamera(
          resolve(requireString(cal, "utrecht_config", manifest, where + "calibration.")), cam.name,
          size.width, size.height));
    } else if (rig) {
      try {
        d.rig.cameras.push_back(rig->cameras[rig->indexOf(cam.name)]);
      } catch (const Error& e) {
        fail(manifest, where + "name", e.what());
      }
    } else {
      fail(manifest, where + "calibration", "no top-level \"rig\" and no per-camera calibration");
    }
    d.cameras.push_back(std::move(cam));
  }
  try {
    d.rig.validate();
  } catch (const Error& e) {
    throw Error(manifest.string() + ": " + e.what());
  }
  return d;
}

void saveDataset(const Dataset& d, const fs::path& manifest) {
  const fs::path dir = manifest.parent_path().empty() ? fs::path(".") : manifest.parent_path();
  fs::create_directories(dir);
  saveRig(d.rig, dir / "rig.yml");
  auto relative = [&](const fs::path& p) { return fs::relative(p, dir).generic_string(); };
  json j;
  j["hulltrack_dataset"] = 1;
  j["rig"] = "rig.yml";
  j["fps"] = d.fps;
  if (d.volume_min && d.volume_max) {
    j["volume"]["min"] = {d.volume_min->x(), d.volume_min->y(), d.volume_min->z()};
    j["volume"]["max"] = {d.volume_max->x(), d.volume_max->y(), d.volume_max->z()};
  }
  for (const DatasetCamera& c : d.cameras)
    j["cameras"].push_back(
        {{"name", c.name}, {"video", relative(c.video)}, {"background", relative(c.background)}});
  if (d.truth) j["truth"] = relative(*d.truth);
  std::ofstream out(manifest);
  if (!out) throw Error(manifest.string() + ": cannot be written");
  out << j.dump(2) << "\n";
}

}  // namespace hulltrack
