/* FoliatedRepMap (and MTG, ALEF) as an ompl::base::Planner (BSD-3-Clause, part of the `foliated` project). */

#ifndef FOLIATED_FOLIATED_REP_MAP_
#define FOLIATED_FOLIATED_REP_MAP_

#include <foliated.h>
#include <ompl/base/Planner.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/util/Console.h>
#include <ompl/util/Exception.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "foliated/FoliatedPlanner.h"
#include "foliated/ManifoldMotion.h"
#include "foliated/foliated.hpp"

namespace foliated
{
/** \brief One segment of a FoliatedRepMap solution: the manifold it lies in, that manifold's constraint
    (nullptr for a free manifold) and its waypoints. Consecutive segments meet at an intersection. */
struct RepMapSegment
{
    foliated_manifold manifold{};
    ompl::base::ConstraintPtr constraint;
    std::vector<std::vector<double>> waypoints;
};

/** \brief The paper's task planners (FoliatedRepMap and its Atlas and Dynamic variants, MTG, ALEF) as an
    ompl::base::Planner, for SimpleSetup::setPlanner and ompl::tools::Benchmark::addPlanner.

    Built from the SpaceInformation of the joint space (a RealVectorStateSpace whose dimension and bounds are
    the problem's), a foliated::Problem (foliations, intersections; its queries are not used), a Gmm (for the
    `repmap*` variants), a constraint factory and a validity factory (see ManifoldMotion). The start and goal
    states come from the ProblemDefinition (the first start state; a GoalState, or the first state of a
    GoalStates); setStartManifold() and setGoalManifold() say which manifolds they lie in. solve() honours the
    termination condition also inside a motion task (within one state check). The solution is a PathGeometric
    of joint-space states, the segments one after another (segments() gives them with their manifolds and
    constraints).

    A multi-manifold path must not be simplified in the joint space: a shortcut between two manifolds leaves
    both. Turn simplification off (Benchmark::Request::simplify = false; do not call
    SimpleSetup::simplifySolution).

    Parameters (declareParam, so that benchmarks set them by name): `motion_time` (s, per motion task, default
    1), `max_attempts` (motion tasks of the authors' loop, default 50), `range` (RRT-Connect's, 0 = OMPL's
    choice), `rho` (radius of the tangent balls chart points are drawn from, default 0.4), `seed` (of the
    first solve; each solve adds one), `keep_experience` (0/1), and for the `repmap*` variants the tunables
    of foliated_planner_set_param (`sample_ratio`, the penalties `p_small`, `p_large`, `failure_penalty`,
   ...).

    @par External documentation
    "Motion Planning in Foliated Manifolds using Repetition Roadmap" (the project's `paper/`). */
class FoliatedRepMap : public ompl::base::Planner
{
public:
    using ConstraintFactory = ManifoldMotion::ConstraintFactory;
    using ValidityFactory = ManifoldMotion::ValidityFactory;

