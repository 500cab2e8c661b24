// Calibration file formats of other tools: OpenCV's calibration-sample camera file,
// EasyMocap intri.yml/extri.yml and Anipose/Pose2Sim calibration.toml. Each loader states
// its file's units and converts to metres (hulltrack's unit) at this boundary.
#include <fmt/core.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "calib/internal.hpp"
#include "core/file_error.hpp"
#include "core/file_storage.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/dataset.hpp"
#include "hulltrack/error.hpp"

// toml++ is used header-only so that the library gains no link dependency.
#define TOML_HEADER_ONLY 1
#include <toml++/toml.h>

namespace hulltrack {
namespace {

using detail::throwFileError;

cv::FileStorage openStorage(const std::filesystem::path& path, int mode) {
  if (mode == cv::FileStorage::READ && !std::filesystem::exists(path))
    throwFileError(path, "", "", "file does not exist");
  if (mode == cv::FileStorage::READ) detail::requireTextFile(path);
  cv::FileStorage fs;
  try {
    fs.open(path.string(), mode);
  } catch (const std::exception& e) {  // cv::Exception, or std::length_error for some keys
    throwFileError(path, "", "",
                   std::string("cannot be opened as OpenCV FileStorage: ") + e.what());
  }
  if (!fs.isOpened()) throwFileError(path, "", "", "cannot be opened as OpenCV FileStorage");
  if (mode == cv::FileStorage::READ) detail::requireMapDocuments(fs, path);
  return fs;
}

// A finite double matrix from a FileStorage node with `expected` entries (any shape).
cv::Mat readMatrix(const cv::FileStorage& fs, const std::string& key,
                   const std::filesystem::path& file, const std::string& camera,
                   std::initializer_list<int> expected_counts) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) throwFileError(file, camera, key, "missing");
  detail::requirePlausibleMatrixSize(node, file, camera, key);
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    throwFileError(file, camera, key, std::string("not a matrix (") + e.what() + ")");
  }
  if (m.empty()) throwFileError(file, camera, key, "not a matrix");
  m.convertTo(m, CV_64F);
  if (std::find(expected_counts.begin(), expected_counts.end(), int(m.total())) ==
      expected_counts.end()) {
    std::string counts;
    for (int c : expected_counts) counts += (counts.empty() ? "" : " or ") + std::to_string(c);
    throwFileError(file, camera, key,
                   fmt::format("must have {} entries, has {}", counts, m.total()));
  }
  m = m.reshape(1, 1).clone();
  for (int i = 0; i < int(m.total()); ++i)
    if (!std::isfinite(m.at<double>(i)))
      throwFileError(file, camera, key, "has a non-finite entry");
  return m;
}

int readPositiveInt(const cv::FileStorage& fs, const std::string& key,
                    const std::filesystem::path& file, const std::string& camera) {
  const cv::FileNode node = fs[key];
  if (node.empty() || !(node.isInt() || node.isReal()))
    throwFileError(file, camera, key, "missing or not a number");
  const double v = static_cast<double>(node);
  if (!(v > 0) || v != std::round(v) || v > std::numeric_limits<int>::max())
    throwFileError(file, camera, key, "must be a positive integer");
  return static_cast<int>(v);
}

void setIntrinsics(Camera& cam, const cv::Mat& K, const cv::Mat& dist) {
  // K is flattened row-major: fx 0 cx / 0 fy cy / 0 0 1.
  cam.fx = K.at<double>(0);
  cam.cx = K.at<double>(2);
  cam.fy = K.at<double>(4);
  cam.cy = K.at<double>(5);
  cam.distortion = {};
  for (int i = 0; i < int(dist.total()); ++i) cam.distortion[i] = dist.at<double>(i);
}

void validateOrFail(const Camera& cam, const std::filesystem::path& file) {
  try {
    cam.validate();
  } catch (const Error& e) {
    throwFileError(file, "", "", e.what());
  }
}

std::vector<std::string> readNames(const cv::FileStorage& fs, const std::filesystem::path& file) {
  const cv::FileNode names = fs["names"];
  if (names.empty() || !names.isSeq()) throwFileError(file, "", "names", "missing or not a list");
  std::vector<std::string> out;
  for (const cv::FileNode& n : names) {
    if (!n.isString()) throwFileError(file, "", "names", "holds a non-string entry");
    out.push_back(std::string(n));
  }
  if (out.empty()) throwFileError(file, "", "names", "is empty");
  return out;
}

