#pragma once
// Guards in front of OpenCV FileStorage, for the calibration-file loaders (rig.cpp,
// calib/formats.cpp): OpenCV 4.6 crashes on some inputs a hostile or damaged file holds,
// so these refuse them first, with the loaders' error ("FILE: camera ...: field ...").
#include <fmt/core.h>

#include <fstream>
#include <iterator>
#include <opencv2/core/persistence.hpp>
#include <string>

#include "core/file_error.hpp"

namespace hulltrack::detail {

// Throws unless `path` reads as text and, when it is XML, ends with a tag: FileStorage's
// XML parser dereferences a null pointer on a NUL byte (its line reader stops there) and
// at an end of file inside a tag. Call before FileStorage::open for reading.
inline void requireTextFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, "", "", "cannot be opened");
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::size_t nul = bytes.find('\0');
  if (nul != std::string::npos)
    throwFileError(path, "", "",
                   fmt::format("holds a NUL byte at offset {}: not a text file", nul));
  // The XML parser also reads past the end of a file that stops inside a tag ("<?xml n=").
  const std::size_t first = bytes.find_first_not_of(" \t\r\n");
  const std::size_t last = bytes.find_last_not_of(" \t\r\n");
  if (first != std::string::npos && bytes[first] == '<' && bytes[last] != '>')
    throwFileError(path, "", "", "XML that ends inside a tag (its last character is not '>')");
}

// Throws unless every document of an opened FileStorage is a map: FileStorage::operator[]
// throws cv::Exception (an assertion) on any other, e.g. a top-level sequence.
inline void requireMapDocuments(const cv::FileStorage& fs, const std::filesystem::path& path) {
  for (int i = 0;; ++i) {
    const cv::FileNode root = fs.root(i);  // empty past the last document
    if (root.empty()) return;
    if (!root.isMap()) throwFileError(path, "", "", "its top level is not a map of fields");
  }
}

// The most entries a calibration matrix node may declare: the largest the loaders read
// is 3x3, and reading allocates rows x cols before it checks the data against them.
inline constexpr int kMaxMatrixEntries = 1024;

// Throws when `node`, an "opencv-matrix" map, declares rows/cols that are not integers
// or whose product exceeds kMaxMatrixEntries. Call before `node >> mat`.
inline void requirePlausibleMatrixSize(const cv::FileNode& node, const std::filesystem::path& file,
                                       const std::string& camera, const std::string& field) {
  if (!node.isMap()) return;
  const cv::FileNode rows = node["rows"], cols = node["cols"];
  if (rows.empty() && cols.empty()) return;
  if (!rows.isInt() || !cols.isInt())
    throwFileError(file, camera, field, "'rows' and 'cols' must be integers");
  const long long r = int(rows), c = int(cols);
  if (r < 0 || c < 0 || r * c > kMaxMatrixEntries)
    throwFileError(
        file, camera, field,
        fmt::format("declares a {}x{} matrix (at most {} entries)", r, c, kMaxMatrixEntries));
}

}  // namespace hulltrack::detail
