// Private to cpp/world*.cpp: what the world's files share. world.cpp builds the world (URDF, collision
// shapes, self-collision pairs) and answers kinematics, world_collision.cpp holds the FCL world (scene
// obstacles, the object, validity checks), world_ik.cpp the inverse kinematics.
#pragma once

#include <fcl/geometry/collision_geometry.h>

#include <memory>
#include <string>

#include "foliated/src/ffi.rs.h"
#include "world.h"

namespace foliated
{
inline Eigen::Isometry3d to_isometry(const Pose &p)
{
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r)
    {
        t.translation()[r] = p.translation[r];
        for (int c = 0; c < 3; ++c) t.linear()(r, c) = p.rotation[3 * r + c];
    }
    return t;
}

/// An FCL BVH of the STL file at `path` times `scale` (defined in world_collision.cpp).
std::shared_ptr<fcl::CollisionGeometryd> mesh_geometry(const std::string &path, const Eigen::Vector3d &scale);
}  // namespace foliated
