#include "stl.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace foliated
{
namespace
{
void fail(const std::string &path, const std::string &what)
{
    throw std::runtime_error("mesh `" + path + "`: " + what);
}

TriangleMesh parse_binary(const std::string &path, const std::string &bytes, const Eigen::Vector3d &scale)
{
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, sizeof(count));
    if (count > kMaxMeshTriangles)
        fail(path, std::to_string(count) + " triangles is beyond the limit (at most " +
                       std::to_string(kMaxMeshTriangles) + ")");
    TriangleMesh mesh;
    mesh.vertices.reserve(3 * std::size_t(count));
    mesh.indices.reserve(3 * count);
    const char *p = bytes.data() + 84;
    for (std::uint32_t t = 0; t < count; ++t, p += 50)
    {
        for (int v = 0; v < 3; ++v)
        {
            float xyz[3];
            std::memcpy(xyz, p + 12 + 12 * v, sizeof(xyz));
            mesh.vertices.emplace_back(xyz[0] * scale.x(), xyz[1] * scale.y(), xyz[2] * scale.z());
            mesh.indices.push_back(static_cast<int>(mesh.vertices.size()) - 1);
        }
    }
    if (count == 0)
        fail(path, "binary STL with no triangles");
    return mesh;
}

TriangleMesh parse_ascii(const std::string &path, const std::string &text, const Eigen::Vector3d &scale)
{
    std::istringstream in(text);
    std::string word;
    TriangleMesh mesh;
    while (in >> word)
    {
        if (word != "vertex")
            continue;
        double x, y, z;
        if (!(in >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
            fail(path, "ASCII STL `vertex` not followed by three finite numbers");
        if (mesh.vertices.size() >= 3 * kMaxMeshTriangles)
            fail(path, "more triangles than the limit (at most " + std::to_string(kMaxMeshTriangles) + ")");
        mesh.vertices.emplace_back(x * scale.x(), y * scale.y(), z * scale.z());
        mesh.indices.push_back(static_cast<int>(mesh.vertices.size()) - 1);
    }
    if (mesh.vertices.empty() || mesh.vertices.size() % 3 != 0)
        fail(path,
             "ASCII STL without a whole number of triangles (expected `vertex x y z` lines, 3 per facet)");
    return mesh;
}
}  // namespace

TriangleMesh load_stl(const std::string &path, const Eigen::Vector3d &scale)
{
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(scale[i]) || scale[i] <= 0.0)
            fail(path, "scale must be three finite positive numbers");
    std::ifstream file(path, std::ios::binary);
    if (!file)
        fail(path, "cannot be opened");
    // Read at most kMaxMeshBytes + 1 bytes: an endless device (/dev/zero) fails here, fast.
    std::string bytes;
    bytes.resize(kMaxMeshBytes + 1);
    file.read(&bytes[0], static_cast<std::streamsize>(bytes.size()));
    bytes.resize(static_cast<std::size_t>(file.gcount()));
    if (bytes.size() > kMaxMeshBytes)
        fail(path, "larger than the limit (at most " + std::to_string(kMaxMeshBytes) + " bytes)");
    if (bytes.size() >= 84)
    {
        std::uint32_t count = 0;
        std::memcpy(&count, bytes.data() + 80, sizeof(count));
        // A binary STL is exactly 84 + 50 * count bytes, whatever its header says.
        if (bytes.size() == 84 + 50ull * count)
            return parse_binary(path, bytes, scale);
    }
    if (bytes.compare(0, 5, "solid") == 0)
        return parse_ascii(path, bytes, scale);
    fail(path, "neither a binary STL (84 + 50 n bytes) nor an ASCII STL (starting with `solid`)");
    return {};
}
}  // namespace foliated
