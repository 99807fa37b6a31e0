// The pose constraint of a grasp manifold (paper Sec. III-A, "Constraint semantics" in DESIGN.md): the
// pose of the held object, x(q) = FK(q, link) * T_object_in_link, compared with a reference pose per axis.
#pragma once

#include <ompl/base/Constraint.h>
#include <rust/cxx.h>

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <array>
#include <cstddef>
#include <vector>

#include "kinematics.h"

namespace foliated
{
struct ConstraintData;
class World;

/// One constrained row of F(q).
struct ConstraintRow
{
    int axis = 0;  // 0..2 position x, y, z (reference frame); 3..5 rotation-vector x, y, z; 6 tilt; 7 yaw
    double band = 0.0;  // half-width of the dead zone; 0 = equality row
};

/// \brief Pose constraint with per-axis tolerances, as an ompl::base::Constraint.
///
/// Errors, in the reference frame:
///   e_p = R_ref^T (p(q) - p_ref)                  position of the object frame
///   e_o = log(R_ref^T R(q))                       rotation vector
///   theta = 2 atan2(|(x, y)|, |(w, z)|)           tilt of the object's z axis from the reference's (the
///   cone) psi = 2 atan2(z, w), w >= 0                   yaw: twist about z of R_ref^T R = R_swing R_z(psi)
/// with (w, x, y, z) the unit quaternion of R_ref^T R(q) (foliated::foliation::constraint::tilt_and_yaw).
/// The rows come classified from Rust (src/foliation/constraint.rs, the one definition of the axis rules):
/// each is an axis and a band t; a row is F = e for t = 0 and a dead-zone row otherwise (F = 0 inside
/// [-t, t], e -/+ t outside); the co-dimension is the number of rows. Inequalities (the bands of an
/// over-constrained manifold moved out of F) are checked beside F by project() and isSatisfied().
///
/// Jacobian (analytic, from the link's geometric Jacobian [J_v; J_w] at the link origin, root frame):
///   J_p = R_ref^T (J_v - [R_link t_obj]x J_w)
///   J_o = Jl^-1(e_o) R_ref^T J_w                  Jl^-1: inverse left Jacobian of SO(3)
///   J_theta = a^T R_ref^T J_w                     a = (e_z x z) / |e_z x z|, z = R_ref^T R e_z (the tilt
///   axis;
///                                                 e_x at theta = 0, where every horizontal axis is one)
///   J_psi = g^T R_ref^T J_w                       g = (wy + xz, yz - wx, w^2 + z^2) / (w^2 + z^2)
/// Inside a dead band the row of F is locally constant, but jacobian() still returns the row of the un-banded
/// error e. This is deliberate: OMPL's AtlasChart computes the tangent space as the kernel of the Jacobian
/// and throws ("Cannot compute full-rank tangent space") when its rank is below the co-dimension, and Newton
/// steps stay unchanged because a zero row of F contributes a zero right-hand side. The manifold is thereby
/// treated as having dimension n - rows everywhere, which is exact at the band edges and conservative inside.
///
/// Allocation-free after construction (FK poses, Jacobian and SVD work buffers are sized here); not
/// thread-safe: one constraint per planning thread. project() is OMPL's Newton iteration x -= J^+ F(x) with
/// the minimum-norm step, computed as J^T (J J^T)^-1 F through a Cholesky factorisation when J J^T is well
/// conditioned (the same step as the SVD pseudo-inverse for a full-rank J, several times cheaper) and through
/// the SVD otherwise, with an early exit on non-finite values. A converged projection maps continuous joints
/// back into [-pi, pi] (the same configuration; the joint space's bounds are [-pi, pi] for them).
class PoseConstraint : public ompl::base::Constraint
{
public:
    /// `tolerance` is OMPL's projection tolerance on |F| (row units), `max_iterations` its Newton limit.
    PoseConstraint(const Kinematics &kinematics, std::size_t link, const Eigen::Isometry3d &object_in_link,
                   const Eigen::Isometry3d &reference, const std::vector<ConstraintRow> &rows,
                   double tolerance, unsigned int max_iterations,
                   std::vector<ConstraintRow> inequalities = {});