    /** \brief Task planner \a variant (`repmap`, `repmap-dynamic`, `repmap-atlas`, `repmap-atlas-dynamic`,
        `mtg`, `alef`) over \a problem in the joint space of \a si. Throws ompl::Exception when the space is
        not a RealVectorStateSpace of the problem's dimension and bounds; foliated::Error when the library
        rejects the planner (an unknown name, a missing or mismatched GMM). */
    FoliatedRepMap(const ompl::base::SpaceInformationPtr &si, const Problem &problem, const Gmm *gmm,
                   ConstraintFactory constraints, ValidityFactory validity,
                   const std::string &variant = "repmap")
        : ompl::base::Planner(si, plannerName(variant)),
          variant_(variant),
          planner_(variant, problem, gmm),
          motion_(constraints, std::move(validity), bounds(si, problem, true), bounds(si, problem, false)),
          constraintFactory_(std::move(constraints))
    {
        const foliated_problem_info info = problem.info();
        dof_ = info.dof;
        for (std::size_t f = 0; f < info.foliations; ++f)
        {
            std::size_t size = 0;
            check(foliated_problem_foliation_size(problem.get(), f, &size));
            foliationSizes_.push_back(size);
        }
        for (std::size_t i = 0; i < info.intersections; ++i)
        {
            Intersection x;
            x.q.resize(dof_);
            check(foliated_problem_intersection(problem.get(), i, &x.a, &x.b, x.q.data(), dof_));
            intersections_.push_back(std::move(x));
        }

        specs_.approximateSolutions = false;
        specs_.optimizingPaths = false;
        specs_.multithreaded = false;
        specs_.directed = true;
        specs_.canReportIntermediateSolutions = false;

        declareParam<double>("motion_time", this, &FoliatedRepMap::setMotionTime,
                             &FoliatedRepMap::getMotionTime, "0.01:0.1:10.");
        declareParam<unsigned int>("max_attempts", this, &FoliatedRepMap::setMaxAttempts,
                                   &FoliatedRepMap::getMaxAttempts, "1:1:500");
        declareParam<double>("range", this, &FoliatedRepMap::setRange, &FoliatedRepMap::getRange,
                             "0.:0.05:5.");
        declareParam<double>("rho", this, &FoliatedRepMap::setChartRadius, &FoliatedRepMap::getChartRadius,
                             "0.05:0.05:2.");
        declareParam<unsigned int>("seed", this, &FoliatedRepMap::setSeed, &FoliatedRepMap::getSeed,
                                   "0:1:1000");
        declareParam<bool>("keep_experience", this, &FoliatedRepMap::setKeepExperience,
                           &FoliatedRepMap::getKeepExperience, "0,1");
        if (variant_.rfind("repmap", 0) == 0)
            for (const char *name :
                 {"sample_ratio", "p_small", "p_large", "failure_penalty", "within_cost", "intersection_cost",
                  "atlas_similarity", "dynamic_threshold", "dynamic_growth", "dynamic_initial", "max_goals"})
            {
                const std::string key = name;
                params_.declareParam<double>(
                    key, [this, key](double v) { setTunable(key, v); },
                    [this, key] { return getTunable(key); });
            }

        addPlannerProgressProperty("attempts INTEGER", [this] { return std::to_string(attempts_.load()); });
        addPlannerProgressProperty("motion tasks INTEGER", [this]
                                   { return std::to_string(motion_.motionTasks() - tasksBefore_.load()); });
        addPlannerProgressProperty("roadmap nodes INTEGER",
                                   [this] { return std::to_string(roadmap_.load()); });
    }

    ~FoliatedRepMap() override = default;

    /** \brief The manifold the ProblemDefinition's start state lies in. Throws ompl::Exception when it is
        not a manifold of the problem. */
    void setStartManifold(const foliated_manifold &m)
    {
        checkManifold(m, "setStartManifold");
        start_ = m;
        startSet_ = true;
    }

    /** \brief The manifold the ProblemDefinition's goal state lies in. */
    void setGoalManifold(const foliated_manifold &m)
    {
        checkManifold(m, "setGoalManifold");
        goal_ = m;
        goalSet_ = true;
    }

    /** \brief Manifold \a m is the whole joint space: its constraint factory may return nullptr (otherwise
        nullptr is an ompl::Exception of solve()). */
    void declareFree(const foliated_manifold &m) { motion_.declareFree(m); }

    /** \brief The OMPL planner of every motion task (RRT-Connect when empty). */
    void setMotionPlannerAllocator(ompl::base::PlannerAllocator allocator)
    {
        motion_.setPlannerAllocator(std::move(allocator));
    }

    /** \brief The state space of every constrained motion task: the variant's choice (default; see
        ManifoldMotion::Space::Variant: the Atlas variants plan the manifolds of a foliation declared thin,
        Problem::setThin, on an AtlasStateSpace, every other on a ProjectedStateSpace), or Projected or Atlas
        for every task of every variant. */
    void setMotionSpace(ManifoldMotion::Space space) { motion_.setSpace(space); }
    ManifoldMotion::Space getMotionSpace() const { return motion_.getSpace(); }

    /** \brief Guided draws of every motion task since construction, by sampler call (sampleUniform,
        sampleUniformNear, sampleGaussian): the guidance reaches whichever of them the motion planner uses. */
    ManifoldMotion::GuidedSamples guidedSamples() const { return motion_.guidedSamples(); }

