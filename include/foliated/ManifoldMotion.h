/* Planning one motion task of a foliated problem with OMPL, over an application's own constraints and
   validity checkers (BSD-3-Clause, part of the `foliated` project). */

#ifndef FOLIATED_MANIFOLD_MOTION_
#define FOLIATED_MANIFOLD_MOTION_

#include <foliated.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/Planner.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>
#include <ompl/util/Exception.h>

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "foliated/GuidedStateSampler.h"
#include "foliated/ManifoldPlanning.h"
#include "foliated/foliated.hpp"

namespace foliated
{
/** \brief The guidance of one motion task (foliated_sampler of the C ABI) as a GuidanceSource. Owns the
    sampler handle. Usable by an application's own motion callback. */
class TaskGuidance : public GuidanceSource
{
public:
    /** \brief The guidance of \a task, seeded with the task's seed. Throws foliated::Error on failure. */
    explicit TaskGuidance(const foliated_motion_task *task)
    {
        foliated_sampler *raw = nullptr;
        check(foliated_sampler_create(task, &raw));
        sampler_.reset(raw);
    }

    /** \brief Tells the guidance which chart seeds became charts and their tangent balls' radius
        (foliated_sampler_set_charts; nothing to tell for a task without chart seeds, and no radius to give
        when none became a chart). Throws foliated::Error when the call fails. */
    void setCharts(const std::vector<std::uint8_t> &usable, double radius) override
    {
        if (usable.empty())
            return;
        const bool any = std::find(usable.begin(), usable.end(), 1) != usable.end();
        check(foliated_sampler_set_charts(sampler_.get(), usable.data(), usable.size(), any ? radius : 1.0));
    }

    GuidedDraw draw(double *q, std::size_t n, double *u, std::size_t k) override
    {
        std::int64_t chart = -1;
        GuidedDraw d;
        if (foliated_sampler_draw(sampler_.get(), q, n, u, k, &chart) != FOLIATED_OK)
            return d;  // Failed: GuidedStateSampler throws
        if (chart < 0)
            d.kind = GuidedDraw::Kind::Configuration;
        else
        {
            d.kind = GuidedDraw::Kind::ChartPoint;
            d.chart = static_cast<std::size_t>(chart);
        }
        return d;
    }

    /** \brief The C handle. */
    foliated_sampler *get() { return sampler_.get(); }

private:
    detail::Handle<foliated_sampler, foliated_sampler_free> sampler_;
};

/** \brief Reports every sample of a motion task with its status (paper Sec. V-A.3) into its
    foliated_motion_result, with the statuses of SampleRecorder: a sample the checker rejects is an
    environment collision, a valid one off the manifold (before projection) a constraint violation, a failed
    projection (or one that ends outside the bounds) a projection failure.

    Holds neither the space information nor the checker (no ownership cycle through the space's sampler
    allocator): both must outlive the recorder's use, i.e. the motion task. Usable by an application's own
    motion callback. */
class TaskRecorder : public SampleRecorder
{
public:
    /** \brief Records into \a result; states of \a si (its ambient dimension \a n) are checked with
        \a checker (si's own checker when null). */
    TaskRecorder(foliated_motion_result *result, const ompl::base::SpaceInformation *si, std::size_t n,
                 const ompl::base::StateValidityChecker *checker = nullptr)
        : r_(result), si_(si), checker_(checker), n_(n), state_(si->allocState())
    {
        constrained_ =
            dynamic_cast<const ompl::base::ConstrainedStateSpace *>(si->getStateSpace().get()) != nullptr;
    }
    ~TaskRecorder() override { si_->freeState(state_); }
    TaskRecorder(const TaskRecorder &) = delete;
    TaskRecorder &operator=(const TaskRecorder &) = delete;

    StateClass classify(const double *q) override
    {
        double *x = constrained_ ? state_->as<ompl::base::ConstrainedStateSpace::StateType>()->data()
                                 : state_->as<ompl::base::RealVectorStateSpace::StateType>()->values;
        std::copy(q, q + n_, x);
        if (!si_->satisfiesBounds(state_))
            return StateClass::OutOfBounds;
        const bool valid = checker_ != nullptr ? checker_->isValid(state_) : si_->isValid(state_);
        return valid ? StateClass::Valid : StateClass::Invalid;
    }

