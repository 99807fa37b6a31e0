/* The guided state sampler of FoliatedRepMap (BSD-3-Clause, part of the `foliated` project). */

#ifndef FOLIATED_GUIDED_STATE_SAMPLER_
#define FOLIATED_GUIDED_STATE_SAMPLER_

#include <ompl/base/StateSampler.h>
#include <ompl/base/StateSpace.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/AtlasChart.h>
#include <ompl/base/spaces/constraint/AtlasStateSpace.h>
#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/util/Exception.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

namespace foliated
{
/** \brief The outcome of one draw of a GuidanceSource. */
struct GuidedDraw
{
    /** \brief What the source wrote. */
    enum class Kind
    {
        /** \brief A configuration, in the \a q buffer (a uniform or Gaussian draw). */
        Configuration,
        /** \brief A point of the tangent space of chart \a chart, in the \a u buffer. */
        ChartPoint,
        /** \brief Nothing: the buffers did not fit the source. */
        Failed
    };
    Kind kind{Kind::Failed};
    /** \brief Index of the chart (into GuidedStateSampler's charts) for Kind::ChartPoint. */
    std::size_t chart{0};
};

/** \brief Where guided samples come from: a seeded distribution over configurations and chart points.

    The source owns every random decision (the paper's sampling ratio, uniform draws within the joint
    limits, the choice of a Gaussian component or of an atlas chart), so that one seeded generator drives
    a whole planning query. In `foliated` the source is the Rust guidance object (src/motion/guidance.rs).

    @par External documentation
    "Motion Planning in Foliated Manifolds using Repetition Roadmap" (the project's `paper/`): Sec. III-A
    (sampling in a chart's tangent space, q_t = q + Phi_q t, then projection), Sec. V-A (guidance by the
    roadmap's distributions) and Sec. V-B (the ratio beta between atlas and distributions). */
class GuidanceSource
{
public:
    virtual ~GuidanceSource() = default;

    /** \brief Draws one raw sample: either \a n joint values into \a q, or a point of the \a k-dimensional
        tangent space of one chart into \a u. Must not throw. */
    virtual GuidedDraw draw(double *q, std::size_t n, double *u, std::size_t k) = 0;
};

/** \brief A local parameterisation of the constraint manifold at a configuration: x = origin + basis * u.

    When \a atlas is set (the chart was anchored in an ompl::base::AtlasStateSpace), chart points are
    projected with its \c psi (Newton's method orthogonal to the chart); otherwise with the constraint's
    \c project. */
struct TangentChart
{
    /** \brief The chart's centre, on the manifold (n values); NaN marks a chart that could not be made
        (drawing from it is an error). */
    Eigen::VectorXd origin;
    /** \brief Orthonormal basis of the tangent space at the origin (n x k). */
    Eigen::MatrixXd basis;
    /** \brief The same chart in an atlas, or nullptr. */
    const ompl::base::AtlasChart *atlas{nullptr};
};

/** \brief Sees every sample twice: raw (before projection) and, when projection ran, after it. */
class SampleObserver
{
public:
    virtual ~SampleObserver() = default;

    /** \brief A raw sample; \a onManifold tells whether it already satisfies the constraint (always true
        in an unconstrained space, where no projection follows). */
    virtual void raw(const double *q, bool onManifold) = 0;

