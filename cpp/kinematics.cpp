#include "kinematics.h"

#include <urdf_model/model.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>

namespace foliated
{
namespace
{
Eigen::Isometry3d to_isometry(const urdf::Pose &p)
{
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() =
        Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
    t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
    return t;
}

// Motion of a joint of `kind` about/along the unit `axis` by `value`.
Eigen::Isometry3d joint_motion(JointKind kind, const Eigen::Vector3d &axis, double value)
{
    Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
    if (kind == JointKind::Prismatic)
        m.translation() = axis * value;
    else if (kind != JointKind::Fixed)
        m.linear() = Eigen::AngleAxisd(value, axis).toRotationMatrix();
    return m;
}

// The pose of link k from its parent's: parent * origin * motion(q), with 3x3 blocks multiplied in place
// (Eigen's Isometry3d product goes through 4x4 blocks) and a revolute joint about a coordinate axis applied
// as a turn of two columns. The same values as forward() by products, to rounding.
void child_pose(const Eigen::Isometry3d &parent, const KinLink &k, const double *q, Eigen::Isometry3d &out)
{
    const Eigen::Matrix3d rp = parent.linear();
    const Eigen::Matrix3d ro = k.origin.linear();
    Eigen::Matrix3d r;
    r.noalias() = rp * ro;
    Eigen::Vector3d t = parent.translation();
    t.noalias() += rp * k.origin.translation();
    if (k.q_index >= 0)
    {
        const double v = q[k.q_index];
        if (k.kind == JointKind::Prismatic)
            t.noalias() += r * (k.axis * v);
        else if (k.unit_axis >= 0)
        {
            // R R_axis(v): the two columns other than the axis turn by v (right-handed about +axis).
            const double s = std::sin(k.axis_sign * v), c = std::cos(k.axis_sign * v);
            const int a = (k.unit_axis + 1) % 3, b = (k.unit_axis + 2) % 3;
            const Eigen::Vector3d ca = r.col(a), cb = r.col(b);
            r.col(a) = c * ca + s * cb;
            r.col(b) = c * cb - s * ca;
        }
        else
            r = r * Eigen::AngleAxisd(v, k.axis).toRotationMatrix();
    }
    out.linear() = r;
    out.translation() = t;
    out.makeAffine();
}
}  // namespace

Kinematics::Kinematics(const urdf::ModelInterface &model, const std::vector<std::string> &group,
                       const std::map<std::string, double> &fixed)
{
    auto root = model.getRoot();
    if (!root)
        throw std::runtime_error("URDF has no root link");
    // Breadth-first from the root so that parents come before children.
    std::deque<std::pair<urdf::LinkConstSharedPtr, int>> queue{{root, -1}};
    std::map<std::string, int> joint_child;
    while (!queue.empty())
    {
        auto [link, parent] = queue.front();
        queue.pop_front();
        KinLink k;
        k.name = link->name;
        k.parent = parent;
        if (auto joint = link->parent_joint)
        {
            k.joint_name = joint->name;
            k.origin = to_isometry(joint->parent_to_joint_origin_transform);
            Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
            switch (joint->type)
            {
                case urdf::Joint::REVOLUTE:
                    k.kind = JointKind::Revolute;
                    break;
                case urdf::Joint::CONTINUOUS:
                    k.kind = JointKind::Continuous;
                    break;
                case urdf::Joint::PRISMATIC:
                    k.kind = JointKind::Prismatic;
                    break;
                case urdf::Joint::FIXED:
                    k.kind = JointKind::Fixed;
                    break;
                default:
                    throw std::runtime_error("joint `" + joint->name +
                                             "`: type not supported (expected revolute, continuous, "
                                             "prismatic or fixed)");
            }
            if (k.kind != JointKind::Fixed)
            {
                if (axis.norm() < 1e-12)
                    throw std::runtime_error("joint `" + joint->name + "`: zero axis");
                k.axis = axis.normalized();
                for (int c = 0; c < 3; ++c)
                    if (std::abs(std::abs(k.axis[c]) - 1.0) < 1e-15)
                    {
                        k.unit_axis = c;
                        k.axis_sign = k.axis[c] > 0.0 ? 1.0 : -1.0;
                        k.axis = Eigen::Vector3d::Zero();
                        k.axis[c] = k.axis_sign;
                    }
            }
            joint_child[joint->name] = static_cast<int>(links_.size());
        }
        int self = static_cast<int>(links_.size());
        links_.push_back(k);
        for (const auto &child : link->child_links) queue.emplace_back(child, self);
    }

    // Joints of the group get configuration indices; other movable joints are frozen at their value.
    for (std::size_t j = 0; j < group.size(); ++j)
    {
        auto it = joint_child.find(group[j]);
        if (it == joint_child.end())
            throw std::runtime_error("planning group joint `" + group[j] + "` is not a joint of the URDF");
        KinLink &k = links_[it->second];
        if (k.kind == JointKind::Fixed)
            throw std::runtime_error("planning group joint `" + group[j] +
                                     "` is fixed (expected a movable joint)");
        if (k.q_index >= 0)
            throw std::runtime_error("planning group joint `" + group[j] + "` is listed twice");
        k.q_index = static_cast<int>(j);
        q_links_.push_back(it->second);
        joint_names_.push_back(group[j]);
        auto joint = model.getJoint(group[j]);
        if (k.kind == JointKind::Continuous || !joint->limits)
        {
            lower_.push_back(-M_PI);
            upper_.push_back(M_PI);
        }
        else
        {
            if (!(joint->limits->lower < joint->limits->upper))
                throw std::runtime_error("joint `" + group[j] + "`: <limit> lower must be below upper");
            lower_.push_back(joint->limits->lower);
            upper_.push_back(joint->limits->upper);
        }
    }
    for (const auto &[name, value] : fixed)
        if (joint_child.find(name) == joint_child.end())
            throw std::runtime_error("fixed joint value given for `" + name +
                                     "`, which is not a joint of the URDF");
    for (auto &k : links_)
    {
        if (k.q_index >= 0 || k.kind == JointKind::Fixed || k.parent < 0)
            continue;
        auto it = fixed.find(k.joint_name);
        double value = it == fixed.end() ? 0.0 : it->second;
        k.origin = k.origin * joint_motion(k.kind, k.axis, value);
        k.kind = JointKind::Fixed;
    }

    const std::size_t n = dof();
    ancestors_.assign(links_.size() * n, 0);
    moving_.assign(links_.size(), 0);
    for (std::size_t l = 0; l < links_.size(); ++l)
    {
        for (int a = static_cast<int>(l); a >= 0; a = links_[a].parent)
            if (links_[a].q_index >= 0)
            {
                ancestors_[l * n + links_[a].q_index] = 1;
                moving_[l] = 1;
            }
    }
    static_poses_.assign(links_.size(), Eigen::Isometry3d::Identity());
    for (std::size_t l = 1; l < links_.size(); ++l)
    {
        if (moving_[l])
            moving_links_.push_back(l);
        else
            static_poses_[l] = static_poses_[static_cast<std::size_t>(links_[l].parent)] * links_[l].origin;
    }
}

int Kinematics::find_link(const std::string &name) const
{
    for (std::size_t i = 0; i < links_.size(); ++i)
        if (links_[i].name == name)
            return static_cast<int>(i);
    return -1;
}

void Kinematics::forward(const double *q, std::vector<Eigen::Isometry3d> &out) const
{
    out.resize(links_.size());
    std::copy(static_poses_.begin(), static_poses_.end(), out.begin());
    for (const std::size_t i : moving_links_) child_pose(out[links_[i].parent], links_[i], q, out[i]);
}

std::vector<std::size_t> Kinematics::chain(std::size_t l) const
{
    std::vector<std::size_t> c;
    for (int i = static_cast<int>(l); i >= 0; i = links_[static_cast<std::size_t>(i)].parent)
        c.push_back(static_cast<std::size_t>(i));
    std::reverse(c.begin(), c.end());
    return c;
}

void Kinematics::forward_chain(const double *q, const std::vector<std::size_t> &chain,
                               std::vector<Eigen::Isometry3d> &out) const
{
    out.resize(links_.size());
    for (const std::size_t i : chain)
    {
        if (moving_[i])
            child_pose(out[links_[i].parent], links_[i], q, out[i]);
        else
            out[i] = static_poses_[i];
    }
}

void Kinematics::jacobian(const double * /*q*/, const std::vector<Eigen::Isometry3d> &poses, std::size_t l,
                          Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> out) const
{
    out.setZero();
    const Eigen::Vector3d p = poses[l].translation();
    for (std::size_t j = 0; j < dof(); ++j)
    {
        if (!moved_by(l, j))
            continue;
        const KinLink &k = links_[q_links_[j]];
        // The child link's frame is the joint frame moved by the joint: a rotation about the axis keeps the
        // axis and the origin, a translation along it keeps the axis, so both read from the child's pose.
        const Eigen::Isometry3d &child = poses[q_links_[j]];
        const Eigen::Vector3d z = child.linear() * k.axis;
        if (k.kind == JointKind::Prismatic)
            out.block<3, 1>(0, j) = z;
        else
        {
            out.block<3, 1>(0, j) = z.cross(p - child.translation());
            out.block<3, 1>(3, j) = z;
        }
    }
}
}  // namespace foliated
