// The FCL world: the scene's obstacles, the object (placed or held) and the validity checks of a
// configuration (joint limits, self-collision, environment and object collisions).
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>

#include <algorithm>
#include <set>

#include "foliated/src/ffi.rs.h"
#include "guard.h"
#include "stl.h"
#include "world.h"
#include "world_internal.h"

namespace foliated
{
std::shared_ptr<fcl::CollisionGeometryd> mesh_geometry(const std::string &path, const Eigen::Vector3d &scale)
{
    TriangleMesh mesh = load_stl(path, scale);
    auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    std::vector<fcl::Triangle> triangles;
    triangles.reserve(mesh.indices.size() / 3);
    for (std::size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
        triangles.emplace_back(mesh.indices[i], mesh.indices[i + 1], mesh.indices[i + 2]);
    model->beginModel();
    model->addSubModel(mesh.vertices, triangles);
    model->endModel();
    return model;
}

namespace
{
std::shared_ptr<fcl::CollisionGeometryd> shape_geometry(const ShapeSpec &s)
{
    auto positive = [&](double v, const char *what)
    {
        if (!(v > 0.0))
            throw std::runtime_error(std::string("shape ") + what + " must be positive");
    };
    switch (s.kind)
    {
        case ShapeKind::Box:
            positive(s.dims[0], "size x");
            positive(s.dims[1], "size y");
            positive(s.dims[2], "size z");
            return std::make_shared<fcl::Boxd>(s.dims[0], s.dims[1], s.dims[2]);
        case ShapeKind::Cylinder:
            positive(s.dims[0], "radius");
            positive(s.dims[1], "length");
            return std::make_shared<fcl::Cylinderd>(s.dims[0], s.dims[1]);
        case ShapeKind::Sphere:
            positive(s.dims[0], "radius");
            return std::make_shared<fcl::Sphered>(s.dims[0]);
        case ShapeKind::Capsule:
            positive(s.dims[0], "radius");
            if (!(s.dims[1] >= 0.0))
                throw std::runtime_error("capsule length must be non-negative");
            return std::make_shared<fcl::Capsuled>(s.dims[0], s.dims[1]);
        case ShapeKind::Mesh:
            return mesh_geometry(std::string(s.mesh_path), Eigen::Vector3d(s.dims[0], s.dims[1], s.dims[2]));
    }
    throw std::runtime_error("unknown shape kind");
}

fcl::CollisionRequestd make_request()
{
    fcl::CollisionRequestd request;
    request.num_max_contacts = 1;
    request.enable_contact = false;
    request.gjk_solver_type = fcl::GST_INDEP;
    return request;
}
}  // namespace

void World::add_obstacle(rust::Str name, const ShapeSpec &shape)
{
    guarded("World::add_obstacle",
            [&]
            {
                Geom g;
                g.owner = std::string(name);
                g.local = to_isometry(shape.pose);
                g.object = std::make_unique<fcl::CollisionObjectd>(shape_geometry(shape));
                g.classify();
                g.set_pose(g.local);
                obstacles_.push_back(std::move(g));
                forget_cached_verdicts();
                obstacle_allowed_.push_back(
                    static_cast<char>(std::find(object_allowed_.begin(), object_allowed_.end(),
                                                obstacles_.back().owner) != object_allowed_.end()));
            });
}

void World::clear_obstacles()
{
    obstacles_.clear();
    obstacle_allowed_.clear();
    forget_cached_verdicts();
}

void World::set_object(rust::Str name, rust::Slice<const ShapeSpec> shapes,
                       rust::Slice<const rust::String> allowed)
{
    guarded("World::set_object",
            [&]
            {
                if (shapes.empty())
                    throw std::runtime_error("object `" + std::string(name) + "` has no shapes");
                std::vector<Geom> geoms;
                for (const auto &s : shapes)
                {
                    Geom g;
                    g.owner = std::string(name);
                    g.local = to_isometry(s.pose);
                    g.object = std::make_unique<fcl::CollisionObjectd>(shape_geometry(s));
                    g.classify();
                    geoms.push_back(std::move(g));
                }
                object_ = std::move(geoms);
                object_name_ = std::string(name);
                object_allowed_.clear();
                for (const auto &a : allowed) object_allowed_.emplace_back(a);
                for (std::size_t i = 0; i < obstacles_.size(); ++i)
                    obstacle_allowed_[i] =
                        static_cast<char>(std::find(object_allowed_.begin(), object_allowed_.end(),
                                                    obstacles_[i].owner) != object_allowed_.end());
                has_object_ = true;
                attached_link_ = -1;
                object_pose_.setIdentity();
                forget_cached_verdicts();
            });
}

void World::place_object(const Pose &pose)
{
    attached_link_ = -1;
    object_pose_ = to_isometry(pose);
    forget_cached_verdicts();
}

void World::attach_object(std::size_t link, const Pose &object_in_link)
{
    guarded("World::attach_object",
            [&]
            {
                require_link(link);
                if (!has_object_)
                    throw std::runtime_error("no object to attach (call set_object first)");
                attached_link_ = static_cast<int>(link);
                object_pose_ = to_isometry(object_in_link);
                forget_cached_verdicts();
            });
}

void World::remove_object()
{
    object_.clear();
    has_object_ = false;
    attached_link_ = -1;
    forget_cached_verdicts();
}

void World::forget_cached_verdicts()
{
    static_env_hit_ = -1;
    placed_object_hit_ = -1;
}

void World::update_robot(const double *q)
{
    kin_.forward(q, poses_);
    for (const std::size_t i : moving_geoms_) robot_[i].set_pose(poses_[robot_[i].link] * robot_[i].local);
}

void World::update_object()
{
    const Eigen::Isometry3d frame =
        attached_link_ >= 0 ? poses_[attached_link_] * object_pose_ : object_pose_;
    for (auto &g : object_)
    {
        g.set_pose(frame * g.local);
    }
}

void Geom::classify()
{
    const auto &g = object->collisionGeometry();
    if (g->getNodeType() == fcl::GEOM_SPHERE)
        radius = static_cast<const fcl::Sphered &>(*g).radius;
    else if (g->getNodeType() == fcl::GEOM_CAPSULE)
    {
        const auto &c = static_cast<const fcl::Capsuled &>(*g);
        radius = c.radius;
        half_length = 0.5 * c.lz;
    }
}

void Geom::set_pose(const Eigen::Isometry3d &pose)
{
    object->setTransform(pose);
    if (radius >= 0.0)
    {
        const Eigen::Vector3d axis = pose.linear().col(2) * half_length;
        p0 = pose.translation() - axis;
        p1 = pose.translation() + axis;
        const Eigen::Vector3d r = Eigen::Vector3d::Constant(radius);
        box = Eigen::AlignedBox3d(p0.cwiseMin(p1) - r, p0.cwiseMax(p1) + r);
    }
    else
    {
        object->computeAABB();
        const auto &aabb = object->getAABB();
        box = Eigen::AlignedBox3d(aabb.min_, aabb.max_);
    }
}

namespace
{
// Squared distance between segments [p0, p1] and [q0, q1] (Ericson, Real-Time Collision Detection, 5.1.9).
double segment_distance2(const Eigen::Vector3d &p0, const Eigen::Vector3d &p1, const Eigen::Vector3d &q0,
                         const Eigen::Vector3d &q1)
{
    const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
    const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
    const double eps = 1e-12;
    double s = 0.0, t = 0.0;
    if (a <= eps && e <= eps)
        return r.squaredNorm();
    if (a <= eps)
        t = std::clamp(f / e, 0.0, 1.0);
    else
    {
        const double c = d1.dot(r);
        if (e <= eps)
            s = std::clamp(-c / a, 0.0, 1.0);
        else
        {
            const double b = d1.dot(d2), denom = a * e - b * b;
            s = denom > eps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0.0)
            {
                t = 0.0;
                s = std::clamp(-c / a, 0.0, 1.0);
            }
            else if (t > 1.0)
            {
                t = 1.0;
                s = std::clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return ((p0 + d1 * s) - (q0 + d2 * t)).squaredNorm();
}
}  // namespace

bool World::collide(Geom &a, Geom &b) const
{
    if (!a.box.intersects(b.box))
        return false;
    if (a.radius >= 0.0 && b.radius >= 0.0)
    {
        const double r = a.radius + b.radius;
        return segment_distance2(a.p0, a.p1, b.p0, b.p1) < r * r;
    }
    static thread_local const fcl::CollisionRequestd request = make_request();
    fcl::CollisionResultd result;
    return fcl::collide(a.object.get(), b.object.get(), request, result) > 0;
}

bool World::object_hits(const std::vector<std::size_t> &geoms, bool obstacles,
                        std::vector<std::pair<std::string, std::string>> *pairs)
{
    bool hit = false;
    for (auto &g : object_)
    {
        for (const std::size_t i : geoms)
        {
            Geom &r = robot_[i];
            if (gripper_[r.link] || r.link == attached_link_ || !collide(g, r))
                continue;
            if (!pairs)
                return true;
            hit = true;
            pairs->emplace_back(g.owner, r.owner);
        }
        if (obstacles)
            for (std::size_t o = 0; o < obstacles_.size(); ++o)
            {
                if (obstacle_allowed_[o] || !collide(g, obstacles_[o]))
                    continue;
                if (!pairs)
                    return true;
                hit = true;
                pairs->emplace_back(g.owner, obstacles_[o].owner);
            }
    }
    return hit;
}

Validity World::validity(const double *q, std::vector<std::pair<std::string, std::string>> *pairs)
{
    for (std::size_t j = 0; j < kin_.dof(); ++j)
        if (!(q[j] >= kin_.lower(j) - 1e-9 && q[j] <= kin_.upper(j) + 1e-9))
        {
            if (pairs)
                pairs->emplace_back(kin_.joint_names()[j], "limit");
            return Validity::JointLimits;
        }
    update_robot(q);
    bool hit = false;
    for (const auto &[i, j] : self_pairs_)
        if (collide(robot_[i], robot_[j]))
        {
            hit = true;
            if (!pairs)
                break;
            pairs->emplace_back(robot_[i].owner, robot_[j].owner);
        }
    if (hit)
        return Validity::SelfCollision;
    auto env_hits = [&](const std::vector<std::size_t> &geoms)
    {
        bool any = false;
        for (const std::size_t i : geoms)
            for (auto &o : obstacles_)
                if (collide(robot_[i], o))
                {
                    if (!pairs)
                        return true;
                    any = true;
                    pairs->emplace_back(robot_[i].owner, o.owner);
                }
        return any;
    };
    if (pairs)
    {
        // The report: every pair, in the order of robot_ (static and moving shapes alike).
        if (env_hits(all_geoms_))
            return Validity::EnvCollision;
        if (has_object_)
        {
            update_object();
            if (object_hits(all_geoms_, true, pairs))
                return Validity::ObjectCollision;
        }
        return Validity::Valid;
    }
    // The verdict alone: what no configuration changes is checked once (see static_env_hit_).
    if (static_env_hit_ < 0)
        static_env_hit_ = env_hits(static_geoms_) ? 1 : 0;
    if (static_env_hit_ == 1 || env_hits(moving_geoms_))
        return Validity::EnvCollision;
    if (!has_object_)
        return Validity::Valid;
    if (attached_link_ >= 0)
    {
        update_object();
        return object_hits(all_geoms_, true, nullptr) ? Validity::ObjectCollision : Validity::Valid;
    }
    if (placed_object_hit_ < 0)
    {
        update_object();
        placed_object_hit_ = object_hits(static_geoms_, true, nullptr) ? 1 : 0;
    }
    if (placed_object_hit_ == 1 || object_hits(moving_geoms_, false, nullptr))
        return Validity::ObjectCollision;
    return Validity::Valid;
}

Validity World::check(rust::Slice<const double> q)
{
    // The Rust wrapper checks the length; a wrong one here would read out of bounds, so refuse it.
    if (q.size() != kin_.dof())
        return Validity::JointLimits;
    try
    {
        return validity(q.data(), nullptr);
    }
    catch (...)
    {
        return Validity::SelfCollision;
    }
}

CheckReport World::check_report(rust::Slice<const double> q)
{
    return guarded("World::check_report",
                   [&]
                   {
                       require_q(q.size());
                       std::vector<std::pair<std::string, std::string>> pairs;
                       CheckReport out;
                       out.status = validity(q.data(), &pairs);
                       std::set<std::pair<std::string, std::string>> unique(pairs.begin(), pairs.end());
                       for (const auto &[a, b] : unique)
                           out.pairs.push_back(NamePair{rust::String(a), rust::String(b)});
                       return out;
                   });
}

}  // namespace foliated
