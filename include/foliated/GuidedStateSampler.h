/* The guided state sampler of FoliatedRepMap (BSD-3-Clause, part of the `foliated` project). */

#ifndef FOLIATED_GUIDED_STATE_SAMPLER_
#define FOLIATED_GUIDED_STATE_SAMPLER_

#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateSpace.h>
#include <ompl/base/ValidStateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/AtlasChart.h>
#include <ompl/base/spaces/constraint/AtlasStateSpace.h>
#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/util/Exception.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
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

    /** \brief Which of the guidance's chart seeds became charts (\a usable, one entry per seed, 1 = usable),
       and the radius of their tangent balls (0 when there are none: an unconstrained task). Called once per
        motion task by ManifoldPlanning, before the first draw; the source must not draw a chart point from
        an unusable chart. The default ignores it (a source without charts). */
    virtual void setCharts(const std::vector<std::uint8_t> &usable, double radius)
    {
        (void)usable;
        (void)radius;
    }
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

    sampleUniformNear() and sampleGaussian() are guided too (KPIECE1, for one, calls only sampleUniformNear):
    they draw from the source as sampleUniform() does and steer from the given state towards that draw, at
    most the given distance (see each), then clamp to the ambient bounds and project as above. A steered
    point that does not project onto the manifold gives the given state itself, as OMPL's AtlasStateSampler
    does.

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

    /** \brief A guided sample within \a distance of \a near per coordinate (the box OMPL's
        RealVectorStateSampler samples): a draw g of the source, mapped through its chart; the sample is g
        when g lies in the box around \a near, otherwise the point where the segment from \a near to g
        leaves the box. Then clamped to the ambient bounds and projected (a chart point is projected by the
        constraint here: the steered point is no longer the drawn chart point). */
    void sampleUniformNear(ompl::base::State *state, const ompl::base::State *near, double distance) override;

    /** \brief A guided sample around \a mean: as sampleUniformNear(), steering from \a mean towards a draw
        of the source, by at most the length of an isotropic Gaussian step of standard deviation \a stdDev
        per coordinate (drawn from this sampler's own generator, so the source's stream of draws is the same
        whichever sampling call a planner makes). The direction comes from the guidance, the step's length
        distribution from OMPL's contract. */
    void sampleGaussian(ompl::base::State *state, const ompl::base::State *mean, double stdDev) override;

    /** \brief Number of sampleUniform() calls so far. */
    std::size_t getSampleCount() const { return samples_; }

    /** \brief Number of sampleUniformNear() calls so far (each one guided draw). */
    std::size_t getNearSampleCount() const { return nearSamples_; }

    /** \brief Number of sampleGaussian() calls so far (each one guided draw). */
    std::size_t getGaussianSampleCount() const { return gaussianSamples_; }

private:
    /** \brief The joint values (ambient coordinates) of \a state. */
    double *values(ompl::base::State *state) const;
    const double *values(const ompl::base::State *state) const;

    /** \brief One draw of the source into \a x (ambient coordinates), a chart point mapped through its
        chart; that chart, or nullptr for a configuration. Throws ompl::Exception when the source fails. */
    const TangentChart *drawInto(double *x);

    /** \brief Reports the raw sample in \a state to the observer and, in a constrained space, projects it
        unless it is on the manifold (through \a chart's psi when it has an atlas chart, otherwise the
        constraint), reporting the result; sets an atlas state's chart. False when the projection failed. */
    bool settle(ompl::base::State *state, const TangentChart *chart);

    /** \brief The guided sample of sampleUniformNear() and sampleGaussian(): a draw steered from \a from by
        at most \a reach, in the infinity norm (\a box) or the Euclidean one. */
    void steered(ompl::base::State *state, const ompl::base::State *from, double reach, bool box);

    std::shared_ptr<GuidanceSource> source_;
    std::vector<TangentChart> charts_;
    std::shared_ptr<SampleObserver> observer_;
    const ompl::base::ConstrainedStateSpace *constrained_{nullptr};
    const ompl::base::AtlasStateSpace *atlas_{nullptr};
    std::size_t n_{0};
    std::size_t k_{0};
    /** \brief The ambient bounds (empty when the ambient space is not a RealVectorStateSpace). */
    std::vector<double> low_, high_;
    Eigen::VectorXd u_;
    Eigen::VectorXd ru_;
    std::size_t samples_{0};
    std::size_t nearSamples_{0};
    std::size_t gaussianSamples_{0};
};

