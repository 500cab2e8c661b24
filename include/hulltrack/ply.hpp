#pragma once
// Point clouds as PLY (ASCII, "x y z" float vertices, metres), readable by MeshLab,
// CloudCompare, Blender and Open3D.
#include <Eigen/Core>
#include <filesystem>
#include <vector>

namespace hulltrack {

void writePly(const std::filesystem::path& path, const std::vector<Eigen::Vector3f>& points);
// Reads what writePly writes (ASCII vertices with x y z first); throws hulltrack::Error.
std::vector<Eigen::Vector3f> readPly(const std::filesystem::path& path);

}  // namespace hulltrack
