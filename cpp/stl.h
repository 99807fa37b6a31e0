// Reading STL meshes (binary and ASCII) into triangle soups for FCL.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace foliated
{
/// Triangles of one mesh, three vertices per triangle, in the file's units times `scale`.
struct TriangleMesh
{
    std::vector<Eigen::Vector3d> vertices;
    std::vector<int> indices;  // 3 per triangle
};

/// Loads a binary or ASCII STL file. Throws std::runtime_error naming the file on any problem.
TriangleMesh load_stl(const std::string &path, const Eigen::Vector3d &scale);
}  // namespace foliated