    /** \brief Motion tasks planned on an AtlasStateSpace since construction. */
    std::size_t atlasMotionTasks() const { return motion_.atlasTasks(); }

    void setMotionTime(double t)
    {
        if (!(t > 0.0) || !std::isfinite(t))
            throw ompl::Exception(getName() + ": motion_time must be a positive number of seconds");
        options_.motion_time = t;
    }
    double getMotionTime() const { return options_.motion_time; }
    void setMaxAttempts(unsigned int n)
    {
        if (n == 0)
            throw ompl::Exception(getName() + ": max_attempts must be at least 1");
        options_.max_attempts = n;
    }
    unsigned int getMaxAttempts() const { return options_.max_attempts; }
    void setRange(double r)
    {
        if (!(r >= 0.0))
            throw ompl::Exception(getName() + ": range must be >= 0");
        motion_.setRange(r);
    }
    double getRange() const { return motion_.getRange(); }
    void setChartRadius(double rho) { motion_.setChartRadius(rho); }
    double getChartRadius() const { return motion_.getChartRadius(); }
    void setSeed(unsigned int seed) { seed_ = seed; }
    unsigned int getSeed() const { return static_cast<unsigned int>(seed_); }
    void setKeepExperience(bool keep) { options_.keep_experience = keep ? 1 : 0; }
    bool getKeepExperience() const { return options_.keep_experience != 0; }

    /** \brief Sets a tunable of the task planner (foliated_planner_set_param); forgets its experience. */
    void setTunable(const std::string &name, double value)
    {
        const foliated_status s = foliated_planner_set_param(planner_.get(), name.c_str(), value);
        if (s != FOLIATED_OK)
            throw ompl::Exception(getName() + ": " + foliated_last_error());
    }
    double getTunable(const std::string &name) const
    {
        double v = 0.0;
        const foliated_status s = foliated_planner_get_param(planner_.get(), name.c_str(), &v);
        if (s != FOLIATED_OK)
            throw ompl::Exception(getName() + ": " + foliated_last_error());
        return v;
    }

    void setup() override
    {
        ompl::base::Planner::setup();
        bounds(si_, nullptr, true);  // the space may have changed since construction
    }

    void clear() override
    {
        ompl::base::Planner::clear();
        segments_.clear();
    }

    ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition &ptc) override
    {
        namespace ob = ompl::base;
        checkValidity();
        if (!startSet_ || !goalSet_)
            throw ompl::Exception(getName() +
                                  ": call setStartManifold() and setGoalManifold() before solve()");
        if (pdef_->getStartStateCount() == 0)
            throw ompl::Exception(getName() + ": the problem definition has no start state");
        if (pdef_->getStartStateCount() > 1)
            OMPL_WARN("%s: %u start states; planning from the first", getName().c_str(),
                      pdef_->getStartStateCount());
        const ob::State *goalState = nullptr;
        if (const auto *g = dynamic_cast<const ob::GoalState *>(pdef_->getGoal().get()))
            goalState = g->getState();
        else if (const auto *gs = dynamic_cast<const ob::GoalStates *>(pdef_->getGoal().get());
                 gs != nullptr && gs->getStateCount() > 0)
            goalState = gs->getState(0);
        if (goalState == nullptr)
            throw ompl::Exception(getName() + ": the goal must be a GoalState (or a GoalStates)");
        const auto values = [this](const ob::State *s)
        {
            const double *v = s->as<ob::RealVectorStateSpace::StateType>()->values;
            return std::vector<double>(v, v + dof_);
        };
        const std::vector<double> start = values(pdef_->getStartState(0)), goal = values(goalState);

        foliated_options options = options_;
        options.seed = seed_ + solves_;
        options.query_time = 0.0;  // the termination condition bounds the query
        ++solves_;
        tasksBefore_ = motion_.motionTasks();
        attempts_ = 0;
        OMPL_INFORM("%s: planning from manifold <%zu, %zu> to <%zu, %zu>", getName().c_str(),
                    start_.foliation, start_.co_parameter, goal_.foliation, goal_.co_parameter);
        const Solution solution = motion_.run(
            [&](foliated_motion_fn fn, void *user, foliated_solution **out)
            {
                return foliated_planner_solve_between_with(planner_.get(), start_, start.data(), goal_,
                                                           goal.data(), dof_, &options, fn, user, out);
            },
            ptc);
        const foliated_solution_info info = solution.info();
        attempts_ = info.attempts;
        roadmap_ = info.roadmap_used;
        segments_.clear();
        if (info.success == 0)
        {
            OMPL_INFORM("%s: no solution after %zu attempt(s), %zu motion task(s): %s", getName().c_str(),
                        info.attempts, info.motion_tasks, solution.failure().c_str());
            return ob::PlannerStatus::TIMEOUT;
        }
        auto path = std::make_shared<ompl::geometric::PathGeometric>(si_);
        ob::State *state = si_->allocState();
        for (const Segment &s : solution.segments())
        {
            RepMapSegment seg;
            seg.manifold = s.manifold;
            seg.waypoints = s.waypoints;
            seg.constraint = constraintOf(s.manifold);
            for (std::size_t w = 0; w < s.waypoints.size(); ++w)
            {
                if (w == 0 && path->getStateCount() > 0)
                    continue;  // the intersection, already the last state of the previous segment
                std::copy(s.waypoints[w].begin(), s.waypoints[w].end(),
                          state->as<ob::RealVectorStateSpace::StateType>()->values);
                path->append(state);
            }
            segments_.push_back(std::move(seg));
        }
        si_->freeState(state);
        OMPL_INFORM("%s: solved with %zu segment(s) after %zu attempt(s), %zu motion task(s), %.3f s",
                    getName().c_str(), segments_.size(), info.attempts, info.motion_tasks,
                    info.planning_time_s);
        pdef_->addSolutionPath(path, false, 0.0, getName());
        return ob::PlannerStatus::EXACT_SOLUTION;
    }

