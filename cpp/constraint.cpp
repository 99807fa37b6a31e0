// Eigen 3.4 trips -Wmaybe-uninitialized inside its triangular products (a false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "constraint.h"

#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "foliated/src/ffi.rs.h"
#include "guard.h"
#include "world.h"

namespace foliated
{
namespace
{
constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d isometry_of(const Pose &p)
{
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r(i, j) = p.rotation[3 * i + j];
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    // Re-orthonormalise through a quaternion: the Rust side validates the matrix, this removes rounding.
    t.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
    t.translation() = Eigen::Vector3d(p.translation[0], p.translation[1], p.translation[2]);
    return t;
}

Eigen::Matrix3d skew(const Eigen::Vector3d &v)
{
    Eigen::Matrix3d m;
    m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
    return m;
}

// Below this |w| (a rotation within about 2e-9 rad of pi) the sign of the axis is rounding noise; the
// same as foliated::world::ROTATION_TIE_W (src/world/mod.rs).
constexpr double kTieW = 1e-9;

// Rotation vector (axis * angle, angle in [0, pi]) of a rotation matrix, accurate near the identity.
// The same reading as foliated::world::rotation_vector (the Rust verifier): w >= 0, and within kTieW of
// pi the largest axis component positive (ties to the lower index).
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d &r)
{
    Eigen::Quaterniond q(r);
    if (q.w() < 0.0)
        q.coeffs() *= -1.0;
    Eigen::Vector3d v = q.vec();
    if (q.w() < kTieW)
    {
        int i = 0;
        for (int k = 1; k < 3; ++k)
            if (std::abs(v[k]) > std::abs(v[i]))
                i = k;
        if (v[i] < 0.0)
            v = -v;
    }
    const double s = v.norm();
    if (s < 1e-12)
        return 2.0 * v / q.w();
    return (2.0 * std::atan2(s, q.w()) / s) * v;
}

// Inverse of the left Jacobian of SO(3) at phi: Jl^-1 = I - [phi]x / 2 + c [phi]x^2 with
// c = 1/theta^2 - (1 + cos theta) / (2 theta sin theta), whose series near 0 is 1/12 + theta^2/720.
Eigen::Matrix3d inverse_left_jacobian(const Eigen::Vector3d &phi)
{
    const double theta = phi.norm();
    const Eigen::Matrix3d k = skew(phi);
    double c;
    if (theta < 1e-4)
        c = 1.0 / 12.0 + theta * theta / 720.0;
    else
        c = 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
    return Eigen::Matrix3d::Identity() - 0.5 * k + c * k * k;
}

// The cone's tilt and yaw of a relative rotation (unit quaternion with w >= 0): the same formulas as
// foliated::foliation::constraint::tilt_and_yaw (the Rust model and verifier).
void tilt_and_yaw(const Eigen::Quaterniond &q, double &tilt, double &yaw)
{
    tilt = 2.0 * std::atan2(std::hypot(q.x(), q.y()), std::hypot(q.w(), q.z()));
    yaw = 2.0 * std::atan2(q.z(), q.w());
}

// Whether the Cholesky factor L of J J^T is far enough from singular for its step: (min L_ii / max L_ii)^2
// above 1e-8. It bounds 1 / cond(J J^T) from above (cond >= (max L_ii / min L_ii)^2), so it lets through
// what LLT::rcond() > 1e-8 did and a few worse; it costs m divisions where rcond(), an L1-norm estimate by
// triangular solves, took about a fifth of a projection's time. Newton checks F after every step anyway.
template <typename Llt>
bool well_conditioned(const Llt &llt)
{
    const auto d = llt.matrixLLT().diagonal();
    const double ratio = d.minCoeff() / d.maxCoeff();
    return ratio * ratio > 1e-8;
}

// Below this |e_z x z| the tilt axis is taken as e_x (at theta = 0 every horizontal axis is one).
constexpr double kTiltAxisMin = 1e-12;

}  // namespace