// --- TOML helpers ---------------------------------------------------------------------

double tomlNumber(const toml::node* node, const std::filesystem::path& file,
                  const std::string& camera, const std::string& field) {
  if (node) {
    if (auto d = node->value<double>()) return *d;  // integers convert too
  }
  throwFileError(file, camera, field, "missing or not a number");
}

std::vector<double> tomlNumbers(const toml::node* node, const std::filesystem::path& file,
                                const std::string& camera, const std::string& field,
                                std::initializer_list<std::size_t> counts) {
  const toml::array* arr = node ? node->as_array() : nullptr;
  if (!arr) throwFileError(file, camera, field, "missing or not an array");
  std::vector<double> out;
  for (const toml::node& element : *arr) {
    if (const toml::array* row = element.as_array()) {  // matrices are arrays of rows
      for (const toml::node& v : *row) out.push_back(tomlNumber(&v, file, camera, field));
    } else {
      out.push_back(tomlNumber(&element, file, camera, field));
    }
  }
  if (std::find(counts.begin(), counts.end(), out.size()) == counts.end())
    throwFileError(file, camera, field, fmt::format("has {} numbers", out.size()));
  for (double v : out)
    if (!std::isfinite(v)) throwFileError(file, camera, field, "has a non-finite entry");
  return out;
}

// toml++ 3.3 (Debian 12) reaches __builtin_unreachable in its whitespace test for most
// non-ASCII code points (is_non_ascii_horizontal_whitespace: U+00A1-U+0499 among others),
// undefined behaviour it invokes for a character after a value or a bare key, or after a
// backslash in a string. TOML allows non-ASCII only inside strings and comments, and
// after a backslash never: returns the 1-based line of the first non-ASCII byte anywhere
// else, or 0 when there is none. A quote counts as opening a string only where TOML has
// a key or a value. The file is then refused before toml++ reads it.
int nonAsciiOutsideStrings(const std::string& text) {
  enum class In { kOutside, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral };
  In in = In::kOutside;
  int line = 1;
  char prev = '\n';  // the last character outside strings on this line; '\n' at its start
  auto at = [&](std::size_t i, const char* s) { return text.compare(i, std::strlen(s), s) == 0; };
  // After a closing """ or ''', up to two more quotes still belong to the string.
  auto close = [&](std::size_t& i, char quote) {
    i += 2;
    for (int extra = 0; extra < 2 && i + 1 < text.size() && text[i + 1] == quote; ++extra) ++i;
    in = In::kOutside;
    prev = quote;
  };
  const std::size_t start = at(0, "\xEF\xBB\xBF") ? 3 : 0;  // a UTF-8 byte order mark
  for (std::size_t i = start; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      if (in != In::kMultiBasic && in != In::kMultiLiteral) in = In::kOutside, prev = '\n';
      continue;
    }
    switch (in) {
      case In::kOutside:
        if (static_cast<unsigned char>(c) >= 0x80) return line;
        if (c == ' ' || c == '\t' || c == '\r') break;
        if (c == '#') {
          in = In::kComment;
          break;
        }
        // A quote opens a string only where TOML has a key or a value: toml++ scans other
        // quotes (right after a number, say) as part of the token, whitespace test included.
        if ((c == '"' || c == '\'') && std::strchr("\n=[,{.", prev)) {
          const bool multi = at(i, c == '"' ? "\"\"\"" : "'''");
          in = c == '"' ? (multi ? In::kMultiBasic : In::kBasic)
                        : (multi ? In::kMultiLiteral : In::kLiteral);
          if (multi) i += 2;
          break;
        }
        prev = c;
        break;
      case In::kComment:
        break;
      case In::kBasic:
      case In::kMultiBasic:
        if (c == '\\') {
          // After a line-ending backslash toml++ tests every character up to the next
          // non-whitespace one, across line breaks, for whitespace.
          std::size_t j = i + 1;
          while (j < text.size() && std::strchr(" \t\r\n", text[j]) && text[j] != '\0') ++j;
          if (j < text.size() && static_cast<unsigned char>(text[j]) >= 0x80) return line;
          if (i + 1 < text.size() && text[i + 1] != '\n') ++i;  // escaped: never a closing quote
        } else if (c == '"' && in == In::kBasic) {
          in = In::kOutside, prev = '"';
        } else if (at(i, "\"\"\"")) {
          close(i, '"');
        }
        break;
      case In::kLiteral:
        if (c == '\'') in = In::kOutside, prev = '\'';
        break;
      case In::kMultiLiteral:
        if (at(i, "'''")) close(i, '\'');
        break;
    }
  }
  return 0;
}