    /** \brief The task graph: a vertex per intersection (its configuration; tag = its index), the start and
        goal states of the problem definition (tagged -1 and -2), and an edge between two of them that lie in
       a common manifold, weighted by their joint-space distance (no PlannerData properties: Benchmark copies
       them into its run properties, whose names must carry a type). */
    void getPlannerData(ompl::base::PlannerData &data) const override
    {
        namespace ob = ompl::base;
        ompl::base::Planner::getPlannerData(data);
        struct Node
        {
            const ob::State *state;
            std::vector<foliated_manifold> in;
            int tag;
        };
        std::vector<Node> nodes;
        graphStates_.clear();
        for (std::size_t i = 0; i < intersections_.size(); ++i)
        {
            auto st = std::make_shared<ob::ScopedState<>>(si_->getStateSpace());
            std::copy(intersections_[i].q.begin(), intersections_[i].q.end(),
                      (*st)->as<ob::RealVectorStateSpace::StateType>()->values);
            graphStates_.push_back(st);
            nodes.push_back({st->get(), {intersections_[i].a, intersections_[i].b}, static_cast<int>(i)});
        }
        const bool start = pdef_ && pdef_->getStartStateCount() > 0 && startSet_;
        if (start)
            nodes.push_back({pdef_->getStartState(0), {start_}, -1});
        const ob::State *goalState = nullptr;
        if (pdef_ && goalSet_)
            if (const auto *g = dynamic_cast<const ob::GoalState *>(pdef_->getGoal().get()))
                goalState = g->getState();
        if (goalState != nullptr)
            nodes.push_back({goalState, {goal_}, -2});
        std::vector<unsigned int> index;
        for (const Node &n : nodes)
        {
            const unsigned int v = n.tag == -1   ? data.addStartVertex(ob::PlannerDataVertex(n.state, n.tag))
                                   : n.tag == -2 ? data.addGoalVertex(ob::PlannerDataVertex(n.state, n.tag))
                                                 : data.addVertex(ob::PlannerDataVertex(n.state, n.tag));
            index.push_back(v);
        }
        for (std::size_t a = 0; a < nodes.size(); ++a)
            for (std::size_t b = a + 1; b < nodes.size(); ++b)
                for (const auto &m : nodes[a].in)
                    if (std::find(nodes[b].in.begin(), nodes[b].in.end(), m) != nodes[b].in.end())
                    {
                        const double w = si_->distance(nodes[a].state, nodes[b].state);
                        data.addEdge(index[a], index[b], ob::PlannerDataEdge(), ob::Cost(w));
                        data.addEdge(index[b], index[a], ob::PlannerDataEdge(), ob::Cost(w));
                        break;
                    }
    }