    /// Builds the constraint from the bridge's description (throws std::runtime_error on a bad one).
    static std::shared_ptr<PoseConstraint> from_data(const Kinematics &kinematics,
                                                     const ConstraintData &data);

    using ompl::base::Constraint::distance;
    using ompl::base::Constraint::function;
    using ompl::base::Constraint::isSatisfied;
    using ompl::base::Constraint::jacobian;

    void function(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::VectorXd> out) const override;
    void jacobian(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::MatrixXd> out) const override;
    bool project(Eigen::Ref<Eigen::VectorXd> x) const override;
    bool project(ompl::base::State *state) const override;
    double distance(const Eigen::Ref<const Eigen::VectorXd> &x) const override;
    bool isSatisfied(const Eigen::Ref<const Eigen::VectorXd> &x) const override;

    /// Number of quantities a row can bound: e_p (3), e_o (3), tilt, yaw
    /// (foliated::foliation::constraint::AXES).
    static constexpr int kAxes = 8;
    using Errors = Eigen::Matrix<double, kAxes, 1>;
    /// The raw errors at q: e_p, e_o, then the cone's tilt and yaw.
    void errors(const double *q, Errors &out) const;
    /// |F(q)|, the distance OMPL compares with the tolerance.
    double violation(const double *q) const;
    /// Smallest singular value of the Jacobian for which full_rank() holds.
    static constexpr double kMinSingularValue = 1e-6;
    /// Whether the Jacobian at q has full row rank with its smallest singular value above kMinSingularValue
    /// (an atlas chart can be built there).
    bool full_rank(const double *q) const;
    const std::vector<ConstraintRow> &rows() const { return rows_; }
    /// Whether q is within every inequality (see split_inequalities).
    bool within_inequalities(const double *q) const;

private:
    void object_pose(const double *q) const;

    const Kinematics &kin_;
    const std::size_t link_;
    const Eigen::Isometry3d object_in_link_;
    const Eigen::Isometry3d reference_;
    const Eigen::Matrix3d reference_rt_;  // R_ref^T
    const std::vector<ConstraintRow> rows_;
    const std::vector<ConstraintRow> inequalities_;

    // Work buffers, sized in the constructor.
    const std::vector<std::size_t> chain_;          // the links from the root to link_ (Kinematics::chain)
    mutable std::vector<Eigen::Isometry3d> poses_;  // the poses of chain_'s links
    // The configuration err_, poses_, object_ and relative_ are of, when errors_known_: Constraint::project
    // asks F and J at the same x in turn, so errors() computes the kinematics once per x.
    mutable std::vector<double> errors_q_;
    mutable bool errors_known_ = false;
    mutable Eigen::Matrix<double, 6, Eigen::Dynamic> link_jac_;
    mutable Eigen::Isometry3d object_;
    mutable Errors err_;
    mutable Eigen::Quaterniond relative_;  // R_ref^T R(q) with w >= 0, from errors()
    mutable Eigen::VectorXd f_;
    mutable Eigen::VectorXd step_;
    mutable Eigen::VectorXd tmp_;
    mutable Eigen::MatrixXd j_;
    mutable Eigen::JacobiSVD<Eigen::MatrixXd> svd_;
    using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
    mutable Small jjt_;
    mutable Eigen::LLT<Small> llt_;
    std::vector<char> continuous_;  // per joint: continuous (periodic) joint
};

// Bridged entry points (src/ffi.rs), for tests and benchmarks of the constraint alone.

/// Number of rows of the constraint (its co-dimension) for a robot of `dof` joints.
/// F(q) into `values` (codim) and its Jacobian into `jacobian` (codim x dof, row-major).
void constraint_evaluate(const World &world, const ConstraintData &data, rust::Slice<const double> q,
                         rust::Slice<double> values, rust::Slice<double> jacobian);
/// Projects each configuration of `q` (stride dof) in place; `ok[i]` = 1 when projection i converged.
void constraint_project(const World &world, const ConstraintData &data, rust::Slice<double> q,
                        rust::Slice<std::uint8_t> ok);
}  // namespace foliated