    void record(const double *q, int stage, int status) override
    {
        foliated_motion_result_add_sample(r_, q, n_, stage, status);
    }

private:
    foliated_motion_result *r_;
    const ompl::base::SpaceInformation *si_;
    const ompl::base::StateValidityChecker *checker_;
    std::size_t n_;
    ompl::base::State *state_;
    bool constrained_{false};
};

/** \brief A StateValidityChecker from a function of the configuration, for the ambient space and for
    constrained spaces over it alike. */
class ConfigurationValidityChecker : public ompl::base::StateValidityChecker
{
public:
    /** \brief \a valid gets the configuration's \a dof values. */
    ConfigurationValidityChecker(const ompl::base::SpaceInformationPtr &si,
                                 std::function<bool(const double *)> valid)
        : ompl::base::StateValidityChecker(si), valid_(std::move(valid))
    {
        constrained_ =
            dynamic_cast<const ompl::base::ConstrainedStateSpace *>(si->getStateSpace().get()) != nullptr;
    }

    bool isValid(const ompl::base::State *state) const override
    {
        const double *q = constrained_ ? state->as<ompl::base::ConstrainedStateSpace::StateType>()->data()
                                       : state->as<ompl::base::RealVectorStateSpace::StateType>()->values;
        return valid_(q);
    }

private:
    std::function<bool(const double *)> valid_;
    bool constrained_{false};
};

namespace detail
{
inline std::string manifoldName(const foliated_manifold &m)
{
    return "<" + std::to_string(m.foliation) + ", " + std::to_string(m.co_parameter) + ">";
}
}  // namespace detail

/** \brief Plans the motion tasks of a foliated problem with OMPL over the application's constraints and
    validity checkers: the C++ side of foliated_planner_solve_with, shared by FoliatedPlanner and
    FoliatedRepMap.

    Each task is planned by ManifoldPlanning (ManifoldPlanning.h), the one implementation of one-manifold
    planning that the `foliated` binary uses too: on a ProjectedStateSpace, or an AtlasStateSpace when the
   task planner asks for an atlas (setSpace() overrides the choice), over the joint bounds; or in the joint
   space itself for a manifold declared free. The motion planner is RRT-Connect unless setPlannerAllocator()
   gives another OMPL planner (KPIECE1, BiTRRT, PRM, ...). It samples through GuidedStateSampler from the
   task's guidance (TaskGuidance), whichever of sampleUniform, sampleUniformNear and sampleGaussian it calls,
   and through a GuidedValidStateSampler when it asks for valid samples; every sample is reported with its
   status (TaskRecorder). The endpoints are checked first; the search is guarded by the task's time limit and
   the termination condition; the path is shortcut, densified and re-checked (validity and constraint) on the
    grid of ManifoldPlanningSettings::checkStep before it is reported (settings() holds these tunables).

    Misuse (a constraint of the wrong ambient dimension, a missing factory result, bounds of the wrong length)
    throws ompl::Exception out of solve(); a failed search is a failed motion task, not an error. */
class ManifoldMotion
{
public:
    /** \brief A manifold's constraint; nullptr only for a manifold declared free (declareFree). */
    using ConstraintFactory = std::function<ompl::base::ConstraintPtr(const foliated_manifold &)>;
    /** \brief A manifold's validity checker for the space information of its motion task. */
    using ValidityFactory = std::function<ompl::base::StateValidityCheckerPtr(
        const ompl::base::SpaceInformationPtr &, const foliated_manifold &)>;

    /** \brief The state space of a constrained motion task. */
    enum class Space
    {
        /** \brief The task planner's choice per task (default). The `repmap-atlas*` variants ask for an
            AtlasStateSpace in a thin manifold: one whose constraint the problem describes as thin (every
            constrained axis an equality or a band of at most 0.05; the shipped tasks), or one of a foliation
            declared thin (Problem::setThin, foliated_problem_set_thin). A problem built through the C ABI
            describes no constraint, so without a declaration its tasks get a ProjectedStateSpace; the other
            variants always ask for one. */
        Variant,
        /** \brief A ProjectedStateSpace for every task. */
        Projected,
        /** \brief An AtlasStateSpace for every task, anchored at the task's endpoints (and at the chart
            seeds of an atlas variant's guidance). */
        Atlas
    };

    /** \brief Guided draws of the motion tasks planned so far, by the sampler call that made them (the
        GuidedStateSampler counts, summed at the end of each task). */
    struct GuidedSamples
    {
        std::size_t uniform{0};
        std::size_t near{0};
        std::size_t gaussian{0};
    };

    ManifoldMotion(ConstraintFactory constraints, ValidityFactory validity, std::vector<double> lower,
                   std::vector<double> upper)
        : constraints_(std::move(constraints)),
          validity_(std::move(validity)),
          lower_(std::move(lower)),
          upper_(std::move(upper))
    {
        if (!constraints_ || !validity_)
            throw ompl::Exception(
                "foliated::ManifoldMotion: the constraint and validity factories are required");
        if (lower_.size() != upper_.size() || lower_.empty())
            throw ompl::Exception("foliated::ManifoldMotion: joint bounds of different or zero length (" +
                                  std::to_string(lower_.size()) + " lower, " + std::to_string(upper_.size()) +
                                  " upper)");
        for (std::size_t j = 0; j < lower_.size(); ++j)
            if (!(lower_[j] < upper_[j]))
                throw ompl::Exception("foliated::ManifoldMotion: joint " + std::to_string(j) +
                                      " has lower bound >= upper bound");
    }