    /** \brief The segments of the last solution (empty after a failed solve or clear()). */
    const std::vector<RepMapSegment> &segments() const { return segments_; }

    /** \brief The task planner's name (`repmap`, ...). */
    const std::string &variant() const { return variant_; }

    /** \brief The OMPL planner name of a variant: FoliatedRepMap, FoliatedRepMapDynamic, FoliatedRepMapAtlas,
        FoliatedRepMapAtlasDynamic, MTG, ALEF. */
    static std::string plannerName(const std::string &variant)
    {
        if (variant == "repmap")
            return "FoliatedRepMap";
        if (variant == "repmap-dynamic")
            return "FoliatedRepMapDynamic";
        if (variant == "repmap-atlas")
            return "FoliatedRepMapAtlas";
        if (variant == "repmap-atlas-dynamic")
            return "FoliatedRepMapAtlasDynamic";
        if (variant == "mtg")
            return "MTG";
        if (variant == "alef")
            return "ALEF";
        throw ompl::Exception("foliated::FoliatedRepMap: unknown planner `" + variant +
                              "` (repmap, repmap-dynamic, repmap-atlas, repmap-atlas-dynamic, mtg, alef)");
    }

private:
    struct Intersection
    {
        foliated_manifold a{}, b{};
        std::vector<double> q;
    };

    /** The lower (\a low) or upper bounds of \a si's joint space, checked against \a problem's (when given).
     */
    static std::vector<double> bounds(const ompl::base::SpaceInformationPtr &si, const Problem *problem,
                                      bool low)
    {
        const auto *rv = dynamic_cast<const ompl::base::RealVectorStateSpace *>(si->getStateSpace().get());
        if (rv == nullptr)
            throw ompl::Exception(
                "foliated::FoliatedRepMap: the space information must be over a "
                "RealVectorStateSpace (the joint space)");
        const auto &b = rv->getBounds();
        if (problem != nullptr)
        {
            const std::size_t n = problem->info().dof;
            if (rv->getDimension() != n)
                throw ompl::Exception("foliated::FoliatedRepMap: the joint space has dimension " +
                                      std::to_string(rv->getDimension()) + ", but the problem has " +
                                      std::to_string(n) + " joints");
            checkBounds(*problem, b.low, b.high, "foliated::FoliatedRepMap");
        }
        return low ? b.low : b.high;
    }
    static std::vector<double> bounds(const ompl::base::SpaceInformationPtr &si, const Problem &problem,
                                      bool low)
    {
        return bounds(si, &problem, low);
    }

    void checkManifold(const foliated_manifold &m, const char *who) const
    {
        if (m.foliation >= foliationSizes_.size() || m.co_parameter >= foliationSizes_[m.foliation])
            throw ompl::Exception(getName() + "::" + who + ": manifold " + detail::manifoldName(m) +
                                  " is not in the problem");
    }

    ompl::base::ConstraintPtr constraintOf(const foliated_manifold &m) const
    {
        return constraintFactory_ ? constraintFactory_(m) : nullptr;
    }

    std::string variant_;
    foliated::Planner planner_;
    ManifoldMotion motion_;
    ConstraintFactory constraintFactory_;
    std::size_t dof_{0};
    std::vector<std::size_t> foliationSizes_;
    std::vector<Intersection> intersections_;
    foliated_manifold start_{}, goal_{};
    bool startSet_{false}, goalSet_{false};
    foliated_options options_{defaultOptions()};
    std::uint64_t seed_{0};
    std::uint64_t solves_{0};
    std::vector<RepMapSegment> segments_;
    std::atomic<std::size_t> attempts_{0}, roadmap_{0}, tasksBefore_{0};
    mutable std::vector<std::shared_ptr<ompl::base::ScopedState<>>> graphStates_;
};

/** \brief A shared pointer to a FoliatedRepMap. */
using FoliatedRepMapPtr = std::shared_ptr<FoliatedRepMap>;
}  // namespace foliated

#endif