/** \brief A ValidStateSampler over a GuidedStateSampler, for planners that ask the space information for
    valid samples (PRM, for one).

    sample() and sampleNear() draw through the guided sampler's sampleUniform() and sampleUniformNear() until
    a state is valid, within the bounds and, in a constrained space, on the manifold, at most getNrAttempts()
    times (OMPL's default, 100). Not thread-safe, like the sampler. */
class GuidedValidStateSampler : public ompl::base::ValidStateSampler
{
public:
    /** \brief Draws through \a sampler, a sampler of \a si's space. Throws ompl::Exception when it is
        null. */
    GuidedValidStateSampler(const ompl::base::SpaceInformation *si,
                            std::shared_ptr<GuidedStateSampler> sampler)
        : ompl::base::ValidStateSampler(si), sampler_(std::move(sampler))
    {
        name_ = "guided";
        if (!sampler_)
            throw ompl::Exception("GuidedValidStateSampler: no guided sampler");
        constrained_ = dynamic_cast<const ompl::base::ConstrainedStateSpace *>(si->getStateSpace().get());
    }

    /** \brief Draws through the state sampler of \a si (si->allocStateSampler()), which must be a
        GuidedStateSampler (a WithStateSampler space whose allocator makes one); throws ompl::Exception
        otherwise. As an allocator: \code
        si->setValidStateSamplerAllocator([](const ompl::base::SpaceInformation *s)
                                          { return std::make_shared<foliated::GuidedValidStateSampler>(s); });
        \endcode */
    explicit GuidedValidStateSampler(const ompl::base::SpaceInformation *si)
        : GuidedValidStateSampler(si, std::dynamic_pointer_cast<GuidedStateSampler>(si->allocStateSampler()))
    {
    }

    /** \brief A valid guided sample (GuidedStateSampler::sampleUniform); false after getNrAttempts() invalid
        ones (\a state then holds the last). */
    bool sample(ompl::base::State *state) override
    {
        for (unsigned int i = 0; i < attempts_; ++i)
        {
            sampler_->sampleUniform(state);
            if (valid(state))
                return true;
        }
        return false;
    }

    /** \brief A valid guided sample near \a near (GuidedStateSampler::sampleUniformNear); false after
        getNrAttempts() invalid ones. */
    bool sampleNear(ompl::base::State *state, const ompl::base::State *near, double distance) override
    {
        for (unsigned int i = 0; i < attempts_; ++i)
        {
            sampler_->sampleUniformNear(state, near, distance);
            if (valid(state))
                return true;
        }
        return false;
    }

    /** \brief The guided sampler it draws through (its counts include this sampler's draws). */
    const GuidedStateSampler &getStateSampler() const { return *sampler_; }

private:
    bool valid(const ompl::base::State *state) const
    {
        return si_->satisfiesBounds(state) && si_->isValid(state) &&
               (constrained_ == nullptr || constrained_->getConstraint()->isSatisfied(state));
    }

