// Reading STL meshes (binary and ASCII) into triangle soups for FCL.
#pragma once

#include <Eigen/Core>
#include <cstdint>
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

/// Largest STL file read (bytes); the same as `foliated::limits::MAX_MESH_BYTES` (src/limits.rs).
constexpr std::uint64_t kMaxMeshBytes = 64ull << 20;
/// Largest triangle count of one mesh; the same as `foliated::limits::MAX_MESH_TRIANGLES`.
constexpr std::uint64_t kMaxMeshTriangles = 1000000;

/// Loads a binary or ASCII STL file of at most kMaxMeshBytes bytes and kMaxMeshTriangles
/// triangles, with a finite positive `scale`. Throws std::runtime_error naming the file on any problem.
TriangleMesh load_stl(const std::string &path, const Eigen::Vector3d &scale);
}  // namespace foliated