    /** \brief The same sample after projection; \a converged is the projection's verdict. */
    virtual void projected(const double *q, bool converged) = 0;
};

/** \brief An OMPL state sampler that draws from a GuidanceSource.

    Works on a RealVectorStateSpace (the ambient joint space) or on a ConstrainedStateSpace over one
    (ProjectedStateSpace or AtlasStateSpace). sampleUniform() asks the source for a raw sample, maps a chart
    point through its chart (origin + basis * u), reports it to the observer, and, in a constrained space,
    projects it onto the manifold unless it already satisfies the constraint (a chart point is always
    projected) and reports the result. In an AtlasStateSpace the sampled state's owning chart is set as
    OMPL's AtlasStateSampler does.

    sampleUniformNear() and sampleGaussian() are not guided: they delegate to the space's own sampler
    (ambient sampler + projection, or the atlas sampler).

    Install it on a RealVectorStateSpace with \c setStateSamplerAllocator. A ConstrainedStateSpace wraps
    the ambient sampler (Projected) or ignores the allocator (Atlas), so use WithStateSampler for them.

    Not thread-safe; OMPL allocates one sampler per planner.

    @par External documentation
    "Motion Planning in Foliated Manifolds using Repetition Roadmap" (the project's `paper/`), Sec. V-A.3 and
    V-B; OMPL's constrained planning: Z. Kingston, M. Moll, L. E. Kavraki, "Exploring Implicit Spaces for
    Constrained Sampling-Based Planning", IJRR 38(10-11), 2019, DOI 10.1177/0278364919868530. */
class GuidedStateSampler : public ompl::base::StateSampler
{
public:
    /** \brief Samples \a space from \a source. \a charts are the charts chart points refer to (by index);
        \a observer may be null. */
    GuidedStateSampler(const ompl::base::StateSpace *space, std::shared_ptr<GuidanceSource> source,
                       std::vector<TangentChart> charts = {},
                       std::shared_ptr<SampleObserver> observer = nullptr);

    /** \brief One guided sample (see the class description). Throws ompl::Exception when the source fails. */
    void sampleUniform(ompl::base::State *state) override;

    /** \brief Not guided: the space's own sampler. */
    void sampleUniformNear(ompl::base::State *state, const ompl::base::State *near, double distance) override;

    /** \brief Not guided: the space's own sampler. */
    void sampleGaussian(ompl::base::State *state, const ompl::base::State *mean, double stdDev) override;

    /** \brief Number of sampleUniform() calls so far. */
    std::size_t getSampleCount() const { return samples_; }

private:
    /** \brief The joint values (ambient coordinates) of \a state. */
    double *values(ompl::base::State *state) const;

    std::shared_ptr<GuidanceSource> source_;
    std::vector<TangentChart> charts_;
    std::shared_ptr<SampleObserver> observer_;
    const ompl::base::ConstrainedStateSpace *constrained_{nullptr};
    const ompl::base::AtlasStateSpace *atlas_{nullptr};
    ompl::base::StateSamplerPtr fallback_;
    std::size_t n_{0};
    std::size_t k_{0};
    Eigen::VectorXd u_;
    Eigen::VectorXd ru_;
    std::size_t samples_{0};
};

/** \brief The sampler hook of a WithStateSampler space, independent of its base class. */
class SamplerAllocatorHook
{
public:
    virtual ~SamplerAllocatorHook() = default;

    /** \brief The allocator of every sampler of this space (an empty one restores the base class's). */
    void setSamplerAllocator(ompl::base::StateSamplerAllocator allocator)
    {
        allocator_ = std::move(allocator);
    }

protected:
    ompl::base::StateSamplerAllocator allocator_;
};

/** \brief A state space whose samplers come from a given allocator, whatever its base class does.

    OMPL's AtlasStateSpace overrides allocStateSampler(), so setStateSamplerAllocator() on it is silently
    ignored, and ProjectedStateSpace wraps the ambient sampler in a ProjectedStateSampler that projects
    every sample. Deriving from the space and overriding both allocation hooks is the way to install a
    GuidedStateSampler there:
    \code
    auto space = std::make_shared<foliated::WithStateSampler<ompl::base::AtlasStateSpace>>(ambient,
   constraint); space->setSamplerAllocator([&](const ompl::base::StateSpace *s) { return
   std::make_shared<foliated::GuidedStateSampler>(s, source, charts);
    });
    \endcode
    Without an allocator, the base class's samplers are used. */
template <typename Space>
class WithStateSampler : public Space, public SamplerAllocatorHook
{
public:
    using Space::Space;

    ompl::base::StateSamplerPtr allocDefaultStateSampler() const override
    {
        return allocator_ ? allocator_(this) : Space::allocDefaultStateSampler();
    }

