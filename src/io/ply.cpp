#include "hulltrack/ply.hpp"

#include <fmt/core.h>

#include <fstream>
#include <sstream>

#include "hulltrack/error.hpp"

namespace hulltrack {

void writePly(const std::filesystem::path& path, const std::vector<Eigen::Vector3f>& points) {
  std::ofstream out(path);
  if (!out) throw Error(path.string() + ": cannot be written");
  out << "ply\nformat ascii 1.0\ncomment hulltrack voxel centres, metres\n"
      << "element vertex " << points.size() << "\nproperty float x\nproperty float y\n"
      << "property float z\nend_header\n";
  for (const Eigen::Vector3f& p : points) out << fmt::format("{:.5f} {:.5f} {:.5f}\n", p.x(), p.y(), p.z());
  if (!out) throw Error(path.string() + ": write failed");
}

std::vector<Eigen::Vector3f> readPly(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot be opened");
  std::string line;
  std::size_t count = 0;
  int line_no = 0;
  bool ascii = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.rfind("format ascii", 0) == 0) ascii = true;
    if (line.rfind("element vertex", 0) == 0) count = std::stoul(line.substr(15));
    if (line == "end_header") break;
  }
  if (!ascii) throw Error(path.string() + ": not an ASCII PLY file");
  std::vector<Eigen::Vector3f> points;
  points.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    ++line_no;
    if (!std::getline(in, line))
      throw Error(fmt::format("{}:{}: file ends after {} of {} vertices", path.string(), line_no,
                              i, count));
    std::istringstream s(line);
    Eigen::Vector3f p;
    if (!(s >> p.x() >> p.y() >> p.z()))
      throw Error(fmt::format("{}:{}: not three numbers", path.string(), line_no));
    points.push_back(p);
  }
  return points;
}

}  // namespace hulltrack
