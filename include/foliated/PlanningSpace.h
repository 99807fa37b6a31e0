/* The constrained space of a motion task and its tangent charts (BSD-3-Clause, part of the `foliated`
   project).

   Part of one-manifold planning (ManifoldPlanning.h). */

#ifndef FOLIATED_PLANNING_SPACE_
#define FOLIATED_PLANNING_SPACE_

#include <ompl/base/Constraint.h>
#include <ompl/base/spaces/constraint/AtlasChart.h>
#include <ompl/base/spaces/constraint/AtlasStateSpace.h>
#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>
#include <ompl/util/Exception.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "foliated/GuidedStateSampler.h"

// Eigen 3.4 trips -Wmaybe-uninitialized inside its triangular products (a false positive).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace foliated
{
/** \brief A constrained space whose interpolate() walks only as far as it is asked to; the space
    ManifoldPlanning plans in (over ompl::base::ProjectedStateSpace or ompl::base::AtlasStateSpace), with the
    sampler hook of WithStateSampler.

    OMPL 1.5's ConstrainedStateSpace::interpolate(from, to, t) traverses the whole geodesic from \a from to
    \a to (one projection per delta of distance) and then picks the state at fraction t; RRT-Connect calls it
    with t = range / d for every extension towards a far sample, so each extension costs d / delta
    projections instead of range / delta. This override walks the space's own discreteGeodesic (projection
    or chart steps) from \a from towards the ambient point at fraction t of the way to \a to, and returns its
    last state: on the manifold, about t * d from \a from along the manifold, or \a from itself when no step
    succeeds or the walk ends no closer to \a to (which RRT-Connect reads as "trapped", as for OMPL's
    version). */
template <typename Base>
class PlanningSpace : public WithStateSampler<Base>
{
public:
    using WithStateSampler<Base>::WithStateSampler;

    void interpolate(const ompl::base::State *from, const ompl::base::State *to, double t,
                     ompl::base::State *state) const override
    {
        namespace ob = ompl::base;
        if (t >= 1.0)
        {
            Base::interpolate(from, to, t, state);
            return;
        }
        ob::State *target = this->allocState();
        const auto *a = from->as<ob::ConstrainedStateSpace::StateType>();
        const auto *b = to->as<ob::ConstrainedStateSpace::StateType>();
        auto *p = target->as<ob::ConstrainedStateSpace::StateType>();
        for (unsigned int i = 0; i < this->getAmbientDimension(); ++i)
            (*p)[i] = (*a)[i] + t * ((*b)[i] - (*a)[i]);
        std::vector<ob::State *> geodesic;
        this->discreteGeodesic(from, target, true, &geodesic);
        const ob::State *reached = geodesic.empty() ? from : geodesic.back();
        // No closer to `to` than `from` is: no progress, so `from` (trapped). Otherwise RRT-Connect's connect
        // loop adds the state and extends again from the same nearest state, to the same state, until the
        // deadline (95 % of the extensions of a failing atlas transport on Fetch pour_water were such).
        if (reached != from && this->distance(reached, to) >= this->distance(from, to))
            reached = from;
        this->copyState(state, reached);
        for (ob::State *s : geodesic) this->freeState(s);
        this->freeState(target);
    }
};

namespace detail
{
/** The matrix type of the decompositions in these headers: row-major, so that their Eigen instantiations
    (FullPivLU, HouseholderQR, JacobiSVD of it) are not the column-major ones libompl has. An application's
    copy of an instantiation libompl also has replaces libompl's own inside libompl (ELF interposition), and
    if the application is built with other flags the two disagree: libompl's Constraint::project aborted in
    SVDBase::solve with the application's JacobiSVD<MatrixXd> (issue 13), and under AddressSanitizer
    libompl's AtlasChart freed with its own code a FullPivLU<MatrixXd> the application's copy had allocated.
 */
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
}  // namespace detail

/** \brief Whether the Jacobian of \a constraint at \a x has full row rank with an absolute margin: its
    smallest singular value above \a minSingular (m or rad per rad). An atlas chart can be made there.

    AtlasChart's constructor only asks FullPivLU whether J is surjective, with a threshold relative to J's
    largest pivot, so a Jacobian that is zero up to rounding passes it; this test asks both, on a row-major
    copy (detail::RowMatrix). */
inline bool fullRank(const ompl::base::Constraint &constraint, const Eigen::Ref<const Eigen::VectorXd> &x,
                     double minSingular = 1e-6)
{
    Eigen::MatrixXd j(constraint.getCoDimension(), constraint.getAmbientDimension());
    constraint.jacobian(x, j);
    const detail::RowMatrix jr = j;
    const Eigen::JacobiSVD<detail::RowMatrix, Eigen::FullPivHouseholderQRPreconditioner> svd(jr);
    const auto &s = svd.singularValues();
    return Eigen::FullPivLU<detail::RowMatrix>(jr).isSurjective() &&
           s.size() == static_cast<Eigen::Index>(constraint.getCoDimension()) && s.minCoeff() > minSingular;
}

/** \brief The chart of \a constraint at \a origin (paper Sec. III-A): the origin put on the manifold (unless
    it is on it already), the basis an orthonormal basis of the Jacobian's kernel there; with \a atlas, the
    chart anchored in it, origin and basis its own (so that phi agrees with the chart's psi). A chart that
    cannot be made (projection failed, Jacobian rank deficient, atlas refused it) has a NaN origin and a zero
    basis. Without a constraint every chart is unusable (the joint space needs none). */
inline TangentChart makeTangentChart(const ompl::base::Constraint *constraint, Eigen::VectorXd origin,
                                     ompl::base::AtlasStateSpace *atlas = nullptr,
                                     const std::function<bool(const double *)> &rank = {})
{
    const auto n = origin.size();
    const auto k = constraint != nullptr ? n - static_cast<Eigen::Index>(constraint->getCoDimension()) : n;
    TangentChart chart;
    chart.origin = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
    chart.basis = Eigen::MatrixXd::Zero(n, k);
    if (constraint == nullptr)
        return chart;
    if (!constraint->isSatisfied(origin) && !constraint->project(origin))
        return chart;  // cannot put the origin on the manifold
    if (!(rank ? rank(origin.data()) : fullRank(*constraint, origin)))
        return chart;  // degenerate
    Eigen::MatrixXd j(constraint->getCoDimension(), n);
    constraint->jacobian(origin, j);
    const detail::RowMatrix kernel = Eigen::FullPivLU<detail::RowMatrix>(detail::RowMatrix(j)).kernel();
    if (kernel.cols() != k)
        return chart;
    const Eigen::HouseholderQR<detail::RowMatrix> qr(kernel);
    Eigen::MatrixXd basis = qr.householderQ() * Eigen::MatrixXd::Identity(n, k);
    if (atlas != nullptr)
    {
        ompl::base::State *s = atlas->allocState();
        std::copy(origin.data(), origin.data() + n,
                  s->as<ompl::base::ConstrainedStateSpace::StateType>()->data());
        const ompl::base::AtlasChart *c = nullptr;
        try
        {
            c = atlas->anchorChart(s);
        }
        catch (const ompl::Exception &)
        {
            c = nullptr;
        }
        atlas->freeState(s);
        if (c == nullptr)
            return chart;
        Eigen::VectorXd u = Eigen::VectorXd::Zero(k);
        Eigen::VectorXd col(n);
        c->phi(u, origin);
        for (Eigen::Index i = 0; i < k; ++i)
        {
            u.setZero();
            u[i] = 1.0;
            c->phi(u, col);
            basis.col(i) = col - origin;
        }
        chart.atlas = c;
    }
    chart.basis = std::move(basis);
    chart.origin = std::move(origin);
    return chart;
}
}  // namespace foliated

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#endif
