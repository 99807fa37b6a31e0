// The robot's kinematic tree, read from URDF by urdfdom: forward kinematics of every link and the
// geometric Jacobian of any link, for the joints of one planning group (all other joints held fixed).
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace urdf
{
class ModelInterface;
}

namespace foliated
{
enum class JointKind
{
    Fixed,
    Revolute,
    Continuous,
    Prismatic,
};

/// One link of the tree with the joint that connects it to its parent.
struct KinLink
{
    std::string name;
    int parent = -1;                    // index of the parent link, -1 for the root
    JointKind kind = JointKind::Fixed;  // kind of the parent joint once fixed values apply
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // parent link -> joint frame
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           // joint axis in the joint frame
    int q_index = -1;  // index into the group configuration, -1 if none
    std::string joint_name;
    // The axis as a coordinate axis of the joint frame when it is one (0, 1, 2 = x, y, z; -1 otherwise) and
    // its sign: forward() then turns two columns instead of building and multiplying a rotation matrix.
    int unit_axis = -1;
    double axis_sign = 1.0;
};

/// Kinematics of a tree with `dof()` actuated joints. Links are stored parents first.
class Kinematics
{
public:
    /// Builds the tree. `group` names the actuated joints in configuration order; `fixed` gives values for
    /// joints outside the group (others are held at 0). Throws std::runtime_error naming a bad joint.
    Kinematics(const urdf::ModelInterface &model, const std::vector<std::string> &group,
               const std::map<std::string, double> &fixed);

    std::size_t dof() const { return q_links_.size(); }
    std::size_t num_links() const { return links_.size(); }
    const KinLink &link(std::size_t i) const { return links_[i]; }
    /// Index of the link called `name`, or -1.
    int find_link(const std::string &name) const;
    const std::vector<std::string> &joint_names() const { return joint_names_; }
    double lower(std::size_t j) const { return lower_[j]; }
    double upper(std::size_t j) const { return upper_[j]; }
    /// Whether link `l` moves when joint `j` of the group moves.
    bool moved_by(std::size_t l, std::size_t j) const { return ancestors_[l * dof() + j]; }
    /// Whether any group joint moves link `l`.
    bool is_moving(std::size_t l) const { return moving_[l]; }

    /// Computes the pose of every link in the root frame into `out` (size num_links()). Allocation free.
    void forward(const double *q, std::vector<Eigen::Isometry3d> &out) const;
    /// The links from the root to link `l` (both included), parents first: what forward_chain() computes.
    std::vector<std::size_t> chain(std::size_t l) const;
    /// forward() for the links of `chain` (from chain(l)) only: their poses into `out` (size num_links()),
    /// the same values as forward() gives them; the other entries are left as they are. Enough for the pose
    /// and the Jacobian of link l. Allocation free once `out` is sized.
    void forward_chain(const double *q, const std::vector<std::size_t> &chain,
                       std::vector<Eigen::Isometry3d> &out) const;
    /// Geometric Jacobian (6 x dof, rows: linear velocity of the link origin, then angular velocity, both in
    /// the root frame) of link `l`, from link poses computed by forward() for the same q.
    void jacobian(const double *q, const std::vector<Eigen::Isometry3d> &poses, std::size_t l,
                  Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> out) const;

private:
    std::vector<KinLink> links_;
    std::vector<int> q_links_;  // for group joint j, the index of its child link
    std::vector<std::string> joint_names_;
    std::vector<double> lower_, upper_;
    std::vector<char> ancestors_;  // num_links x dof
    std::vector<char> moving_;
    // The poses of the links no group joint moves (constant: the other joints are frozen), identity for the
    // others; and the moving links, parents first. forward() copies the first and computes only the second.
    std::vector<Eigen::Isometry3d> static_poses_;
    std::vector<std::size_t> moving_links_;
};
}  // namespace foliated