PoseConstraint::PoseConstraint(const Kinematics &kinematics, std::size_t link,
                               const Eigen::Isometry3d &object_in_link, const Eigen::Isometry3d &reference,
                               const std::vector<ConstraintRow> &rows, double tolerance,
                               unsigned int max_iterations, std::vector<ConstraintRow> inequalities)
    : ompl::base::Constraint(static_cast<unsigned int>(kinematics.dof()),
                             static_cast<unsigned int>(rows.size()), tolerance),
      kin_(kinematics),
      link_(link),
      object_in_link_(object_in_link),
      reference_(reference),
      reference_rt_(reference.linear().transpose()),
      rows_(rows),
      inequalities_(std::move(inequalities)),
      chain_(kinematics.chain(link)),
      poses_(kinematics.num_links()),
      errors_q_(kinematics.dof()),
      link_jac_(6, kinematics.dof()),
      f_(rows.size()),
      step_(kinematics.dof()),
      tmp_(rows.size()),
      j_(rows.size(), kinematics.dof()),
      svd_(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(kinematics.dof()),
           Eigen::ComputeThinU | Eigen::ComputeThinV),
      jjt_(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.size())),
      llt_(static_cast<Eigen::Index>(rows.size())),
      continuous_(kinematics.dof(), 0)
{
    for (std::size_t l = 0; l < kinematics.num_links(); ++l)
    {
        const KinLink &k = kinematics.link(l);
        if (k.q_index >= 0 && k.kind == JointKind::Continuous)
            continuous_[static_cast<std::size_t>(k.q_index)] = 1;
    }
    if (rows.empty())
        throw std::invalid_argument(
            "PoseConstraint: every axis is free (no rows); plan in the joint space instead");
    if (link >= kinematics.num_links())
        throw std::invalid_argument("PoseConstraint: link index " + std::to_string(link) + " out of range");
    setMaxIterations(max_iterations);
}

std::shared_ptr<PoseConstraint> PoseConstraint::from_data(const Kinematics &kinematics,
                                                          const ConstraintData &data)
{
    // The rows come classified from Rust (src/foliation/constraint.rs); only their shape is checked.
    auto convert = [](const rust::Vec<RowData> &in, const char *what)
    {
        std::vector<ConstraintRow> out;
        for (const auto &r : in)
        {
            if (r.axis >= static_cast<std::uint32_t>(kAxes) || !std::isfinite(r.band) || r.band < 0.0)
                throw std::invalid_argument(std::string("constraint ") + what + ": axis " +
                                            std::to_string(r.axis) + ", band " + std::to_string(r.band) +
                                            " (expected an axis 0..7 and a finite band >= 0)");
            out.push_back(ConstraintRow{static_cast<int>(r.axis), r.band});
        }
        return out;
    };
    auto rows = convert(data.rows, "row");
    auto inequalities = convert(data.inequalities, "inequality");
    if (rows.size() >= kinematics.dof())
        throw std::invalid_argument("the constraint has " + std::to_string(rows.size()) +
                                    " rows but the robot only " + std::to_string(kinematics.dof()) +
                                    " joints: the manifold would have no dimension");
    if (!(data.tolerance > 0.0))
        throw std::invalid_argument("projection tolerance must be positive");
    if (data.max_iterations == 0)
        throw std::invalid_argument("max_iterations must be positive");
    return std::make_shared<PoseConstraint>(kinematics, data.link, isometry_of(data.object_in_link),
                                            isometry_of(data.reference), rows, data.tolerance,
                                            data.max_iterations, std::move(inequalities));
}

void PoseConstraint::object_pose(const double *q) const
{
    kin_.forward_chain(q, chain_, poses_);
    object_ = poses_[link_] * object_in_link_;
}

void PoseConstraint::errors(const double *q, Errors &out) const
{
    const std::size_t n = kin_.dof();
    if (&out == &err_ && errors_known_ && std::equal(q, q + n, errors_q_.begin()))
        return;  // err_ and the poses are those of q already
    object_pose(q);
    errors_known_ = &out == &err_;
    if (errors_known_)
        std::copy(q, q + n, errors_q_.begin());
    const Eigen::Matrix3d relative = reference_rt_ * object_.linear();
    out.head<3>() = reference_rt_ * (object_.translation() - reference_.translation());
    out.segment<3>(3) = rotation_vector(relative);
    relative_ = Eigen::Quaterniond(relative).normalized();
    if (relative_.w() < 0.0)
        relative_.coeffs() *= -1.0;
    tilt_and_yaw(relative_, out[6], out[7]);
}

void PoseConstraint::function(const Eigen::Ref<const Eigen::VectorXd> &x,
                              Eigen::Ref<Eigen::VectorXd> out) const
{
    errors(x.data(), err_);
    for (std::size_t r = 0; r < rows_.size(); ++r)
    {
        const double e = err_[rows_[r].axis];
        const double b = rows_[r].band;
        out[r] = e > b ? e - b : (e < -b ? e + b : 0.0);
    }
}

