/* Planning one motion task inside one manifold with OMPL (BSD-3-Clause, part of the `foliated` project).

   The one implementation of one-manifold planning: the `foliated` binary's motion tasks (cpp/
   manifold_planner.cpp, over its robot model and collision world) and an application's (ManifoldMotion.h,
   over its own constraints and validity checkers) both run through ManifoldPlanning. Its parts, one job per
   header: PlanningSpace.h (the constrained space and its tangent charts), SampleRecorder.h (the class and
   record of every sample), SearchGuard.h (the deadline inside OMPL's loops); here the settings, the search
   and the checks of the path it returns. */

#ifndef FOLIATED_MANIFOLD_PLANNING_
#define FOLIATED_MANIFOLD_PLANNING_

#include <foliated.h>
#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/Planner.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/AtlasChart.h>
#include <ompl/base/spaces/constraint/AtlasStateSpace.h>
#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Exception.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "foliated/GuidedStateSampler.h"
#include "foliated/PlanningSpace.h"
#include "foliated/SampleRecorder.h"
#include "foliated/SearchGuard.h"

// Eigen 3.4 trips -Wmaybe-uninitialized inside its triangular products (a false positive).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace foliated
{
namespace detail
{
/** RRT-Connect that tells how many states its two trees hold. */
class CountingRRTConnect : public ompl::geometric::RRTConnect
{
public:
    using ompl::geometric::RRTConnect::RRTConnect;

    std::size_t states() const { return (tStart_ ? tStart_->size() : 0) + (tGoal_ ? tGoal_->size() : 0); }
};

inline double maxAbs(const Eigen::VectorXd &a, const Eigen::VectorXd &b)
{
    return (b - a).cwiseAbs().maxCoeff();
}
}  // namespace detail

/** \brief Settings of one motion task of ManifoldPlanning. The defaults are the `foliated` binary's
    (src/motion/mod.rs, MotionOptions), except where noted. */
struct ManifoldPlanningSettings
{
    /** \brief The constrained state space (ignored without a constraint: the joint space itself). */
    enum class Space
    {
        Projected,
        Atlas
    };
    /** \brief Parameters of OMPL's AtlasStateSpace, set in this order (setRho depends on exploration). */
    struct Atlas
    {
        double epsilon{0.05};
        double rho{0.2};
        double alpha{M_PI / 8};
        double exploration{0.75};
        unsigned int maxChartsPerExtension{200};
        bool separate{true};
    };

    Space space{Space::Projected};
    /** \brief Wall-clock limit of the motion task (s), counted from \a started. Default 1. */
    double timeLimit{1.0};
    /** \brief When the clock of \a timeLimit started (default: when the ManifoldPlanning was made). */
    std::optional<std::chrono::steady_clock::time_point> started;
    /** \brief Seed of the shortcut generator. */
    std::uint64_t seed{0};
    /** \brief RRT-Connect's range (the longest extension); 0 lets OMPL choose (0.2 x the extent). */
    double range{0.0};
    /** \brief Step of the constrained space's geodesics; 0 keeps OMPL's (0.05). */
    double delta{0.0};
    /** \brief Largest change of any joint between returned waypoints of a constrained path (rad). 0.02. */
    double waypointStep{0.02};
    /** \brief Largest change of any joint between the states of the dense re-check (rad). Default 0.01, the
        grid of the independent verifier (src/verify/: ceil(d / check_step) points per chord). */
    double checkStep{0.01};
    /** \brief Shortcut the path (random pairs of path states joined by the space's motion check, at most 400
        attempts, within the time limit). Default true. */
    bool simplify{true};
    /** \brief Motion-check resolution of the unconstrained joint space (Euclidean rad): finer than the dense
        re-check, so that a path OMPL accepts is not rejected by it. Default 0.008. */
    double freeResolution{0.008};
    /** \brief Radius of the tangent balls chart points are drawn from on a ProjectedStateSpace (on an
        AtlasStateSpace, the atlas's rho_s). Default 0.4. */
    double chartRadius{0.4};
    /** \brief The atlas's parameters; OMPL's defaults when empty. */
    std::optional<Atlas> atlas;
    /** \brief The motion planner; RRT-Connect with exact (linear) nearest neighbours, which grows the same
        trees for the same samples whatever else runs in the process, when empty. */
    ompl::base::PlannerAllocator planner;
    /** \brief Why a configuration is invalid, for messages (default "invalid"). */
    std::function<std::string(const double *)> describe;
    /** \brief |F| at a configuration, for messages and the reply (default the constraint's distance()). */
    std::function<double(const double *)> violation;
    /** \brief Whether an atlas chart can be made at a configuration (default fullRank()). */
    std::function<bool(const double *)> fullRank;
};

/** \brief What became of one motion task of ManifoldPlanning. */
struct ManifoldPlanningResult
{
    enum class Status
    {
        /** \brief A path, re-checked, in \a path. */
        Solved,
        /** \brief No path within the time limit. */
        Timeout,
        /** \brief Every path found failed the dense re-check (\a message says why the last did). */
        PathRejected,
        /** \brief The start (or goal \a index) is invalid for the validity checker. */
        StartInvalid,
        GoalInvalid,
        /** \brief The start (or goal \a index) is off the manifold (|F| = \a violation). */
        StartOffManifold,
        GoalOffManifold,
        /** \brief No atlas chart can be made at the start (\a index 0) or goal \a index. */
        DegenerateChart,
        /** \brief The caller's termination condition held. */
        Stopped
    };
    Status status{Status::Timeout};
    /** \brief Why, for every status but Solved. */
    std::string message;
    /** \brief The reached goal (Solved), or the offending endpoint. */
    std::size_t index{0};
    /** \brief The waypoints, stride n, from the start to the reached goal. */
    std::vector<double> path;
    /** \brief |F| of an endpoint off the manifold. */
    double violation{0.0};
    /** \brief Per chart origin, whether its chart could be made. */
    std::vector<std::uint8_t> chartsUsable;
    /** \brief Charts of the atlas at the end (0 without an atlas). */
    std::size_t atlasCharts{0};
    /** \brief States of the motion planner at the end of the (last) search (RRT-Connect's two trees; the
        planner data's vertices for another planner). */
    std::size_t treeStates{0};
    /** \brief Guided draws, by sampler call. */
    std::size_t uniformDraws{0}, nearDraws{0}, gaussianDraws{0};
};

/** \brief Plans one motion task inside one manifold (paper Sec. III-A, V-A.3, V-B): the state space (a
    PlanningSpace over OMPL's ProjectedStateSpace or AtlasStateSpace, or the joint space itself without a
    constraint), a GuidedStateSampler fed by a GuidanceSource with the guidance's charts, every sample
   recorded by a SampleObserver, the search guarded by a deadline (and an optional termination condition)
   inside the validity checker and the motion validator, and every returned path densified and re-checked on a
   grid of checkStep (a path the re-check rejects is not a solution: the search starts again within the time
   left).

    Use: construct (the space is built), give the validity checker of getSpaceInformation() to
    setValidityChecker(), then solve() once.

    Deviations from stock OMPL 1.5 (for speed and repeatability): interpolate() walks only as far as asked
    (PlanningSpace); the default RRT-Connect uses exact linear nearest-neighbour search; the path is
    shortcut with a generator seeded by the settings instead of OMPL's PathSimplifier. OMPL's process-wide
    seed (ompl::RNG::setSeed) is the caller's. */
class ManifoldPlanning
{
public:
    using Settings = ManifoldPlanningSettings;
    using Result = ManifoldPlanningResult;
    using Status = ManifoldPlanningResult::Status;

    /** \brief A motion task over the joint space within \a lower, \a upper, on the manifold of \a constraint
        (nullptr: the joint space itself). Throws ompl::Exception on bounds of different lengths or a
        constraint of another ambient dimension or a co-dimension outside [1, n - 1]. */
    ManifoldPlanning(const std::vector<double> &lower, const std::vector<double> &upper,
                     ompl::base::ConstraintPtr constraint, Settings settings)
        : s_(std::move(settings)),
          t0_(s_.started.value_or(std::chrono::steady_clock::now())),
          constraint_(std::move(constraint)),
          n_(lower.size()),
          clock_(std::make_shared<detail::SearchClock>())
    {
        namespace ob = ompl::base;
        if (lower.size() != upper.size() || lower.empty())
            throw ompl::Exception("foliated::ManifoldPlanning: joint bounds of different or zero length");
        if (constraint_ && (constraint_->getAmbientDimension() != n_ || constraint_->getCoDimension() == 0 ||
                            constraint_->getCoDimension() >= n_))
            throw ompl::Exception("foliated::ManifoldPlanning: a constraint of ambient dimension " +
                                  std::to_string(constraint_->getAmbientDimension()) + " and co-dimension " +
                                  std::to_string(constraint_->getCoDimension()) + " in a joint space of " +
                                  std::to_string(n_));
        if (!(s_.waypointStep > 0.0) || !(s_.checkStep > 0.0))
            throw ompl::Exception("foliated::ManifoldPlanning: waypoint and check steps must be positive");
        const auto dim = static_cast<unsigned int>(n_);
        auto ambient = std::make_shared<ob::RealVectorStateSpace>(dim);
        ob::RealVectorBounds bounds(dim);
        for (unsigned int j = 0; j < dim; ++j)
        {
            bounds.setLow(j, lower[j]);
            bounds.setHigh(j, upper[j]);
        }
        ambient->setBounds(bounds);
        if (!constraint_)
        {
            auto space = std::make_shared<WithStateSampler<ob::RealVectorStateSpace>>(dim);
            space->setBounds(bounds);
            hook_ = space.get();
            space_ = space;
            si_ = std::make_shared<ob::SpaceInformation>(space_);
            si_->setStateValidityCheckingResolution(
                std::min(1.0, s_.freeResolution / space_->getMaximumExtent()));
            return;
        }
        if (s_.space == Settings::Space::Atlas)
        {
            const bool separate = s_.atlas ? s_.atlas->separate : true;
            auto space = std::make_shared<PlanningSpace<ob::AtlasStateSpace>>(ambient, constraint_, separate);
            if (s_.atlas)
            {
                space->setExploration(s_.atlas->exploration);
                space->setEpsilon(s_.atlas->epsilon);
                space->setRho(s_.atlas->rho);
                space->setAlpha(s_.atlas->alpha);
                space->setMaxChartsPerExtension(s_.atlas->maxChartsPerExtension);
            }
            atlas_ = space.get();
            hook_ = space.get();
            space_ = space;
        }
        else
        {
            auto space = std::make_shared<PlanningSpace<ob::ProjectedStateSpace>>(ambient, constraint_);
            hook_ = space.get();
            space_ = space;
        }
        constrained_ = space_->as<ob::ConstrainedStateSpace>();
        if (s_.delta > 0.0)
            constrained_->setDelta(s_.delta);
        si_ = std::make_shared<ob::ConstrainedSpaceInformation>(space_);
        si_->setMotionValidator(std::make_shared<detail::GuardedMotionValidator>(si_, clock_));
    }

    ManifoldPlanning(const ManifoldPlanning &) = delete;
    ManifoldPlanning &operator=(const ManifoldPlanning &) = delete;

    ~ManifoldPlanning()
    {
        // Whatever happened, the space forgets the sampler allocator (and with it the recorder and guidance).
        if (hook_ != nullptr)
            hook_->setSamplerAllocator({});
    }

    /** \brief The space information of the motion task, for its validity checker. */
    const ompl::base::SpaceInformationPtr &getSpaceInformation() const { return si_; }
    /** \brief The atlas, when the task plans on one. */
    ompl::base::AtlasStateSpace *getAtlas() const { return atlas_; }
    /** \brief The constraint (nullptr: the joint space). */
    const ompl::base::ConstraintPtr &getConstraint() const { return constraint_; }

    /** \brief Sets the task's validity checker (the search guard wraps it) and sets the space information
        up. */
    void setValidityChecker(ompl::base::StateValidityCheckerPtr checker)
    {
        if (!checker)
            throw ompl::Exception("foliated::ManifoldPlanning: no validity checker");
        inner_ = std::move(checker);
        si_->setStateValidityChecker(std::make_shared<detail::SearchGuard>(si_, inner_, clock_));
        // Before setup(): setting it later marks the space information not set up, and the planner's setup()
        // would set it up again (a RealVectorStateSpace then draws another random projection from OMPL's
        // process-wide seed sequence, and every generator made after it gets another seed).
        si_->setValidStateSamplerAllocator([](const ompl::base::SpaceInformation *si)
                                           { return std::make_shared<GuidedValidStateSampler>(si); });
        si_->setup();
    }

    /** \brief Seconds since the clock of the time limit started. */
    double elapsed() const
    {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    }

    /** \brief Plans from \a start to the nearest reachable of \a goals (each n values), sampling from
        \a source with the charts at \a chartOrigins (the source is told which could be made, and their
        radius, before the first draw), every sample reported to \a recorder (may be null). \a stop, when
        given, ends the search within one state check (Status::Stopped). A failed search is a status; misuse
        and a planner error throw. */
    Result solve(const Eigen::VectorXd &start, const std::vector<Eigen::VectorXd> &goals,
                 std::shared_ptr<GuidanceSource> source, const std::vector<Eigen::VectorXd> &chartOrigins,
                 std::shared_ptr<SampleObserver> recorder,
                 const ompl::base::PlannerTerminationCondition *stop = nullptr)
    {
        namespace ob = ompl::base;
        namespace og = ompl::geometric;
        if (!inner_)
            throw ompl::Exception("foliated::ManifoldPlanning: setValidityChecker() before solve()");
        if (!source)
            throw ompl::Exception("foliated::ManifoldPlanning: no guidance source");
        if (static_cast<std::size_t>(start.size()) != n_ || goals.empty())
            throw ompl::Exception("foliated::ManifoldPlanning: a start of " + std::to_string(n_) +
                                  " values and at least one goal are required");
        for (const auto &g : goals)
            if (static_cast<std::size_t>(g.size()) != n_)
                throw ompl::Exception("foliated::ManifoldPlanning: a goal of " + std::to_string(g.size()) +
                                      " values, expected " + std::to_string(n_));
        for (const auto &c : chartOrigins)
            if (static_cast<std::size_t>(c.size()) != n_)
                throw ompl::Exception("foliated::ManifoldPlanning: a chart origin of " +
                                      std::to_string(c.size()) + " values, expected " + std::to_string(n_));
        Result r;
        goals_ = goals;
        scratch_ = si_->allocState();
        struct Release
        {
            ManifoldPlanning &self;
            ~Release() { self.release(); }
        } release{*this};

        for (std::size_t i = 0; i <= goals.size(); ++i)
            if (!checkEndpoint(i == 0 ? start : goals[i - 1], i, r))
                return r;
        if (atlas_ != nullptr && !anchorEndpoints(start, r))
            return r;

        // The guidance's charts, in its order (it draws chart indices by origin); it is told which it may
        // use.
        std::vector<TangentChart> charts;
        charts.reserve(chartOrigins.size());
        r.chartsUsable.assign(chartOrigins.size(), 0);
        for (std::size_t i = 0; i < chartOrigins.size(); ++i)
        {
            charts.push_back(makeTangentChart(constraint_.get(), chartOrigins[i], atlas_, s_.fullRank));
            r.chartsUsable[i] = charts.back().origin.allFinite() ? 1 : 0;
        }
        const double radius = !constraint_ ? 0.0 : (atlas_ != nullptr ? atlas_->getRho_s() : s_.chartRadius);
        source->setCharts(r.chartsUsable, radius);

        auto shared = std::make_shared<std::vector<TangentChart>>(std::move(charts));
        auto samplers = samplers_;
        hook_->setSamplerAllocator(
            [source, recorder, shared, samplers](const ob::StateSpace *space)
            {
                auto sampler = std::make_shared<GuidedStateSampler>(space, source, *shared, recorder);
                samplers->push_back(sampler);
                return sampler;
            });

        pdef_ = std::make_shared<ob::ProblemDefinition>(si_);
        setValues(scratch_, start);
        pdef_->addStartState(scratch_);
        auto goalStates = std::make_shared<ob::GoalStates>(si_);
        for (const auto &g : goals)
        {
            setValues(scratch_, g);
            goalStates->addState(scratch_);
        }
        pdef_->setGoal(goalStates);

        std::shared_ptr<detail::CountingRRTConnect> counting;
        if (s_.planner)
            planner_ = s_.planner(si_);
        else
        {
            counting = std::make_shared<detail::CountingRRTConnect>(si_);
            // Exact, and free of random pivots (GNAT's come from the process-wide seed sequence): the trees
            // grow the same way for the same samples whatever else runs in the process.
            counting->setNearestNeighbors<ompl::NearestNeighborsLinear>();
            if (s_.range > 0.0)
                counting->setRange(s_.range);
            planner_ = counting;
        }
        if (!planner_)
            throw ompl::Exception(
                "foliated::ManifoldPlanning: the motion planner allocator returned nullptr");
        planner_->setProblemDefinition(pdef_);
        planner_->setup();

        const double remaining = s_.timeLimit - elapsed();
        if (remaining <= 0.0)
        {
            fail(r, Status::Timeout, "the time limit was spent before planning started (chart anchoring)");
            return r;
        }
        const auto deadline = std::chrono::steady_clock::now() +
                              std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(remaining));
        // A path the dense re-check rejects (a chord grazing an obstacle between the states the search
        // checked) is not a solution: the search starts again, within the time that is left.
        std::string rejected;
        for (;;)
        {
            const double left = s_.timeLimit - elapsed();
            if (!(left > 0.0))
                break;
            clock_->begin(deadline, stop);
            ob::PlannerStatus status;
            {
                struct End
                {
                    detail::SearchClock &clock;
                    ~End() { clock.end(); }
                } end{*clock_};
                status = stop != nullptr ? planner_->solve(ob::plannerOrTerminationCondition(
                                               *stop, ob::timedPlannerTerminationCondition(left)))
                                         : planner_->solve(ob::timedPlannerTerminationCondition(left));
            }
            if (atlas_ != nullptr)
                r.atlasCharts = atlas_->getChartCount();
            if (counting)
                r.treeStates = counting->states();
            else
            {
                ob::PlannerData data(si_);
                planner_->getPlannerData(data);
                r.treeStates = data.numVertices();
            }
            if (stop != nullptr && (*stop)())
            {
                fail(r, Status::Stopped, "stopped by the termination condition");
                return r;
            }
            if (status == ob::PlannerStatus::TIMEOUT || status == ob::PlannerStatus::APPROXIMATE_SOLUTION)
                break;
            if (status != ob::PlannerStatus::EXACT_SOLUTION)
                throw std::runtime_error((counting ? std::string("RRT-Connect") : planner_->getName()) +
                                         ": " + status.asString());

            og::PathGeometric path(*pdef_->getSolutionPath()->as<og::PathGeometric>());
            if (s_.simplify)
                shortcut(path);
            finish(path, r);
            if (r.status != Status::PathRejected)
                return r;
            rejected = r.message;
            planner_->clear();
            pdef_->clearSolutionPaths();
        }
        if (!rejected.empty())
            fail(r, Status::PathRejected, rejected + " (and no other path within the time limit)");
        else
            fail(r, Status::Timeout, "no path within " + std::to_string(s_.timeLimit) + " s");
        return r;
    }

private:
    static void fail(Result &r, Status status, std::string message)
    {
        r.status = status;
        r.message = std::move(message);
    }

    double *values(ompl::base::State *s) const
    {
        return constraint_ ? s->as<ompl::base::ConstrainedStateSpace::StateType>()->data()
                           : s->as<ompl::base::RealVectorStateSpace::StateType>()->values;
    }
    const double *values(const ompl::base::State *s) const
    {
        return constraint_ ? s->as<ompl::base::ConstrainedStateSpace::StateType>()->data()
                           : s->as<ompl::base::RealVectorStateSpace::StateType>()->values;
    }
    void setValues(ompl::base::State *s, const Eigen::VectorXd &q) const
    {
        std::copy(q.data(), q.data() + n_, values(s));
    }

    /** Whether \a q is valid for the task's checker (the search guard lifted). */
    bool valid(const Eigen::VectorXd &q) const
    {
        setValues(scratch_, q);
        return inner_->isValid(scratch_);
    }

    std::string describe(const Eigen::VectorXd &q) const
    {
        return s_.describe ? s_.describe(q.data()) : std::string("invalid");
    }

    double violation(const Eigen::VectorXd &q) const
    {
        return s_.violation ? s_.violation(q.data()) : constraint_->distance(q);
    }

    /** Endpoint \a i (0 the start, i the goal i - 1); false (status set) when it is invalid or off the
        manifold. */
    bool checkEndpoint(const Eigen::VectorXd &q, std::size_t i, Result &r) const
    {
        const bool isStart = i == 0;
        const std::string who = isStart ? std::string("start") : "goal " + std::to_string(i - 1);
        r.index = isStart ? 0 : i - 1;
        if (!valid(q))
        {
            fail(r, isStart ? Status::StartInvalid : Status::GoalInvalid,
                 who + " configuration is invalid: " + describe(q));
            return false;
        }
        if (constraint_ && !constraint_->isSatisfied(q))
        {
            r.violation = violation(q);
            fail(r, isStart ? Status::StartOffManifold : Status::GoalOffManifold,
                 who + " configuration is off the manifold: |F| = " + std::to_string(r.violation) +
                     " > tolerance " + std::to_string(constraint_->getTolerance()));
            return false;
        }
        r.index = 0;
        return true;
    }

    /** Anchors start and goals in the atlas; false (status set) when one is degenerate. */
    bool anchorEndpoints(const Eigen::VectorXd &start, Result &r)
    {
        for (std::size_t i = 0; i <= goals_.size(); ++i)
        {
            const Eigen::VectorXd &q = i == 0 ? start : goals_[i - 1];
            const std::string who = i == 0 ? std::string("start") : "goal " + std::to_string(i - 1);
            r.index = i == 0 ? 0 : i - 1;
            if (!(s_.fullRank ? s_.fullRank(q.data()) : fullRank(*constraint_, q)))
            {
                fail(r, Status::DegenerateChart,
                     "the constraint Jacobian is rank deficient at the " + who +
                         ": no atlas chart can be made there");
                return false;
            }
            setValues(scratch_, q);
            try
            {
                atlas_->anchorChart(scratch_);
            }
            catch (const ompl::Exception &e)
            {
                fail(r, Status::DegenerateChart, "atlas chart at the " + who + ": " + e.what());
                return false;
            }
        }
        r.index = 0;
        return true;
    }

    // Random shortcuts (a pair of path states joined by the space's own motion check replaces the states
    // between them), drawn from a generator seeded by the settings rather than OMPL's PathSimplifier, whose
    // generator comes from the process-wide seed sequence. Stops early only when the time limit is reached.
    void shortcut(ompl::geometric::PathGeometric &path) const
    {
        std::mt19937_64 rng(s_.seed ^ 0x5bd1e9955bd1e995ULL);
        auto &states = path.getStates();
        const std::size_t attempts = std::min<std::size_t>(4 * states.size() + 20, 400);
        for (std::size_t a = 0; a < attempts && states.size() > 2; ++a)
        {
            if (elapsed() > s_.timeLimit)
                break;
            const std::size_t i = std::uniform_int_distribution<std::size_t>(0, states.size() - 3)(rng);
            const std::size_t j = std::uniform_int_distribution<std::size_t>(i + 2, states.size() - 1)(rng);
            if (!si_->checkMotion(states[i], states[j]))
                continue;
            for (std::size_t k = i + 1; k < j; ++k) si_->freeState(states[k]);
            states.erase(states.begin() + static_cast<std::ptrdiff_t>(i + 1),
                         states.begin() + static_cast<std::ptrdiff_t>(j));
        }
    }

    // Checks the chord from a to b at checkStep and b itself, refining a chord that leaves the manifold with
    // projected midpoints (at most `depth` bisections). Appends the states after a up to b to `out`.
    bool refine(const Eigen::VectorXd &a, const Eigen::VectorXd &b, int depth,
                std::vector<Eigen::VectorXd> &out, std::string &why) const
    {
        const double d = detail::maxAbs(a, b);
        if (constraint_ && d > 2.0 * s_.waypointStep + 1e-12)
        {
            why = "discontinuity: consecutive waypoints differ by " + std::to_string(d) + " rad";
            return false;
        }
        // ceil(d / checkStep) points at j / m: the grid of the independent verifier (src/verify/, the same
        // formula with its step, 0.01 rad = the default checkStep), so a grazing contact cannot pass here and
        // fail there.
        const int m = std::max(1, static_cast<int>(std::ceil(d / s_.checkStep)));
        Eigen::VectorXd x(static_cast<Eigen::Index>(n_));
        bool chordOnManifold = true;
        for (int j = 1; j <= m; ++j)
        {
            x = a + (b - a) * (static_cast<double>(j) / m);
            if (!valid(x))
            {
                why = (j == m ? "waypoint " : "between waypoints: ") + describe(x);
                return false;
            }
            if (constraint_ && !constraint_->isSatisfied(x))
            {
                if (j == m)
                {
                    why = "waypoint off the manifold: |F| = " + std::to_string(violation(x));
                    return false;
                }
                chordOnManifold = false;
                break;
            }
        }
        if (chordOnManifold)
        {
            out.push_back(b);
            return true;
        }
        if (depth == 0)
        {
            why =
                "the chord between two waypoints leaves the manifold (|F| > tolerance) even after refinement";
            return false;
        }
        Eigen::VectorXd mid = 0.5 * (a + b);
        if (!constraint_->project(mid))
        {
            why = "projection failed while refining the path";
            return false;
        }
        return refine(a, mid, depth - 1, out, why) && refine(mid, b, depth - 1, out, why);
    }

    // Densifies the path (along the constrained space's geodesic, then linear + projected steps of at most
    // waypointStep per joint between geodesic states), re-checks it densely (every waypoint and the chords
    // between them, collision and constraint) and stores it with the reached goal; PathRejected otherwise.
    void finish(ompl::geometric::PathGeometric &path, Result &r) const
    {
        const auto N = static_cast<Eigen::Index>(n_);
        std::vector<Eigen::VectorXd> coarse;
        for (std::size_t i = 0; i < path.getStateCount(); ++i)
            coarse.emplace_back(Eigen::Map<const Eigen::VectorXd>(values(path.getState(i)), N));
        if (coarse.empty())
            throw std::runtime_error("the motion planner returned an empty path");

        std::vector<Eigen::VectorXd> dense{coarse.front()};
        std::string why;
        if (constraint_)
        {
            for (std::size_t i = 0; i + 1 < coarse.size(); ++i)
            {
                std::vector<Eigen::VectorXd> pts;
                std::vector<ompl::base::State *> geodesic;
                // A failed geodesic leaves the rest of the segment to the projected steps below.
                (void)constrained_->discreteGeodesic(path.getState(i), path.getState(i + 1), true, &geodesic);
                for (ompl::base::State *s : geodesic)
                {
                    Eigen::VectorXd p = Eigen::Map<const Eigen::VectorXd>(values(s), N);
                    const Eigen::VectorXd &last = pts.empty() ? coarse[i] : pts.back();
                    if (detail::maxAbs(last, p) > 1e-12)
                        pts.push_back(p);
                    si_->freeState(s);
                }
                if (pts.empty() || detail::maxAbs(pts.back(), coarse[i + 1]) > 1e-12)
                    pts.push_back(coarse[i + 1]);
                Eigen::VectorXd prev = coarse[i];
                for (const auto &p : pts)
                {
                    const double d = detail::maxAbs(prev, p);
                    const int m = std::max(1, static_cast<int>(std::ceil(d / s_.waypointStep)));
                    for (int j = 1; j < m; ++j)
                    {
                        Eigen::VectorXd x = prev + (p - prev) * (static_cast<double>(j) / m);
                        if (!constraint_->project(x))
                        {
                            fail(r, Status::PathRejected,
                                 "projection failed while densifying segment " + std::to_string(i) +
                                     " of the path");
                            return;
                        }
                        dense.push_back(x);
                    }
                    dense.push_back(p);
                    prev = p;
                }
            }
        }
        else
        {
            dense.assign(coarse.begin(), coarse.end());
        }

        if (!valid(dense.front()))
        {
            fail(r, Status::PathRejected, "path rejected: first waypoint " + describe(dense.front()));
            return;
        }
        std::vector<Eigen::VectorXd> checked{dense.front()};
        for (std::size_t i = 0; i + 1 < dense.size(); ++i)
            if (!refine(dense[i], dense[i + 1], 6, checked, why))
            {
                fail(r, Status::PathRejected, "path rejected at segment " + std::to_string(i) + ": " + why);
                return;
            }

        // The reached goal: the one nearest to the last waypoint (RRT-Connect ends exactly on one).
        std::size_t best = 0;
        double bestD = std::numeric_limits<double>::infinity();
        for (std::size_t g = 0; g < goals_.size(); ++g)
        {
            const double d = (goals_[g] - checked.back()).norm();
            if (d < bestD)
            {
                bestD = d;
                best = g;
            }
        }
        r.index = best;
        r.path.clear();
        r.path.reserve(checked.size() * n_);
        for (const auto &w : checked) r.path.insert(r.path.end(), w.data(), w.data() + N);
        r.status = Status::Solved;
        r.message.clear();
    }

    /** Ends the task: the draws counted, the planner, problem and samplers released, the allocator unhooked
        (no ownership cycle through the space). */
    void release()
    {
        for (const auto &s : *samplers_)
        {
            uniform_ += s->getSampleCount();
            near_ += s->getNearSampleCount();
            gaussian_ += s->getGaussianSampleCount();
        }
        planner_.reset();
        pdef_.reset();
        hook_->setSamplerAllocator({});
        samplers_->clear();
        if (scratch_ != nullptr)
            si_->freeState(scratch_);
        scratch_ = nullptr;
    }

public:
    /** \brief Guided draws of the solve so far, by sampler call (counted when solve() returns). */
    std::size_t uniformDraws() const { return uniform_; }
    std::size_t nearDraws() const { return near_; }
    std::size_t gaussianDraws() const { return gaussian_; }

private:
    Settings s_;
    std::chrono::steady_clock::time_point t0_;
    ompl::base::ConstraintPtr constraint_;
    std::size_t n_;
    std::shared_ptr<detail::SearchClock> clock_;
    ompl::base::StateSpacePtr space_;
    ompl::base::ConstrainedStateSpace *constrained_{nullptr};
    ompl::base::AtlasStateSpace *atlas_{nullptr};
    SamplerAllocatorHook *hook_{nullptr};
    ompl::base::SpaceInformationPtr si_;
    ompl::base::StateValidityCheckerPtr inner_;
    ompl::base::ProblemDefinitionPtr pdef_;
    ompl::base::PlannerPtr planner_;
    std::vector<Eigen::VectorXd> goals_;
    mutable ompl::base::State *scratch_{nullptr};
    std::shared_ptr<std::vector<std::shared_ptr<GuidedStateSampler>>> samplers_{
        std::make_shared<std::vector<std::shared_ptr<GuidedStateSampler>>>()};
    std::size_t uniform_{0}, near_{0}, gaussian_{0};
};
}  // namespace foliated

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#endif