    ompl::base::StateSamplerPtr allocStateSampler() const override
    {
        return allocator_ ? allocator_(this) : Space::allocStateSampler();
    }
};

// ---- implementation -------------------------------------------------------------------------------------
// Inline, so that an application linking only libfoliated.so (which exports no C++ symbols) or libfoliated.a
// compiles its own copy; the shim (cpp/manifold_planner.cpp) uses the same definitions.

// Eigen 3.4 trips -Wmaybe-uninitialized inside its triangular products (a false positive).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

inline GuidedStateSampler::GuidedStateSampler(const ompl::base::StateSpace *space,
                                              std::shared_ptr<GuidanceSource> source,
                                              std::vector<TangentChart> charts,
                                              std::shared_ptr<SampleObserver> observer)
    : ompl::base::StateSampler(space),
      source_(std::move(source)),
      charts_(std::move(charts)),
      observer_(std::move(observer))
{
    if (!source_)
        throw ompl::Exception("GuidedStateSampler: no guidance source");
    constrained_ = dynamic_cast<const ompl::base::ConstrainedStateSpace *>(space);
    atlas_ = dynamic_cast<const ompl::base::AtlasStateSpace *>(space);
    if (constrained_ != nullptr)
    {
        n_ = constrained_->getAmbientDimension();
        k_ = constrained_->getManifoldDimension();
        if (atlas_ != nullptr)
            fallback_ = std::make_shared<ompl::base::AtlasStateSampler>(atlas_);
        else if (const auto *projected = dynamic_cast<const ompl::base::ProjectedStateSpace *>(space))
            fallback_ = std::make_shared<ompl::base::ProjectedStateSampler>(
                projected, constrained_->getSpace()->allocDefaultStateSampler());
        else
            throw ompl::Exception(
                "GuidedStateSampler: constrained spaces other than Projected and Atlas are not "
                "supported");
    }
    else
    {
        const auto *rv = dynamic_cast<const ompl::base::RealVectorStateSpace *>(space);
        if (rv == nullptr)
            throw ompl::Exception(
                "GuidedStateSampler: the space must be a RealVectorStateSpace or a "
                "ConstrainedStateSpace over one");
        n_ = rv->getDimension();
        k_ = n_;
        // Not rv->allocDefaultStateSampler(): on a WithStateSampler space that would be this sampler again.
        fallback_ = std::make_shared<ompl::base::RealVectorStateSampler>(rv);
    }
    for (const auto &c : charts_)
        if (static_cast<std::size_t>(c.origin.size()) != n_ ||
            static_cast<std::size_t>(c.basis.rows()) != n_ || static_cast<std::size_t>(c.basis.cols()) != k_)
            throw ompl::Exception("GuidedStateSampler: a chart's origin or basis does not match the space");
    // Never empty, so that the buffer handed to the source always has a valid address.
    u_.setZero(static_cast<Eigen::Index>(std::max<std::size_t>(k_, 1)));
    ru_.setZero(static_cast<Eigen::Index>(std::max<std::size_t>(k_, 1)));
}

inline double *GuidedStateSampler::values(ompl::base::State *state) const
{
    if (constrained_ != nullptr)
        return state->as<ompl::base::ConstrainedStateSpace::StateType>()->data();
    return state->as<ompl::base::RealVectorStateSpace::StateType>()->values;
}

inline void GuidedStateSampler::sampleUniform(ompl::base::State *state)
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
        auto *astate = state->as<ompl::base::AtlasStateSpace::StateType>();
        astate->setChart(atlas_->owningChart(astate));
    }
}

inline void GuidedStateSampler::sampleUniformNear(ompl::base::State *state, const ompl::base::State *near,
                                                  double distance)
{
    fallback_->sampleUniformNear(state, near, distance);
}

inline void GuidedStateSampler::sampleGaussian(ompl::base::State *state, const ompl::base::State *mean,
                                               double stdDev)
{
    fallback_->sampleGaussian(state, mean, stdDev);
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
}  // namespace foliated

#endif