void PoseConstraint::jacobian(const Eigen::Ref<const Eigen::VectorXd> &x,
                              Eigen::Ref<Eigen::MatrixXd> out) const
{
    errors(x.data(), err_);  // also computes poses_ for x
    kin_.jacobian(x.data(), poses_, link_, link_jac_);
    const Eigen::Vector3d r = poses_[link_].linear() * object_in_link_.translation();
    const Eigen::Matrix3d orient =
        inverse_left_jacobian(err_.segment<3>(3)) * reference_rt_;  // Jl^-1 R_ref^T
    const Eigen::Index n = static_cast<Eigen::Index>(kin_.dof());
    for (std::size_t row = 0; row < rows_.size(); ++row)
    {
        const int a = rows_[row].axis;
        const Eigen::Index i = static_cast<Eigen::Index>(row);
        if (a < 3)
        {
            // Row a of J_p = R_ref^T (J_v - [r]x J_w); [r]x J_w column j = r x J_w,j.
            const Eigen::RowVector3d m = reference_rt_.row(a);
            for (Eigen::Index j = 0; j < n; ++j)
                out(i, j) = m.dot(link_jac_.block<3, 1>(0, j) - r.cross(link_jac_.block<3, 1>(3, j)));
        }
        else
        {
            Eigen::RowVector3d m;
            if (a < 6)
                m = orient.row(a - 3);  // row of J_o = Jl^-1(e_o) R_ref^T J_w
            else
            {
                const double w = relative_.w(), qx = relative_.x(), qy = relative_.y(), qz = relative_.z();
                Eigen::Vector3d g;
                if (a == 6)
                {
                    // The tilt axis a = (e_z x z) / |e_z x z| with z = R_ref^T R e_z.
                    const Eigen::Vector3d z = relative_.toRotationMatrix().col(2);
                    g = Eigen::Vector3d(-z.y(), z.x(), 0.0);
                    const double s = g.norm();
                    g = s > kTiltAxisMin ? Eigen::Vector3d(g / s) : Eigen::Vector3d::UnitX();
                }
                else
                {
                    // d psi / d omega for psi = 2 atan2(z, w), q' = (0, omega) q / 2 (omega in the reference
                    // frame).
                    const double d = std::max(w * w + qz * qz, 1e-300);
                    g = Eigen::Vector3d(w * qy + qx * qz, qy * qz - w * qx, w * w + qz * qz) / d;
                }
                m = g.transpose() * reference_rt_;
            }
            for (Eigen::Index j = 0; j < n; ++j) out(i, j) = m.dot(link_jac_.block<3, 1>(3, j));
        }
    }
}

bool PoseConstraint::project(Eigen::Ref<Eigen::VectorXd> x) const
{
    const double tol2 = tolerance_ * tolerance_;
    function(x, f_);
    double norm2 = f_.squaredNorm();
    unsigned int iter = 0;
    while (!(norm2 <= tol2) && iter++ < maxIterations_)  // a NaN never counts as converged
    {
        jacobian(x, j_);
        // Minimum-norm Newton step J^+ F: by Cholesky of J J^T when it is well conditioned, else by SVD.
        jjt_.noalias() = j_ * j_.transpose();
        llt_.compute(jjt_);
        if (llt_.info() == Eigen::Success && well_conditioned(llt_))
        {
            tmp_ = llt_.solve(f_);
            step_.noalias() = j_.transpose() * tmp_;
        }
        else
        {
            svd_.compute(j_);
            tmp_.noalias() = svd_.matrixU().transpose() * f_;
            const auto &s = svd_.singularValues();
            const double cutoff = s.size() > 0 ? s[0] * 1e-12 : 0.0;
            for (Eigen::Index i = 0; i < tmp_.size(); ++i) tmp_[i] = s[i] > cutoff ? tmp_[i] / s[i] : 0.0;
            step_.noalias() = svd_.matrixV() * tmp_;
        }
        x -= step_;
        if (!x.allFinite())
            return false;
        function(x, f_);
        norm2 = f_.squaredNorm();
    }
    if (!(norm2 <= tol2) || !x.allFinite() || !within_inequalities(x.data()))
        return false;
    for (std::size_t j = 0; j < continuous_.size(); ++j)
        if (continuous_[j] && std::abs(x[static_cast<Eigen::Index>(j)]) > kPi)
            x[static_cast<Eigen::Index>(j)] = std::remainder(x[static_cast<Eigen::Index>(j)], 2.0 * kPi);
    return true;
}

