// Inverse kinematics: damped least squares from the initial guess, then from random restarts, keeping
// each joint's turn nearest the guess.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "foliated/src/ffi.rs.h"
#include "guard.h"
#include "world.h"
#include "world_internal.h"

namespace foliated
{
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
