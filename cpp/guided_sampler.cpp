// GuidedStateSampler (include/foliated/GuidedStateSampler.h) and the adapter that makes the Rust guidance
// object (src/motion/guidance.rs) a GuidanceSource.

// Eigen 3.4 trips -Wmaybe-uninitialized inside its triangular products (a false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/util/Exception.h>

#include "foliated/GuidedStateSampler.h"
#include "foliated/src/ffi.rs.h"
#include "manifold_planner.h"

namespace foliated
{
namespace ob = ompl::base;

GuidedStateSampler::GuidedStateSampler(const ob::StateSpace *space, std::shared_ptr<GuidanceSource> source,
                                       std::vector<TangentChart> charts,
                                       std::shared_ptr<SampleObserver> observer)
    : ob::StateSampler(space),
      source_(std::move(source)),
      charts_(std::move(charts)),
      observer_(std::move(observer))
{
    if (!source_)
        throw ompl::Exception("GuidedStateSampler: no guidance source");
    constrained_ = dynamic_cast<const ob::ConstrainedStateSpace *>(space);
    atlas_ = dynamic_cast<const ob::AtlasStateSpace *>(space);
    if (constrained_ != nullptr)
    {
        n_ = constrained_->getAmbientDimension();
        k_ = constrained_->getManifoldDimension();
        if (atlas_ != nullptr)
            fallback_ = std::make_shared<ob::AtlasStateSampler>(atlas_);
        else if (const auto *projected = dynamic_cast<const ob::ProjectedStateSpace *>(space))
            fallback_ = std::make_shared<ob::ProjectedStateSampler>(
                projected, constrained_->getSpace()->allocDefaultStateSampler());
        else
            throw ompl::Exception(
                "GuidedStateSampler: constrained spaces other than Projected and Atlas are not "
                "supported");
    }
    else
    {
        const auto *rv = dynamic_cast<const ob::RealVectorStateSpace *>(space);
        if (rv == nullptr)
            throw ompl::Exception(
                "GuidedStateSampler: the space must be a RealVectorStateSpace or a "
                "ConstrainedStateSpace over one");
        n_ = rv->getDimension();
        k_ = n_;
        // Not rv->allocDefaultStateSampler(): on a WithStateSampler space that would be this sampler again.
        fallback_ = std::make_shared<ob::RealVectorStateSampler>(rv);
    }
    for (const auto &c : charts_)
        if (static_cast<std::size_t>(c.origin.size()) != n_ ||
            static_cast<std::size_t>(c.basis.rows()) != n_ || static_cast<std::size_t>(c.basis.cols()) != k_)
            throw ompl::Exception("GuidedStateSampler: a chart's origin or basis does not match the space");
    // Never empty, so that the buffer handed to the source always has a valid address.
    u_.setZero(static_cast<Eigen::Index>(std::max<std::size_t>(k_, 1)));
    ru_.setZero(static_cast<Eigen::Index>(std::max<std::size_t>(k_, 1)));
}

double *GuidedStateSampler::values(ob::State *state) const
{
    if (constrained_ != nullptr)
        return state->as<ob::ConstrainedStateSpace::StateType>()->data();
    return state->as<ob::RealVectorStateSpace::StateType>()->values;
}

void GuidedStateSampler::sampleUniform(ob::State *state)
{
    ++samples_;
    double *x = values(state);
    const GuidedDraw d = source_->draw(x, n_, u_.data(), k_);
    const TangentChart *chart = nullptr;
    Eigen::Map<Eigen::VectorXd> xm(x, static_cast<Eigen::Index>(n_));
    const auto u = u_.head(static_cast<Eigen::Index>(k_));
    switch (d.kind)
    {
        case GuidedDraw::Kind::Configuration:
            break;
        case GuidedDraw::Kind::ChartPoint:
            if (d.chart >= charts_.size())
                throw ompl::Exception(
                    "GuidedStateSampler: the guidance drew from a chart that does not exist");
            chart = &charts_[d.chart];
            if (!chart->origin.allFinite())
                throw ompl::Exception(
                    "GuidedStateSampler: the guidance drew from a chart that could not be made");
            xm.noalias() = chart->basis * u;  // q_t = q + Phi_q t (paper Sec. III-A)
            xm += chart->origin;
            break;
        case GuidedDraw::Kind::Failed:
            throw ompl::Exception("GuidedStateSampler: the guidance source could not draw (buffer sizes)");
    }
    if (constrained_ == nullptr)
    {
        if (observer_)
            observer_->raw(x, true);
        return;
    }
    const auto &constraint = constrained_->getConstraint();
    const bool on_manifold = constraint->isSatisfied(xm);
    if (observer_)
        observer_->raw(x, on_manifold);
    if (!on_manifold)
    {
        bool converged;
        if (chart != nullptr && chart->atlas != nullptr)
            converged = chart->atlas->psi(u, xm);  // projection orthogonal to the chart
        else
            converged = constraint->project(xm);
        if (observer_)
            observer_->projected(x, converged);
    }
    if (atlas_ != nullptr)
    {
        // As AtlasStateSampler::sampleUniform: widen neighbouring polytopes near the border, then record the
        // owning chart (or none: the atlas finds or makes one lazily).
        if (chart != nullptr && chart->atlas != nullptr)
        {
            chart->atlas->psiInverse(xm, ru_.head(static_cast<Eigen::Index>(k_)));
            chart->atlas->borderCheck(ru_.head(static_cast<Eigen::Index>(k_)));
        }
        auto *astate = state->as<ob::AtlasStateSpace::StateType>();
        astate->setChart(atlas_->owningChart(astate));
    }
}

void GuidedStateSampler::sampleUniformNear(ob::State *state, const ob::State *near, double distance)
{
    fallback_->sampleUniformNear(state, near, distance);
}

void GuidedStateSampler::sampleGaussian(ob::State *state, const ob::State *mean, double stdDev)
{
    fallback_->sampleGaussian(state, mean, stdDev);
}

namespace
{
/// The Rust guidance object as a GuidanceSource: one call into Rust per sample, writing into OMPL's memory.
class RustGuidance : public GuidanceSource
{
public:
    explicit RustGuidance(GuidedSampler &sampler) : sampler_(sampler) {}

    GuidedDraw draw(double *q, std::size_t n, double *u, std::size_t k) override
    {
        const std::int64_t r = sampler_.draw(rust::Slice<double>(q, n), rust::Slice<double>(u, k));
        if (r == -1)
            return GuidedDraw{GuidedDraw::Kind::Configuration, 0};
        if (r >= 0)
            return GuidedDraw{GuidedDraw::Kind::ChartPoint, static_cast<std::size_t>(r)};
        return GuidedDraw{GuidedDraw::Kind::Failed, 0};
    }

private:
    GuidedSampler &sampler_;
};
}  // namespace

std::shared_ptr<GuidanceSource> rust_guidance(GuidedSampler &sampler)
{
    return std::make_shared<RustGuidance>(sampler);
}
}  // namespace foliated