    /** \brief Manifold \a m is the whole joint space: its constraint factory may return nullptr. */
    void declareFree(const foliated_manifold &m) { free_.push_back(m); }
    /** \brief Every manifold whose factory returns nullptr is the whole joint space. */
    void setAllFreeWhenUnconstrained(bool allow) { allFree_ = allow; }

    /** \brief The motion planner of every task (RRT-Connect, with range(), when empty). */
    void setPlannerAllocator(ompl::base::PlannerAllocator allocator) { allocator_ = std::move(allocator); }
    /** \brief RRT-Connect's range (the longest extension); 0 (default) lets OMPL choose. */
    void setRange(double range) { range_ = range; }
    double getRange() const { return range_; }
    /** \brief Radius of the tangent balls chart points are drawn from on a ProjectedStateSpace (the
        atlas's rho_s on an AtlasStateSpace). Default 0.4. */
    void setChartRadius(double rho)
    {
        if (!(rho > 0.0))
            throw ompl::Exception("foliated::ManifoldMotion: the chart radius must be positive");
        rho_ = rho;
    }
    double getChartRadius() const { return rho_; }

    /** \brief The state space of the constrained motion tasks (Space::Variant by default). */
    void setSpace(Space space) { space_ = space; }
    Space getSpace() const { return space_; }

    /** \brief Motion tasks planned so far. */
    std::size_t motionTasks() const { return tasks_; }

    /** \brief Motion tasks planned on an AtlasStateSpace so far. */
    std::size_t atlasTasks() const { return atlasTasks_; }

    /** \brief Guided draws of every motion task planned so far. */
    GuidedSamples guidedSamples() const { return {uniform_.load(), near_.load(), gaussian_.load()}; }

    /** \brief Runs \a call (a foliated_planner_solve*_with call given the callback and its user data) with
        this object planning every motion task, until \a stop holds: a motion task in progress then ends
        within one state check, and the query ends without further tasks. Rethrows an exception a motion
        task raised (misuse), and throws foliated::Error for a failed call. */
    template <typename Call>
    Solution run(Call &&call, const ompl::base::PlannerTerminationCondition &stop)
    {
        error_ = nullptr;
        stop_ = &stop;
        foliated_solution *out = nullptr;
        const foliated_status status = call(&ManifoldMotion::callback, static_cast<void *>(this), &out);
        stop_ = nullptr;
        if (error_)
        {
            foliated_solution_free(out);
            std::rethrow_exception(std::exchange(error_, nullptr));
        }
        check(status);
        return Solution(out);
    }

