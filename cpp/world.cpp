// The World built from a robot spec (URDF links, collision shapes, self-collision pairs) and its
// kinematics (joints, links, FK, Jacobians). Collision checks: world_collision.cpp; IK: world_ik.cpp.
#include "world.h"

#include <console_bridge/console.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <urdf_parser/urdf_parser.h>

#include <filesystem>
#include <mutex>
#include <set>

#include "foliated/src/ffi.rs.h"
#include "guard.h"
#include "stl.h"
#include "world_internal.h"

namespace foliated
{
namespace
{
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

    // The shapes no group joint moves are placed once, here; update_robot places the others.
    std::vector<Eigen::Isometry3d> rest;
    const std::vector<double> zero(kin_.dof(), 0.0);
    kin_.forward(zero.data(), rest);
    for (std::size_t i = 0; i < robot_.size(); ++i)
    {
        all_geoms_.push_back(i);
        if (kin_.is_moving(static_cast<std::size_t>(robot_[i].link)))
            moving_geoms_.push_back(i);
        else
        {
            static_geoms_.push_back(i);
            robot_[i].set_pose(rest[static_cast<std::size_t>(robot_[i].link)] * robot_[i].local);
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
                       const auto mesh =
                           load_stl(std::string(path), Eigen::Vector3d(scale[0], scale[1], scale[2]));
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
}  // namespace foliated
