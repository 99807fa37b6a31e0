// A world = robot (kinematics + collision geometry from URDF) + static scene + at most one manipulated
// object, placed in the scene or held by a link. One World per thread: queries reuse internal buffers.
// Defined in world.cpp (construction, kinematics), world_collision.cpp (obstacles, object, validity checks)
// and world_ik.cpp (inverse kinematics); world_internal.h holds what they share.
#pragma once

#include <fcl/narrowphase/collision_object.h>
#include <rust/cxx.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "kinematics.h"

namespace foliated
{
struct RobotSpec;
struct ShapeSpec;
struct Pose;
struct CheckReport;
struct IkRequest;
struct IkResult;
struct LinkShape;
enum class Validity : std::uint8_t;

/// One collision shape with its owner (a link, the scene or the manipulated object).
struct Geom
{
    std::string owner;                                        // link, obstacle or object name (for reports)
    int link = -1;                                            // link index for robot geometry, -1 otherwise
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();  // pose in the owner's frame
    std::unique_ptr<fcl::CollisionObjectd> object;
    // Spheres and capsules take an exact segment-distance test instead of FCL's GJK: radius >= 0
    // marks them, and p0/p1 are the world end points of the core segment (equal for a sphere).
    double radius = -1.0;
    double half_length = 0.0;
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), p1 = Eigen::Vector3d::Zero();
    Eigen::AlignedBox3d box;  // world-frame bounding box

    /// Reads the shape kind from the FCL geometry (call once after `object` is set).
    void classify();
    /// Moves the geometry to `pose` (world frame of this shape) and refreshes its bounding box.
    void set_pose(const Eigen::Isometry3d &pose);
};

class World
{
public:
    explicit World(const RobotSpec &spec);
    World(const RobotSpec &spec, const urdf::ModelInterface &model);

    std::size_t dof() const { return kin_.dof(); }
    rust::Vec<rust::String> joint_names() const;
    rust::Vec<double> joint_bounds() const;
    rust::Vec<rust::String> link_names() const;
    /// The robot's collision shapes as loaded (capsule convention applied, mesh paths resolved), each
    /// in its link's frame: what pictures draw.
    rust::Vec<LinkShape> link_shapes() const;

    void fk_all(rust::Slice<const double> q, rust::Slice<double> out);
    Pose link_pose(rust::Slice<const double> q, std::size_t link);
    void jacobian(rust::Slice<const double> q, std::size_t link, rust::Slice<double> out);

    void add_obstacle(rust::Str name, const ShapeSpec &shape);
    void clear_obstacles();
    void set_object(rust::Str name, rust::Slice<const ShapeSpec> shapes,
                    rust::Slice<const rust::String> allowed);
    void place_object(const Pose &pose);
    void attach_object(std::size_t link, const Pose &object_in_link);
    void remove_object();

    Validity check(rust::Slice<const double> q);
    CheckReport check_report(rust::Slice<const double> q);
    IkResult ik(const IkRequest &request);

    // For C++ callers (the manifold planner): the same operations on raw pointers, no checks.
    const Kinematics &kinematics() const { return kin_; }
    const std::vector<Eigen::Isometry3d> &poses_for(const double *q);
    Validity validity(const double *q, std::vector<std::pair<std::string, std::string>> *pairs);

private:
    void update_robot(const double *q);
    void update_object();
    bool collide(Geom &a, Geom &b) const;
    /// Whether a shape of the object touches a robot shape of `geoms` (gripper links and the holding link
    /// excepted) or an obstacle it may not touch; collects the pairs when `pairs` is given.
    bool object_hits(const std::vector<std::size_t> &geoms, bool obstacles,
                     std::vector<std::pair<std::string, std::string>> *pairs);
    void forget_cached_verdicts();
    void require_q(std::size_t n) const;
    void require_link(std::size_t link) const;

    Kinematics kin_;
    std::vector<Eigen::Isometry3d> poses_;
    Eigen::Matrix<double, 6, Eigen::Dynamic> jac_;  // Jacobian buffer, sized once
    std::vector<Geom> robot_;                       // robot collision geometry
    // Indices into robot_ of the geometry no group joint moves (placed once, in the constructor) and of the
    // rest (placed by update_robot).
    std::vector<std::size_t> static_geoms_, moving_geoms_, all_geoms_;
    // Verdicts that no configuration changes, cached for validity() until the scene or the object changes:
    // whether a static robot shape touches an obstacle, and whether the placed (not held) object touches
    // an obstacle or a static robot shape. -1 = not known yet.
    int static_env_hit_ = -1;
    int placed_object_hit_ = -1;
    /// What `link_shapes` reports, one per entry of robot_: kind (ShapeKind), dims, mesh file.
    struct ShapeRecord
    {
        int kind = 0;
        Eigen::Vector3d dims = Eigen::Vector3d::Zero();
        std::string mesh;
    };
    std::vector<ShapeRecord> shape_records_;
    std::vector<std::pair<int, int>> self_pairs_;  // indices into robot_ checked for self-collision
    std::vector<char> gripper_;                    // per link: may touch the object
    std::vector<Geom> obstacles_;
    std::vector<Geom> object_;
    std::string object_name_;
    std::vector<std::string> object_allowed_;
    std::vector<char> obstacle_allowed_;  // per obstacle: may touch the object
    int attached_link_ = -1;
    Eigen::Isometry3d object_pose_ = Eigen::Isometry3d::Identity();  // placed pose or object-in-link
    bool has_object_ = false;
};

std::unique_ptr<World> new_world(const RobotSpec &spec);
/// The triangles of an STL file times `scale`: 9 numbers (three vertices) per triangle, for pictures.
rust::Vec<double> mesh_triangles(rust::Str path, std::array<double, 3> scale);
}  // namespace foliated
