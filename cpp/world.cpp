#include "world.h"

#include <console_bridge/console.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <filesystem>
#include <mutex>
#include <random>
#include <set>

#include "foliated/src/ffi.rs.h"
#include "guard.h"
#include "stl.h"

namespace foliated
{
namespace
{
Eigen::Isometry3d to_isometry(const Pose &p)
{
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r)
    {
        t.translation()[r] = p.translation[r];
        for (int c = 0; c < 3; ++c) t.linear()(r, c) = p.rotation[3 * r + c];
    }
    return t;
}

Pose to_pose(const Eigen::Isometry3d &t)
{
    Pose p;
    for (int r = 0; r < 3; ++r)
    {
        p.translation[r] = t.translation()[r];
        for (int c = 0; c < 3; ++c) p.rotation[3 * r + c] = t.linear()(r, c);
    }
    return p;
}

Eigen::Isometry3d to_isometry(const urdf::Pose &p)
{
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() =
        Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
    t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
    return t;
}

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

// Resolves a URDF mesh filename (package://, file:// or relative) against the URDF's directory.
std::string resolve_mesh(const std::string &filename, const std::string &base_dir, const std::string &link)
{
    namespace fs = std::filesystem;
    std::vector<fs::path> candidates;
    const fs::path base = base_dir.empty() ? fs::path(".") : fs::path(base_dir);
    if (filename.rfind("package://", 0) == 0)
    {
        std::string rest = filename.substr(10);
        auto slash = rest.find('/');
        std::string inside = slash == std::string::npos ? rest : rest.substr(slash + 1);
        // Try the path inside the package relative to the URDF's folder and its parents.
        for (fs::path dir = base; !dir.empty(); dir = dir.parent_path())
        {
            candidates.push_back(dir / inside);
            candidates.push_back(dir / rest);
            if (dir == dir.parent_path() || candidates.size() > 12)
                break;
        }
    }
    else if (filename.rfind("file://", 0) == 0)
        candidates.emplace_back(filename.substr(7));
    else if (fs::path(filename).is_absolute())
        candidates.emplace_back(filename);
    else
        candidates.push_back(base / filename);
    for (const auto &c : candidates)
        if (fs::exists(c))
            return c.string();
    throw std::runtime_error("link `" + link + "`: collision mesh `" + filename +
                             "` not found (looked under `" + base.string() + "`)");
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

std::unique_ptr<World> new_world(const RobotSpec &spec)
{
    return guarded("new_world", [&] { return std::make_unique<World>(spec); });
}

namespace
{
// urdfdom reports through console_bridge on stderr; collect its errors instead, for the exception.
class CollectingHandler : public console_bridge::OutputHandler
{
public:
    void log(const std::string &text, console_bridge::LogLevel level, const char *, int) override
    {
        if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR)
            messages += (messages.empty() ? "" : "; ") + text;
    }
    std::string messages;
};
}  // namespace

static urdf::ModelInterfaceSharedPtr parse_urdf(const RobotSpec &spec)
{
    static std::mutex mutex;  // console_bridge's handler is process-wide
    std::lock_guard<std::mutex> lock(mutex);
    static CollectingHandler handler;
    console_bridge::useOutputHandler(&handler);
    handler.messages.clear();
    auto model = urdf::parseURDF(std::string(spec.urdf_xml));
    console_bridge::restorePreviousOutputHandler();
    if (!model)
        throw std::runtime_error("urdfdom rejected the URDF: " +
                                 (handler.messages.empty() ? std::string("no details") : handler.messages));
    return model;
}

static std::vector<std::string> to_strings(const rust::Vec<rust::String> &v)
{
    std::vector<std::string> out;
    for (const auto &s : v) out.emplace_back(s);
    return out;
}

static std::map<std::string, double> to_map(const rust::Vec<NamedValue> &v)
{
    std::map<std::string, double> out;
    for (const auto &nv : v) out[std::string(nv.name)] = nv.value;
    return out;
}

World::World(const RobotSpec &spec) : World(spec, *parse_urdf(spec)) {}

World::World(const RobotSpec &spec, const urdf::ModelInterface &model)
    : kin_(model, to_strings(spec.group_joints), to_map(spec.fixed_joints)), jac_(6, kin_.dof())
{
    const std::string base_dir(spec.base_dir);
    poses_.resize(kin_.num_links());
    gripper_.assign(kin_.num_links(), 0);
    for (const auto &name : spec.gripper_links)
    {
        int l = kin_.find_link(std::string(name));
        if (l < 0)
            throw std::runtime_error("gripper link `" + std::string(name) + "` is not a link of the URDF");
        gripper_[l] = 1;
    }

    for (std::size_t l = 0; l < kin_.num_links(); ++l)
    {
        auto link = model.getLink(kin_.link(l).name);
        for (const auto &collision : link->collision_array)
        {
            if (!collision || !collision->geometry)
                continue;
            std::shared_ptr<fcl::CollisionGeometryd> shape;
            ShapeRecord record;
            const auto &g = *collision->geometry;
            switch (g.type)
            {
                case urdf::Geometry::BOX:
                {
                    const auto &b = static_cast<const urdf::Box &>(g);
                    shape = std::make_shared<fcl::Boxd>(b.dim.x, b.dim.y, b.dim.z);
                    record.kind = static_cast<int>(ShapeKind::Box);
                    record.dims = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
                    break;
                }
                case urdf::Geometry::CYLINDER:
                {
                    const auto &c = static_cast<const urdf::Cylinder &>(g);
                    // Convention: <collision name="capsule"> with a cylinder is a capsule (urdfdom has none).
                    const bool capsule = collision->name == "capsule";
                    if (capsule)
                        shape = std::make_shared<fcl::Capsuled>(c.radius, c.length);
                    else
                        shape = std::make_shared<fcl::Cylinderd>(c.radius, c.length);
                    record.kind = static_cast<int>(capsule ? ShapeKind::Capsule : ShapeKind::Cylinder);
                    record.dims = Eigen::Vector3d(c.radius, c.length, 0.0);
                    break;
                }
                case urdf::Geometry::SPHERE:
                    shape = std::make_shared<fcl::Sphered>(static_cast<const urdf::Sphere &>(g).radius);
                    record.kind = static_cast<int>(ShapeKind::Sphere);
                    record.dims = Eigen::Vector3d(static_cast<const urdf::Sphere &>(g).radius, 0.0, 0.0);
                    break;
                case urdf::Geometry::MESH:
                {
                    const auto &m = static_cast<const urdf::Mesh &>(g);
                    record.mesh = resolve_mesh(m.filename, base_dir, link->name);
                    record.kind = static_cast<int>(ShapeKind::Mesh);
                    record.dims = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
                    shape = mesh_geometry(record.mesh, record.dims);
                    break;
                }
            }
            Geom geom;
            geom.owner = link->name;
            geom.link = static_cast<int>(l);
            geom.local = to_isometry(collision->origin);
            geom.object = std::make_unique<fcl::CollisionObjectd>(shape);
            geom.classify();
            robot_.push_back(std::move(geom));
            shape_records_.push_back(std::move(record));
        }
    }

    // Self-collision pairs: geometry of different links, not adjacent, not disabled, and not both rigidly
    // attached to the same body (a pair that never moves relative to itself cannot change its verdict).
    std::set<std::pair<std::string, std::string>> disabled;
    for (const auto &p : spec.disabled_pairs)
    {
        std::string a(p.a), b(p.b);
        if (kin_.find_link(a) < 0 || kin_.find_link(b) < 0)
            throw std::runtime_error("SRDF disable_collisions names `" + (kin_.find_link(a) < 0 ? a : b) +
                                     "`, which is not a link of the URDF");
        disabled.insert({a, b});
        disabled.insert({b, a});
    }
    for (std::size_t i = 0; i < robot_.size(); ++i)
        for (std::size_t j = i + 1; j < robot_.size(); ++j)
        {
            int a = robot_[i].link, b = robot_[j].link;
            if (a == b)
                continue;
            if (kin_.link(a).parent == b || kin_.link(b).parent == a)
                continue;
            if (disabled.count({kin_.link(a).name, kin_.link(b).name}))
                continue;
            bool relative_motion = false;
            for (std::size_t q = 0; q < kin_.dof(); ++q)
                relative_motion |= kin_.moved_by(a, q) != kin_.moved_by(b, q);
            if (!relative_motion)
                continue;
            self_pairs_.emplace_back(static_cast<int>(i), static_cast<int>(j));
        }
}

rust::Vec<rust::String> World::joint_names() const
{
    rust::Vec<rust::String> out;
    for (const auto &n : kin_.joint_names()) out.push_back(rust::String(n));
    return out;
}

rust::Vec<double> World::joint_bounds() const
{
    rust::Vec<double> out;
    for (std::size_t j = 0; j < kin_.dof(); ++j)
    {
        out.push_back(kin_.lower(j));
        out.push_back(kin_.upper(j));
    }
    return out;
}

rust::Vec<rust::String> World::link_names() const
{
    rust::Vec<rust::String> out;
    for (std::size_t l = 0; l < kin_.num_links(); ++l) out.push_back(rust::String(kin_.link(l).name));
    return out;
}

rust::Vec<LinkShape> World::link_shapes() const
{
    rust::Vec<LinkShape> out;
    for (std::size_t i = 0; i < robot_.size(); ++i)
    {
        const auto &r = shape_records_[i];
        ShapeSpec spec;
        spec.kind = static_cast<ShapeKind>(r.kind);
        spec.dims = {r.dims.x(), r.dims.y(), r.dims.z()};
        spec.mesh_path = rust::String(r.mesh);
        spec.pose = to_pose(robot_[i].local);
        LinkShape shape;
        shape.link = static_cast<std::size_t>(robot_[i].link);
        shape.shape = spec;
        out.push_back(std::move(shape));
    }
    return out;
}

rust::Vec<double> mesh_triangles(rust::Str path, std::array<double, 3> scale)
{
    return guarded("mesh_triangles",
                   [&]
                   {
                       const auto mesh = load_stl(std::string(path), Eigen::Vector3d(scale[0], scale[1], scale[2]));
                       rust::Vec<double> out;
                       out.reserve(3 * mesh.indices.size());
                       for (int i : mesh.indices)
                           for (int k = 0; k < 3; ++k) out.push_back(mesh.vertices[i][k]);
                       return out;
                   });
}

void World::require_q(std::size_t n) const
{
    if (n != kin_.dof())
        throw std::runtime_error("configuration has " + std::to_string(n) + " values, expected " +
                                 std::to_string(kin_.dof()));
}

void World::require_link(std::size_t link) const
{
    if (link >= kin_.num_links())
        throw std::runtime_error("link index " + std::to_string(link) + " out of range");
}

const std::vector<Eigen::Isometry3d> &World::poses_for(const double *q)
{
    kin_.forward(q, poses_);
    return poses_;
}

void World::fk_all(rust::Slice<const double> q, rust::Slice<double> out)
{
    guarded("World::fk_all",
            [&]
            {
                require_q(q.size());
                if (out.size() != 12 * kin_.num_links())
                    throw std::runtime_error("output buffer must hold 12 values per link");
                kin_.forward(q.data(), poses_);
                for (std::size_t l = 0; l < poses_.size(); ++l)
                {
                    double *o = out.data() + 12 * l;
                    const auto &t = poses_[l];
                    for (int r = 0; r < 3; ++r)
                    {
                        o[r] = t.translation()[r];
                        for (int c = 0; c < 3; ++c) o[3 + 3 * r + c] = t.linear()(r, c);
                    }
                }
            });
}

Pose World::link_pose(rust::Slice<const double> q, std::size_t link)
{
    return guarded("World::link_pose",
                   [&]
                   {
                       require_q(q.size());
                       require_link(link);
                       kin_.forward(q.data(), poses_);
                       return to_pose(poses_[link]);
                   });
}

void World::jacobian(rust::Slice<const double> q, std::size_t link, rust::Slice<double> out)
{
    guarded("World::jacobian",
            [&]
            {
                require_q(q.size());
                require_link(link);
                if (out.size() != 6 * kin_.dof())
                    throw std::runtime_error("Jacobian buffer must hold 6 x dof values");
                kin_.forward(q.data(), poses_);
                Eigen::Map<Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>> j(out.data(), 6,
                                                                                        kin_.dof());
                kin_.jacobian(q.data(), poses_, link, jac_);
                j = jac_;
            });
}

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
                obstacle_allowed_.push_back(
                    static_cast<char>(std::find(object_allowed_.begin(), object_allowed_.end(),
                                                obstacles_.back().owner) != object_allowed_.end()));
            });
}