bool PoseConstraint::project(ompl::base::State *state) const
{
    return project(*state->as<ompl::base::ConstrainedStateSpace::StateType>());
}

double PoseConstraint::distance(const Eigen::Ref<const Eigen::VectorXd> &x) const
{
    function(x, f_);
    return f_.norm();
}

bool PoseConstraint::isSatisfied(const Eigen::Ref<const Eigen::VectorXd> &x) const
{
    function(x, f_);
    return f_.allFinite() && f_.squaredNorm() <= tolerance_ * tolerance_ && within_inequalities(x.data());
}

bool PoseConstraint::within_inequalities(const double *q) const
{
    if (inequalities_.empty())
        return true;
    errors(q, err_);
    for (const auto &r : inequalities_)
        if (!(std::abs(err_[r.axis]) <= r.band))
            return false;
    return true;
}

double PoseConstraint::violation(const double *q) const
{
    const Eigen::Map<const Eigen::VectorXd> x(q, static_cast<Eigen::Index>(kin_.dof()));
    function(x, f_);
    if (!f_.allFinite())
        return std::numeric_limits<double>::infinity();
    double sum = f_.squaredNorm();
    if (!inequalities_.empty())
    {
        errors(q, err_);
        for (const auto &r : inequalities_)
        {
            const double excess = std::max(0.0, std::abs(err_[r.axis]) - r.band);
            sum += excess * excess;
        }
    }
    return std::sqrt(sum);
}

bool PoseConstraint::full_rank(const double *q) const
{
    const Eigen::Map<const Eigen::VectorXd> x(q, static_cast<Eigen::Index>(kin_.dof()));
    jacobian(x, j_);
    // AtlasChart's constructor only asks FullPivLU whether J is surjective, with a threshold relative to J's
    // largest pivot, so a Jacobian that is zero up to rounding passes. Require an absolute margin too: the
    // smallest singular value of J (m or rad per rad) must exceed kMinSingularValue.
    svd_.compute(j_);
    const auto &s = svd_.singularValues();
    return j_.fullPivLu().isSurjective() && s.size() == static_cast<Eigen::Index>(rows_.size()) &&
           s.minCoeff() > kMinSingularValue;
}

void constraint_evaluate(const World &world, const ConstraintData &data, rust::Slice<const double> q,
                         rust::Slice<double> values, rust::Slice<double> jacobian)
{
    guarded("constraint_evaluate",
            [&]
            {
                const auto &kin = world.kinematics();
                const auto c = PoseConstraint::from_data(kin, data);
                const std::size_t n = kin.dof(), m = c->getCoDimension();
                if (q.size() != n)
                    throw std::invalid_argument("configuration has " + std::to_string(q.size()) +
                                                " values, expected " + std::to_string(n));
                if (values.size() != m || jacobian.size() != m * n)
                    throw std::invalid_argument("output buffers must hold codim and codim x dof values");
                const Eigen::Map<const Eigen::VectorXd> x(q.data(), static_cast<Eigen::Index>(n));
                Eigen::Map<Eigen::VectorXd> f(values.data(), static_cast<Eigen::Index>(m));
                Eigen::MatrixXd j(m, n);
                c->function(x, f);
                c->jacobian(x, j);
                Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
                    jacobian.data(), static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(n)) = j;
            });
}

void constraint_project(const World &world, const ConstraintData &data, rust::Slice<double> q,
                        rust::Slice<std::uint8_t> ok)
{
    guarded(
        "constraint_project",
        [&]
        {
            const auto &kin = world.kinematics();
            const auto c = PoseConstraint::from_data(kin, data);
            const std::size_t n = kin.dof();
            if (q.size() != ok.size() * n)
                throw std::invalid_argument("configurations buffer must hold dof values per entry of `ok`");
            for (std::size_t i = 0; i < ok.size(); ++i)
            {
                Eigen::Map<Eigen::VectorXd> x(q.data() + i * n, static_cast<Eigen::Index>(n));
                ok[i] = c->project(x) ? 1 : 0;
            }
        });
}
}  // namespace foliated