toml::array tomlArray(std::initializer_list<double> values) {
  toml::array a;
  for (double v : values) a.push_back(v);
  return a;
}

}  // namespace

// ---------------------------------------------------------------------------------------

Camera loadOpenCvCamera(const std::filesystem::path& path, const std::string& name) {
  const cv::FileStorage fs = openStorage(path, cv::FileStorage::READ);
  Camera cam;
  cam.name = name;
  cam.width = readPositiveInt(fs, "image_width", path, name);
  cam.height = readPositiveInt(fs, "image_height", path, name);
  setIntrinsics(cam, readMatrix(fs, "camera_matrix", path, name, {9}),
                readMatrix(fs, "distortion_coefficients", path, name, {4, 5}));
  validateOrFail(cam, path);
  return cam;
}

void saveOpenCvCamera(const Camera& camera, const std::filesystem::path& path,
                      double avg_reprojection_error) {
  camera.validate();
  cv::FileStorage fs = openStorage(path, cv::FileStorage::WRITE);
  fs << "image_width" << camera.width << "image_height" << camera.height;
  fs << "camera_matrix" << internal::cameraMatrix(camera);
  fs << "distortion_coefficients" << internal::distortion(camera).t();  // the sample writes 5x1
  if (avg_reprojection_error >= 0) fs << "avg_reprojection_error" << avg_reprojection_error;
}

Rig loadEasyMocap(const std::filesystem::path& intri_yml, const std::filesystem::path& extri_yml,
                  std::vector<std::string>* warnings) {
  const cv::FileStorage intri = openStorage(intri_yml, cv::FileStorage::READ);
  const cv::FileStorage extri = openStorage(extri_yml, cv::FileStorage::READ);
  const std::vector<std::string> names = readNames(intri, intri_yml);
  Rig rig;
  for (const std::string& name : names) {
    Camera cam;
    cam.name = name;
    setIntrinsics(cam, readMatrix(intri, "K_" + name, intri_yml, name, {9}),
                  readMatrix(intri, "dist_" + name, intri_yml, name, {4, 5}));
    if (!intri["W_" + name].empty() && !intri["H_" + name].empty()) {
      cam.width = readPositiveInt(intri, "W_" + name, intri_yml, name);
      cam.height = readPositiveInt(intri, "H_" + name, intri_yml, name);
    } else {
      // EasyMocap's writer stores no image size; the principal point is the best guess.
      cam.width = std::max(1, int(std::lround(2 * cam.cx + 1)));
      cam.height = std::max(1, int(std::lround(2 * cam.cy + 1)));
      if (warnings)
        warnings->push_back(fmt::format(
            "{}: camera '{}' has no W_/H_ image size; assumed {}x{} from the principal point",
            intri_yml.string(), name, cam.width, cam.height));
    }
    if (!extri["Rot_" + name].empty()) {
      const cv::Mat R = readMatrix(extri, "Rot_" + name, extri_yml, name, {9});
      cam.R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.ptr<double>());
    } else {
      const cv::Mat r = readMatrix(extri, "R_" + name, extri_yml, name, {3});
      cam.R = internal::fromRodrigues(r);
    }
    // EasyMocap's T is in metres ("The metric of T must be meter in all of our codes").
    const cv::Mat T = readMatrix(extri, "T_" + name, extri_yml, name, {3});
    cam.t = Eigen::Vector3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
    validateOrFail(cam, intri_yml);
    rig.cameras.push_back(std::move(cam));
  }
  try {
    rig.validate();
  } catch (const Error& e) {
    throwFileError(intri_yml, "", "", e.what());
  }
  return rig;
}

void saveEasyMocap(const Rig& rig, const std::filesystem::path& intri_yml,
                   const std::filesystem::path& extri_yml) {
  rig.validate();
  cv::FileStorage intri = openStorage(intri_yml, cv::FileStorage::WRITE);
  cv::FileStorage extri = openStorage(extri_yml, cv::FileStorage::WRITE);
  for (cv::FileStorage* fs : {&intri, &extri}) {
    *fs << "names"
        << "[";
    for (const Camera& c : rig.cameras) *fs << c.name;
    *fs << "]";
  }
  for (const Camera& c : rig.cameras) {
    intri << "K_" + c.name << internal::cameraMatrix(c);
    intri << "dist_" + c.name << internal::distortion(c);
    intri << "H_" + c.name << c.height << "W_" + c.name << c.width;
    cv::Mat R, T;
    cv::eigen2cv(c.R, R);
    cv::eigen2cv(c.t, T);
    extri << "R_" + c.name << internal::rodrigues(c.R);
    extri << "Rot_" + c.name << R;
    extri << "T_" + c.name << T;  // metres
  }
}