    std::shared_ptr<GuidedStateSampler> sampler_;
    const ompl::base::ConstrainedStateSpace *constrained_{nullptr};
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
        if (atlas_ == nullptr && dynamic_cast<const ompl::base::ProjectedStateSpace *>(space) == nullptr)
            throw ompl::Exception(
                "GuidedStateSampler: constrained spaces other than Projected and Atlas are not "
                "supported");
        if (const auto *ambient =
                dynamic_cast<const ompl::base::RealVectorStateSpace *>(constrained_->getSpace().get()))
        {
            low_ = ambient->getBounds().low;
            high_ = ambient->getBounds().high;
        }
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
        low_ = rv->getBounds().low;
        high_ = rv->getBounds().high;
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

inline const double *GuidedStateSampler::values(const ompl::base::State *state) const
{
    if (constrained_ != nullptr)
        return state->as<ompl::base::ConstrainedStateSpace::StateType>()->data();
    return state->as<ompl::base::RealVectorStateSpace::StateType>()->values;
}

inline const TangentChart *GuidedStateSampler::drawInto(double *x)
{
    const GuidedDraw d = source_->draw(x, n_, u_.data(), k_);
    switch (d.kind)
    {
        case GuidedDraw::Kind::Configuration:
            return nullptr;
        case GuidedDraw::Kind::ChartPoint:
        {
            if (d.chart >= charts_.size())
                throw ompl::Exception(
                    "GuidedStateSampler: the guidance drew from a chart that does not exist");
            const TangentChart &chart = charts_[d.chart];
            if (!chart.origin.allFinite())
                throw ompl::Exception(
                    "GuidedStateSampler: the guidance drew from a chart that could not be made");
            Eigen::Map<Eigen::VectorXd> xm(x, static_cast<Eigen::Index>(n_));
            xm.noalias() = chart.basis * u_.head(static_cast<Eigen::Index>(k_));  // q_t = q + Phi_q t
            xm += chart.origin;                                                   // (paper Sec. III-A)
            return &chart;
        }
        case GuidedDraw::Kind::Failed:
            break;
    }
    throw ompl::Exception("GuidedStateSampler: the guidance source could not draw (buffer sizes)");
}

inline bool GuidedStateSampler::settle(ompl::base::State *state, const TangentChart *chart)
{
    double *x = values(state);
    if (constrained_ == nullptr)
    {
        if (observer_)
            observer_->raw(x, true);
        return true;
    }
    Eigen::Map<Eigen::VectorXd> xm(x, static_cast<Eigen::Index>(n_));
    const auto &constraint = constrained_->getConstraint();
    const bool on_manifold = constraint->isSatisfied(xm);
    if (observer_)
        observer_->raw(x, on_manifold);
    bool converged = true;
    if (!on_manifold)
    {
        if (chart != nullptr && chart->atlas != nullptr)  // projection orthogonal to the chart
            converged = chart->atlas->psi(u_.head(static_cast<Eigen::Index>(k_)), xm);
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
    return converged;
}

inline void GuidedStateSampler::sampleUniform(ompl::base::State *state)
{
    ++samples_;
    settle(state, drawInto(values(state)));
}

inline void GuidedStateSampler::steered(ompl::base::State *state, const ompl::base::State *from, double reach,
                                        bool box)
{
    double *x = values(state);
    drawInto(x);
    const auto N = static_cast<Eigen::Index>(n_);
    Eigen::Map<Eigen::VectorXd> xm(x, N);
    const Eigen::Map<const Eigen::VectorXd> f(values(from), N);
    const double length = box ? (xm - f).lpNorm<Eigen::Infinity>() : (xm - f).norm();
    if (length > reach)
        xm = f + (reach / length) * (xm - f);
    for (std::size_t j = 0; j < low_.size() && j < n_; ++j)
        x[j] = std::min(std::max(x[j], low_[j]), high_[j]);
    // A steered chart point is no longer the drawn point of its chart: the constraint projects it.
    if (!settle(state, nullptr))
        space_->copyState(state, from);
}

inline void GuidedStateSampler::sampleUniformNear(ompl::base::State *state, const ompl::base::State *near,
                                                  double distance)
{
    ++nearSamples_;
    steered(state, near, distance, true);
}

inline void GuidedStateSampler::sampleGaussian(ompl::base::State *state, const ompl::base::State *mean,
                                               double stdDev)
{
    ++gaussianSamples_;
    double squared = 0.0;
    for (std::size_t j = 0; j < n_; ++j)
    {
        const double z = rng_.gaussian(0.0, stdDev);
        squared += z * z;
    }
    steered(state, mean, std::sqrt(squared), false);
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
}  // namespace foliated

#endif