    /** \brief Plans \a task into \a result until \a stop holds; FOLIATED_STOPPED when it did. Throws
        ompl::Exception on misuse. */
    foliated_status plan(const foliated_motion_task *task, foliated_motion_result *result,
                         const ompl::base::PlannerTerminationCondition &stop)
    {
        namespace ob = ompl::base;
        ++tasks_;
        foliated_motion_task_info info{};
        info.struct_size = sizeof info;
        check(foliated_motion_task_get_info(task, &info));
        const std::size_t n = info.dof;
        const auto N = static_cast<Eigen::Index>(n);
        if (n != lower_.size())
            throw ompl::Exception("foliated::ManifoldMotion: the task has " + std::to_string(n) +
                                  " joints, the bounds " + std::to_string(lower_.size()));
        Eigen::VectorXd start(N);
        check(foliated_motion_task_start(task, start.data(), n));
        std::size_t goal_count = 0;
        check(foliated_motion_task_goal_count(task, &goal_count));
        std::vector<Eigen::VectorXd> goals(goal_count, Eigen::VectorXd(N));
        for (std::size_t g = 0; g < goal_count; ++g)
            check(foliated_motion_task_goal_at(task, g, goals[g].data(), n));

        const ob::ConstraintPtr constraint = constraints_(info.manifold);
        if (!constraint && !isFree(info.manifold))
            throw ompl::Exception("foliated: the constraint factory returned nullptr for manifold " +
                                  detail::manifoldName(info.manifold) +
                                  "; a manifold that is the whole joint space must be declared free");
        if (constraint)
        {
            if (constraint->getAmbientDimension() != n)
                throw ompl::Exception("foliated: the constraint of manifold " +
                                      detail::manifoldName(info.manifold) + " has ambient dimension " +
                                      std::to_string(constraint->getAmbientDimension()) +
                                      ", but the problem has " + std::to_string(n) + " joints");
            if (constraint->getCoDimension() == 0 || constraint->getCoDimension() >= n)
                throw ompl::Exception("foliated: the constraint of manifold " +
                                      detail::manifoldName(info.manifold) + " has co-dimension " +
                                      std::to_string(constraint->getCoDimension()) + ", expected 1 to " +
                                      std::to_string(n - 1));
        }

        ManifoldPlanningSettings settings = settings_;
        settings.space = (space_ == Space::Atlas || (space_ == Space::Variant && info.use_atlas != 0))
                             ? ManifoldPlanningSettings::Space::Atlas
                             : ManifoldPlanningSettings::Space::Projected;
        settings.timeLimit = info.time_limit;
        settings.seed = info.seed;
        settings.range = range_;
        settings.chartRadius = rho_;
        settings.planner = allocator_;
        if (constraint && settings.space == ManifoldPlanningSettings::Space::Atlas)
            ++atlasTasks_;
        ManifoldPlanning planning(lower_, upper_, constraint, std::move(settings));
        const ob::SpaceInformationPtr &si = planning.getSpaceInformation();
        ob::StateValidityCheckerPtr inner = validity_(si, info.manifold);
        if (!inner)
            throw ompl::Exception("foliated: the validity factory returned nullptr for manifold " +
                                  detail::manifoldName(info.manifold));
        planning.setValidityChecker(inner);

        std::vector<Eigen::VectorXd> origins(info.charts, Eigen::VectorXd(N));
        for (std::size_t c = 0; c < info.charts; ++c)
        {
            double weight = 0.0;
            check(foliated_motion_task_chart(task, c, origins[c].data(), n, &weight));
        }
        auto recorder = std::make_shared<TaskRecorder>(result, si.get(), n, inner.get());
        const ManifoldPlanningResult r =
            planning.solve(start, goals, std::make_shared<TaskGuidance>(task), origins, recorder, &stop);
        uniform_ += planning.uniformDraws();
        near_ += planning.nearDraws();
        gaussian_ += planning.gaussianDraws();
        switch (r.status)
        {
            case ManifoldPlanningResult::Status::Stopped:
                return FOLIATED_STOPPED;
            case ManifoldPlanningResult::Status::Solved:
                check(
                    foliated_motion_result_set_path(result, r.path.data(), r.path.size() / n, r.path.size()));
                return FOLIATED_OK;
            case ManifoldPlanningResult::Status::Timeout:
                return FOLIATED_OK;  // no path: a timeout
            default:
                foliated_motion_result_set_failure(result, r.message.c_str());
                return FOLIATED_OK;
        }
    }

    /** \brief The tunables of every motion task besides those set above (space, time limit, seed, range,
        chart radius and planner come from the task and this object): the geodesic step, the waypoint and
        re-check steps, shortcutting, the atlas's parameters, messages. */
    ManifoldPlanningSettings &settings() { return settings_; }
    const ManifoldPlanningSettings &settings() const { return settings_; }

private:
    static foliated_status callback(void *self, const foliated_motion_task *task,
                                    foliated_motion_result *result) noexcept
    {
        auto *me = static_cast<ManifoldMotion *>(self);
        try
        {
            static const ompl::base::PlannerTerminationCondition never =
                ompl::base::plannerNonTerminatingCondition();
            return me->plan(task, result, me->stop_ != nullptr ? *me->stop_ : never);
        }
        catch (...)
        {
            // Rethrown by run(): misuse is an exception of the solve, not a failed motion task.
            me->error_ = std::current_exception();
            return FOLIATED_ERROR_INVALID;
        }
    }

    bool isFree(const foliated_manifold &m) const
    {
        return allFree_ || std::find(free_.begin(), free_.end(), m) != free_.end();
    }

    ConstraintFactory constraints_;
    ValidityFactory validity_;
    std::vector<double> lower_, upper_;
    std::vector<foliated_manifold> free_;
    bool allFree_{false};
    ompl::base::PlannerAllocator allocator_;
    double range_{0.0};
    double rho_{0.4};
    Space space_{Space::Variant};
    ManifoldPlanningSettings settings_;
    std::atomic<std::size_t> tasks_{0};
    std::atomic<std::size_t> atlasTasks_{0};
    std::atomic<std::size_t> uniform_{0}, near_{0}, gaussian_{0};
    const ompl::base::PlannerTerminationCondition *stop_{nullptr};
    std::exception_ptr error_;
};
}  // namespace foliated

#endif