Rig loadCalibrationToml(const std::filesystem::path& path, double translation_to_metres) {
  if (!std::filesystem::exists(path)) throwFileError(path, "", "", "file does not exist");
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) throwFileError(path, "", "", "cannot be opened");
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  if (const int line = nonAsciiOutsideStrings(text))
    throwFileError(path, "", "",
                   fmt::format("not valid TOML (line {}): a non-ASCII character outside a "
                               "string or comment, or after a backslash",
                               line));
  toml::table doc;
  try {
    doc = toml::parse(text, path.string());
  } catch (const toml::parse_error& e) {
    throwFileError(
        path, "", "",
        fmt::format("not valid TOML (line {}): {}", e.source().begin.line, e.description()));
  }
  // Camera tables in file order (toml++ keeps keys sorted, the file's order is the rig's).
  std::vector<std::pair<std::string, const toml::table*>> sections;
  for (const auto& [key, node] : doc) {
    const toml::table* t = node.as_table();
    if (!t || key.str() == "metadata") continue;
    if (!t->contains("matrix")) continue;
    sections.emplace_back(std::string(key.str()), t);
  }
  std::stable_sort(sections.begin(), sections.end(), [](const auto& a, const auto& b) {
    return a.second->source().begin.line < b.second->source().begin.line;
  });
  if (sections.empty())
    throwFileError(path, "", "", "holds no camera table (a table with 'matrix')");
  Rig rig;
  for (const auto& [key, table] : sections) {
    Camera cam;
    const toml::node* name = table->get("name");
    cam.name = name && name->is_string() ? name->value<std::string>().value() : key;
    const std::vector<double> size = tomlNumbers(table->get("size"), path, cam.name, "size", {2});
    cam.width = int(std::lround(size[0]));
    cam.height = int(std::lround(size[1]));
    const std::vector<double> K = tomlNumbers(table->get("matrix"), path, cam.name, "matrix", {9});
    const std::vector<double> dist =
        tomlNumbers(table->get("distortions"), path, cam.name, "distortions", {4, 5});
    setIntrinsics(cam, cv::Mat(K, true), cv::Mat(dist, true));
    const std::vector<double> r =
        tomlNumbers(table->get("rotation"), path, cam.name, "rotation", {3});
    cam.R = internal::fromRodrigues(cv::Mat(r, true));
    const std::vector<double> t =
        tomlNumbers(table->get("translation"), path, cam.name, "translation", {3});
    cam.t = Eigen::Vector3d(t[0], t[1], t[2]) * translation_to_metres;
    if (const toml::node* fisheye = table->get("fisheye"); fisheye && fisheye->value_or(false))
      throwFileError(path, cam.name, "fisheye", "fisheye cameras are not supported");
    validateOrFail(cam, path);
    rig.cameras.push_back(std::move(cam));
  }
  try {
    rig.validate();
  } catch (const Error& e) {
    throwFileError(path, "", "", e.what());
  }
  return rig;
}

void saveCalibrationToml(const Rig& rig, const std::filesystem::path& path,
                         double translation_to_metres) {
  rig.validate();
  if (!(translation_to_metres > 0)) throw Error("translation unit must be positive");
  // Zero-padded table names keep the camera order for readers that sort keys.
  const int digits = int(std::to_string(rig.size()).size());
  std::string text;
  for (std::size_t i = 0; i < rig.size(); ++i) {
    const Camera& c = rig.cameras[i];
    const cv::Mat rvec = internal::rodrigues(c.R);
    const Eigen::Vector3d t = c.t / translation_to_metres;
    toml::table cam{
        {"name", c.name},
        {"size", toml::array{c.width, c.height}},
        {"matrix", toml::array{tomlArray({c.fx, 0.0, c.cx}), tomlArray({0.0, c.fy, c.cy}),
                               tomlArray({0.0, 0.0, 1.0})}},
        {"distortions", tomlArray({c.distortion[0], c.distortion[1], c.distortion[2],
                                   c.distortion[3], c.distortion[4]})},
        {"rotation", tomlArray({rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2)})},
        {"translation", tomlArray({t.x(), t.y(), t.z()})},
        {"fisheye", false},
    };
    toml::table section{{fmt::format("cam_{:0{}}", i + 1, digits), cam}};
    std::ostringstream os;
    os << section;
    text += os.str() + "\n\n";
  }
  std::ofstream out(path);
  if (!out) throwFileError(path, "", "", "cannot be opened for writing");
  out << text;
  out << "[metadata]\nadjusted = false\nerror = 0.0\n";
  if (!out) throwFileError(path, "", "", "write failed");
}