void World::clear_obstacles()
{
    obstacles_.clear();
    obstacle_allowed_.clear();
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
            });
}

void World::place_object(const Pose &pose)
{
    attached_link_ = -1;
    object_pose_ = to_isometry(pose);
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
            });
}

void World::remove_object()
{
    object_.clear();
    has_object_ = false;
    attached_link_ = -1;
}

void World::update_robot(const double *q)
{
    kin_.forward(q, poses_);
    for (auto &g : robot_)
    {
        g.set_pose(poses_[g.link] * g.local);
    }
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
    auto report = [&](const Geom &a, const Geom &b)
    {
        if (pairs)
            pairs->emplace_back(a.owner, b.owner);
    };
    bool hit = false;
    for (const auto &[i, j] : self_pairs_)
        if (collide(robot_[i], robot_[j]))
        {
            hit = true;
            if (!pairs)
                break;
            report(robot_[i], robot_[j]);
        }
    if (hit)
        return Validity::SelfCollision;
    for (auto &r : robot_)
        for (auto &o : obstacles_)
            if (collide(r, o))
            {
                if (!pairs)
                    return Validity::EnvCollision;
                hit = true;
                report(r, o);
            }
    if (hit)
        return Validity::EnvCollision;
    if (has_object_)
    {
        update_object();
        for (auto &g : object_)
        {
            for (auto &r : robot_)
            {
                if (gripper_[r.link] || r.link == attached_link_)
                    continue;
                if (collide(g, r))
                {
                    if (!pairs)
                        return Validity::ObjectCollision;
                    hit = true;
                    report(g, r);
                }
            }
            for (std::size_t o = 0; o < obstacles_.size(); ++o)
                if (!obstacle_allowed_[o] && collide(g, obstacles_[o]))
                {
                    if (!pairs)
                        return Validity::ObjectCollision;
                    hit = true;
                    report(g, obstacles_[o]);
                }
        }
        if (hit)
            return Validity::ObjectCollision;
    }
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

namespace
{
/// The angle `q + 2 pi k` (k integer) within [lower, upper] nearest `guess`; `q` when no other
/// turn fits the range.
double nearest_turn(double q, double guess, double lower, double upper)
{
    constexpr double turn = 2.0 * 3.14159265358979323846;
    double best = q;
    for (int k = -2; k <= 2; ++k)
    {
        const double c = q + k * turn;
        if (c >= lower && c <= upper && std::abs(c - guess) < std::abs(best - guess))
            best = c;
    }
    return best;
}
}  // namespace

IkResult World::ik(const IkRequest &request)
{
    return guarded(
        "World::ik",
        [&]
        {
            require_link(request.link);
            const std::size_t n = kin_.dof();
            if (!request.initial.empty())
                require_q(request.initial.size());
            const Eigen::Isometry3d target = to_isometry(request.target);
            std::mt19937_64 rng(request.seed);
            Eigen::VectorXd q(n), best_q(n);
            Eigen::Matrix<double, 6, Eigen::Dynamic> jac(6, n);
            Eigen::Matrix<double, 6, 1> err;
            double best = std::numeric_limits<double>::infinity(), best_p = best, best_o = best;
            IkResult out;
            out.found = false;
            const double lambda2 = 1e-4;
            for (std::uint32_t attempt = 0; attempt < std::max<std::uint32_t>(1, request.attempts); ++attempt)
            {
                for (std::size_t j = 0; j < n; ++j)
                {
                    if (attempt == 0 && !request.initial.empty())
                        q[j] = request.initial[j];
                    else
                        q[j] = std::uniform_real_distribution<double>(kin_.lower(j), kin_.upper(j))(rng);
                }
                double ep = 0, eo = 0;
                for (int it = 0; it < 200; ++it)
                {
                    kin_.forward(q.data(), poses_);
                    const auto &t = poses_[request.link];
                    err.head<3>() = target.translation() - t.translation();
                    Eigen::AngleAxisd aa(target.linear() * t.linear().transpose());
                    err.tail<3>() = aa.angle() * aa.axis();
                    ep = err.head<3>().norm();
                    eo = err.tail<3>().norm();
                    if (ep < request.position_tolerance && eo < request.orientation_tolerance)
                        break;
                    kin_.jacobian(q.data(), poses_, request.link, jac);
                    // Damped least squares: dq = J^T (J J^T + lambda^2 I)^-1 e.
                    Eigen::Matrix<double, 6, 6> jjt = jac * jac.transpose();
                    jjt.diagonal().array() += lambda2;
                    Eigen::VectorXd dq = jac.transpose() * jjt.ldlt().solve(err);
                    const double step = dq.norm();
                    if (step > 0.5)
                        dq *= 0.5 / step;
                    q += dq;
                    for (std::size_t j = 0; j < n; ++j) q[j] = std::clamp(q[j], kin_.lower(j), kin_.upper(j));
                }
                const bool converged = ep < request.position_tolerance && eo < request.orientation_tolerance;
                // A joint whose range spans more than 2 pi (UR5: +-2 pi) reaches every angle twice:
                // q and q -+ 2 pi are one pose but lie apart in joint space, where a path between
                // them must sweep a full turn (for the UR5's shoulder lift, through the table).
                // Keep the copy nearest the initial guess, so that a solution found from a random
                // restart is one the guess's configuration can reach.
                if (!request.initial.empty())
                    for (std::size_t j = 0; j < n; ++j)
                        q[j] = nearest_turn(q[j], request.initial[j], kin_.lower(j), kin_.upper(j));
                if (ep + eo < best)
                {
                    best = ep + eo;
                    best_p = ep;
                    best_o = eo;
                    best_q = q;
                }
                if (!converged)
                    continue;
                if (request.collision_free && validity(q.data(), nullptr) != Validity::Valid)
                    continue;
                out.found = true;
                best_q = q;
                best_p = ep;
                best_o = eo;
                break;
            }
            for (std::size_t j = 0; j < n; ++j) out.joints.push_back(best_q[j]);
            out.position_error = best_p;
            out.orientation_error = best_o;
            return out;
        });
}
}  // namespace foliated