// ---------------------------------------------------------------------------------------

namespace {

std::pair<std::filesystem::path, std::filesystem::path> easyMocapPair(
    const std::filesystem::path& path) {
  const std::filesystem::path dir = std::filesystem::is_directory(path) ? path : path.parent_path();
  return {dir / "intri.yml", dir / "extri.yml"};
}

CalibrationFormat resolve(const std::filesystem::path& path, CalibrationFormat format,
                          bool loading) {
  if (format != CalibrationFormat::kAuto) return format;
  const std::string file = path.filename().string();
  if (path.extension() == ".toml") return CalibrationFormat::kToml;
  if (std::filesystem::is_directory(path) || file == "intri.yml" || file == "extri.yml")
    return CalibrationFormat::kEasyMocap;
  if (!loading) return CalibrationFormat::kRig;
  const cv::FileStorage fs = openStorage(path, cv::FileStorage::READ);
  if (!fs["cameras"].empty()) return CalibrationFormat::kRig;
  if (!fs["camera_matrix"].empty()) return CalibrationFormat::kOpenCvCamera;
  throwFileError(path, "", "",
                 "not a calibration file this tool knows (no 'cameras' list of a rig file, no "
                 "'camera_matrix' of an OpenCV camera file); say the format explicitly");
}

}  // namespace

CalibrationFormat parseCalibrationFormat(const std::string& name) {
  if (name == "auto") return CalibrationFormat::kAuto;
  if (name == "rig") return CalibrationFormat::kRig;
  if (name == "opencv") return CalibrationFormat::kOpenCvCamera;
  if (name == "easymocap") return CalibrationFormat::kEasyMocap;
  if (name == "toml") return CalibrationFormat::kToml;
  throw Error("unknown calibration format '" + name + "' (auto, rig, opencv, easymocap or toml)");
}

Rig loadCalibration(const std::filesystem::path& path, CalibrationFormat format,
                    double toml_translation_to_metres, std::vector<std::string>* warnings) {
  // A dataset manifest (its "cameras" list is not a rig file's): the dataset's rig.
  if (format == CalibrationFormat::kAuto && path.extension() == ".json" &&
      !openStorage(path, cv::FileStorage::READ)["hulltrack_dataset"].empty())
    return loadDataset(path).rig;
  switch (resolve(path, format, true)) {
    case CalibrationFormat::kToml:
      return loadCalibrationToml(path, toml_translation_to_metres);
    case CalibrationFormat::kEasyMocap: {
      const auto [intri, extri] = easyMocapPair(path);
      return loadEasyMocap(intri, extri, warnings);
    }
    case CalibrationFormat::kOpenCvCamera: {
      Rig rig;
      rig.cameras.push_back(loadOpenCvCamera(path, path.stem().string()));
      return rig;
    }
    default:
      return loadRig(path);
  }
}

void saveCalibration(const Rig& rig, const std::filesystem::path& path, CalibrationFormat format,
                     double toml_translation_to_metres) {
  switch (resolve(path, format, false)) {
    case CalibrationFormat::kToml:
      return saveCalibrationToml(rig, path, toml_translation_to_metres);
    case CalibrationFormat::kEasyMocap: {
      const auto [intri, extri] = easyMocapPair(path);
      return saveEasyMocap(rig, intri, extri);
    }
    case CalibrationFormat::kOpenCvCamera:
      rig.validate();
      if (rig.size() == 1) return saveOpenCvCamera(rig.cameras[0], path);
      for (const Camera& c : rig.cameras) {
        std::filesystem::path one = path;
        one.replace_filename(path.stem().string() + "_" + c.name + path.extension().string());
        saveOpenCvCamera(c, one);
      }
      return;
    default:
      return saveRig(rig, path);
  }
}

}  // namespace hulltrack
