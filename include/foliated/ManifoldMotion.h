/* Planning one motion task of a foliated problem with OMPL, over an application's own constraints and
   validity checkers (BSD-3-Clause, part of the `foliated` project). */

#ifndef FOLIATED_MANIFOLD_MOTION_
#define FOLIATED_MANIFOLD_MOTION_

#include <foliated.h>
#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/Planner.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/AtlasStateSpace.h>
#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Exception.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "foliated/GuidedStateSampler.h"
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

    /** \brief Tells the guidance which chart seeds became charts and their tangent balls' radius. */
    void setCharts(const std::vector<std::uint8_t> &usable, double radius)
    {
        check(foliated_sampler_set_charts(sampler_.get(), usable.data(), usable.size(), radius));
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
    foliated_motion_result: a sample the checker rejects is an environment collision, a valid one off the
    manifold (before projection) a constraint violation, a failed projection a projection failure.

    Holds neither the space information nor the checker (no ownership cycle through the space's sampler
    allocator): both must outlive the recorder's use, i.e. the motion task. Usable by an application's own
    motion callback. */
class TaskRecorder : public SampleObserver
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

    void raw(const double *q, bool onManifold) override
    {
        const bool valid = isValid(q);
        const int status = !valid
                               ? FOLIATED_SAMPLE_ENV_COLLISION
                               : (onManifold ? FOLIATED_SAMPLE_VALID : FOLIATED_SAMPLE_CONSTRAINT_VIOLATED);
        foliated_motion_result_add_sample(r_, q, n_, FOLIATED_STAGE_BEFORE, status);
    }

    void projected(const double *q, bool converged) override
    {
        const int status = !converged ? FOLIATED_SAMPLE_PROJECTION_FAILED
                                      : (isValid(q) ? FOLIATED_SAMPLE_VALID : FOLIATED_SAMPLE_ENV_COLLISION);
        foliated_motion_result_add_sample(r_, q, n_, FOLIATED_STAGE_AFTER, status);
    }

private:
    bool isValid(const double *q)
    {
        double *x = constrained_ ? state_->as<ompl::base::ConstrainedStateSpace::StateType>()->data()
                                 : state_->as<ompl::base::RealVectorStateSpace::StateType>()->values;
        std::copy(q, q + n_, x);
        return checker_ != nullptr ? checker_->isValid(state_) : si_->isValid(state_);
    }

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
/** The application's checker, refusing every state once the search's termination condition holds: OMPL
    1.5's RRT-Connect connect loop (`while (gsc == ADVANCED)`) never looks at the condition, and on a
    constrained space it can advance for minutes; with every state invalid each extension is trapped and the
    search returns within one extension. */
class SearchGuard : public ompl::base::StateValidityChecker
{
public:
    SearchGuard(const ompl::base::SpaceInformationPtr &si, ompl::base::StateValidityCheckerPtr inner)
        : ompl::base::StateValidityChecker(si), inner_(std::move(inner))
    {
    }

    bool isValid(const ompl::base::State *state) const override
    {
        if (stop_ != nullptr && (*stop_)())
            return false;
        return inner_->isValid(state);
    }

    /** During the search only: nullptr lifts the guard. */
    void setSearch(const ompl::base::PlannerTerminationCondition *stop) { stop_ = stop; }
    const ompl::base::StateValidityChecker *inner() const { return inner_.get(); }

private:
    ompl::base::StateValidityCheckerPtr inner_;
    const ompl::base::PlannerTerminationCondition *stop_{nullptr};
};

/** The constrained motion validator, refusing during the search a motion of zero length (an extension the
    projection could not move counts as trapped, instead of adding the same state forever) and every motion
    once the termination condition holds. */
class GuardedMotionValidator : public ompl::base::MotionValidator
{
public:
    explicit GuardedMotionValidator(const ompl::base::SpaceInformationPtr &si)
        : ompl::base::MotionValidator(si),
          inner_(std::make_shared<ompl::base::ConstrainedMotionValidator>(si))
    {
    }

    bool checkMotion(const ompl::base::State *s1, const ompl::base::State *s2) const override
    {
        if (refuse(s1, s2))
            return false;
        return inner_->checkMotion(s1, s2);
    }

    bool checkMotion(const ompl::base::State *s1, const ompl::base::State *s2,
                     std::pair<ompl::base::State *, double> &last) const override
    {
        if (refuse(s1, s2))
        {
            if (last.first != nullptr)
                si_->copyState(last.first, s1);
            last.second = 0.0;
            return false;
        }
        return inner_->checkMotion(s1, s2, last);
    }

    void setSearch(const ompl::base::PlannerTerminationCondition *stop) { stop_ = stop; }

private:
    bool refuse(const ompl::base::State *s1, const ompl::base::State *s2) const
    {
        return stop_ != nullptr && ((*stop_)() || si_->distance(s1, s2) <= 0.0);
    }

    std::shared_ptr<ompl::base::ConstrainedMotionValidator> inner_;
    const ompl::base::PlannerTerminationCondition *stop_{nullptr};
};

inline std::string manifoldName(const foliated_manifold &m)
{
    return "<" + std::to_string(m.foliation) + ", " + std::to_string(m.co_parameter) + ">";
}
}  // namespace detail

/** \brief Plans the motion tasks of a foliated problem with OMPL over the application's constraints and
    validity checkers: the C++ side of foliated_planner_solve_with, shared by FoliatedPlanner and
    FoliatedRepMap.

    Each task is planned in a ProjectedStateSpace, or an AtlasStateSpace when the task planner asks for an
    atlas (setSpace() overrides the choice), over the joint bounds; or in the joint space itself for a
    manifold declared free. The motion planner is RRT-Connect unless setPlannerAllocator() gives another OMPL
    planner (KPIECE1, BiTRRT, PRM, ...). It samples through GuidedStateSampler from the task's guidance
    (TaskGuidance), whichever of sampleUniform, sampleUniformNear and sampleGaussian it calls, and through a
    GuidedValidStateSampler when it asks for valid samples; every sample is reported with its status
    (TaskRecorder). Paths are interpolated and every state re-checked (validity and constraint) before they
    are reported.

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
            AtlasStateSpace in a manifold whose constraint the problem describes as thin (every constrained
            axis an equality or a band of at most 0.05; the shipped tasks); a problem built through the C ABI
            describes no constraint, so its tasks get a ProjectedStateSpace; the other variants always ask for
            one. */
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

        auto ambient = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned int>(n));
        ob::RealVectorBounds bounds(static_cast<unsigned int>(n));
        bounds.low = lower_;
        bounds.high = upper_;
        ambient->setBounds(bounds);

        ob::StateSpacePtr space;
        ob::SpaceInformationPtr si;
        SamplerAllocatorHook *hook = nullptr;
        ob::AtlasStateSpace *atlas = nullptr;
        if (constraint)
        {
            if (space_ == Space::Atlas || (space_ == Space::Variant && info.use_atlas != 0))
            {
                auto s = std::make_shared<WithStateSampler<ob::AtlasStateSpace>>(ambient, constraint);
                atlas = s.get();
                hook = s.get();
                space = s;
            }
            else
            {
                auto s = std::make_shared<WithStateSampler<ob::ProjectedStateSpace>>(ambient, constraint);
                hook = s.get();
                space = s;
            }
            si = std::make_shared<ob::ConstrainedSpaceInformation>(space);
        }
        else
        {
            auto s =
                std::make_shared<WithStateSampler<ob::RealVectorStateSpace>>(static_cast<unsigned int>(n));
            s->setBounds(bounds);
            hook = s.get();
            space = s;
            si = std::make_shared<ob::SpaceInformation>(space);
        }
        ob::StateValidityCheckerPtr inner = validity_(si, info.manifold);
        if (!inner)
            throw ompl::Exception("foliated: the validity factory returned nullptr for manifold " +
                                  detail::manifoldName(info.manifold));
        auto guard = std::make_shared<detail::SearchGuard>(si, inner);
        si->setStateValidityChecker(guard);
        std::shared_ptr<detail::GuardedMotionValidator> motion_validator;
        if (constraint)
        {
            motion_validator = std::make_shared<detail::GuardedMotionValidator>(si);
            si->setMotionValidator(motion_validator);
        }
        si->setup();

        const auto values = [constrained = constraint != nullptr](ob::State *s) -> double *
        {
            return constrained ? s->as<ob::ConstrainedStateSpace::StateType>()->data()
                               : s->as<ob::RealVectorStateSpace::StateType>()->values;
        };
        const auto make_state = [&](const Eigen::VectorXd &q)
        {
            auto st = std::make_unique<ob::ScopedState<>>(space);
            std::copy(q.data(), q.data() + n, values(st->get()));
            return st;
        };

        // Charts at the guidance's chart seeds: the origin projected, the tangent space the Jacobian's kernel
        // (or the atlas chart anchored there).
        auto source = std::make_shared<TaskGuidance>(task);
        std::vector<TangentChart> charts;
        std::vector<std::uint8_t> usable(info.charts, 0);
        if (constraint)
        {
            if (atlas != nullptr)
            {
                // The endpoints anchor the atlas, as OMPL's constrained demos do.
                try
                {
                    atlas->anchorChart(make_state(start)->get());
                    for (const auto &g : goals) atlas->anchorChart(make_state(g)->get());
                }
                catch (const ompl::Exception &e)
                {
                    foliated_motion_result_set_failure(
                        result, (std::string("atlas chart at an endpoint: ") + e.what()).c_str());
                    return FOLIATED_OK;
                }
            }
            const auto k = static_cast<Eigen::Index>(n - constraint->getCoDimension());
            for (std::size_t c = 0; c < info.charts; ++c)
            {
                Eigen::VectorXd origin(N);
                double weight = 0.0;
                check(foliated_motion_task_chart(task, c, origin.data(), n, &weight));
                TangentChart chart;
                chart.origin = Eigen::VectorXd::Constant(N, std::numeric_limits<double>::quiet_NaN());
                chart.basis = Eigen::MatrixXd::Zero(N, k);
                if (constraint->project(origin))
                {
                    Eigen::MatrixXd jac(constraint->getCoDimension(), N);
                    constraint->jacobian(origin, jac);
                    Eigen::FullPivLU<Eigen::MatrixXd> lu(jac);
                    const Eigen::MatrixXd kernel = lu.kernel();
                    if (kernel.cols() == k)
                    {
                        Eigen::HouseholderQR<Eigen::MatrixXd> qr(kernel);
                        chart.basis = qr.householderQ() * Eigen::MatrixXd::Identity(N, k);
                        chart.origin = origin;
                        if (atlas != nullptr)
                            chart.origin = anchor(atlas, make_state(origin)->get(), chart, n, k);
                        usable[c] = chart.origin.allFinite() ? 1 : 0;
                    }
                }
                charts.push_back(std::move(chart));
            }
        }
        if (info.charts > 0)
            source->setCharts(usable, atlas != nullptr ? atlas->getRho_s() : rho_);
        auto recorder = std::make_shared<TaskRecorder>(result, si.get(), n, guard->inner());
        auto samplers = std::make_shared<std::vector<std::shared_ptr<GuidedStateSampler>>>();
        hook->setSamplerAllocator(
            [source, charts, recorder, samplers](const ob::StateSpace *s)
            {
                auto sampler = std::make_shared<GuidedStateSampler>(s, source, charts, recorder);
                samplers->push_back(sampler);
                return sampler;
            });
        si->setValidStateSamplerAllocator([](const ob::SpaceInformation *s)
                                          { return std::make_shared<GuidedValidStateSampler>(s); });
        // Whatever happens below, the space forgets the allocator (and with it the recorder) on the way out,
        // and the draws of its samplers are counted.
        struct Unhook
        {
            SamplerAllocatorHook *hook;
            const std::vector<std::shared_ptr<GuidedStateSampler>> &samplers;
            ManifoldMotion &self;
            ~Unhook()
            {
                for (const auto &s : samplers)
                {
                    self.uniform_ += s->getSampleCount();
                    self.near_ += s->getNearSampleCount();
                    self.gaussian_ += s->getGaussianSampleCount();
                }
                hook->setSamplerAllocator({});
            }
        } unhook{hook, *samplers, *this};

        auto pdef = std::make_shared<ob::ProblemDefinition>(si);
        pdef->addStartState(*make_state(start));
        auto goal_states = std::make_shared<ob::GoalStates>(si);
        for (const Eigen::VectorXd &g : goals) goal_states->addState(*make_state(g));
        pdef->setGoal(goal_states);
        ob::PlannerPtr planner;
        if (allocator_)
            planner = allocator_(si);
        else
        {
            auto rrt = std::make_shared<ompl::geometric::RRTConnect>(si);
            if (range_ > 0.0)
                rrt->setRange(range_);
            planner = rrt;
        }
        if (!planner)
            throw ompl::Exception("foliated: the motion planner allocator returned nullptr");
        planner->setProblemDefinition(pdef);
        planner->setup();

        const ob::PlannerTerminationCondition search =
            ob::plannerOrTerminationCondition(stop, ob::timedPlannerTerminationCondition(info.time_limit));
        guard->setSearch(&search);
        if (motion_validator)
            motion_validator->setSearch(&search);
        const ob::PlannerStatus status = planner->solve(search);
        guard->setSearch(nullptr);
        if (motion_validator)
            motion_validator->setSearch(nullptr);
        if (stop())
            return FOLIATED_STOPPED;
        if (status != ob::PlannerStatus::EXACT_SOLUTION)
        {
            if (status != ob::PlannerStatus::TIMEOUT && status != ob::PlannerStatus::APPROXIMATE_SOLUTION)
                foliated_motion_result_set_failure(result, status.asString().c_str());
            return FOLIATED_OK;  // no path: a timeout
        }
        ompl::geometric::PathGeometric path(*pdef->getSolutionPath()->as<ompl::geometric::PathGeometric>());
        // The goal reached: the nearest of the task's goals to the path's last state.
        const Eigen::Map<const Eigen::VectorXd> end(values(path.getState(path.getStateCount() - 1)), N);
        std::size_t reached = 0;
        for (std::size_t g = 1; g < goals.size(); ++g)
            if ((goals[g] - end).squaredNorm() < (goals[reached] - end).squaredNorm())
                reached = g;
        const Eigen::VectorXd &goal = goals[reached];
        path.interpolate();
        std::vector<double> flat;
        flat.reserve(path.getStateCount() * n);
        for (std::size_t i = 0; i < path.getStateCount(); ++i)
        {
            const double *x = values(path.getState(i));
            if (!inner->isValid(path.getState(i)))
            {
                foliated_motion_result_set_failure(result, "an interpolated state of the path is invalid");
                return FOLIATED_OK;
            }
            if (constraint && !constraint->isSatisfied(Eigen::Map<const Eigen::VectorXd>(x, N)))
            {
                foliated_motion_result_set_failure(result,
                                                   "an interpolated state of the path is off the manifold");
                return FOLIATED_OK;
            }
            flat.insert(flat.end(), x, x + n);
        }
        // The path runs from the start state to the goal state; write them exactly.
        std::copy(start.data(), start.data() + n, flat.begin());
        std::copy(goal.data(), goal.data() + n, flat.end() - static_cast<std::ptrdiff_t>(n));
        check(foliated_motion_result_set_path(result, flat.data(), flat.size() / n, flat.size()));
        return FOLIATED_OK;
    }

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

    /** Anchors an atlas chart at \a s; its origin (NaN when it cannot be made), with \a chart's basis and
        atlas set so that phi here agrees with the chart's psi. */
    static Eigen::VectorXd anchor(ompl::base::AtlasStateSpace *atlas, const ompl::base::State *s,
                                  TangentChart &chart, std::size_t n, Eigen::Index k)
    {
        const auto N = static_cast<Eigen::Index>(n);
        Eigen::VectorXd x = Eigen::VectorXd::Constant(N, std::numeric_limits<double>::quiet_NaN());
        try
        {
            chart.atlas = atlas->anchorChart(s);
        }
        catch (const ompl::Exception &)
        {
            chart.atlas = nullptr;
        }
        if (chart.atlas == nullptr)
            return x;
        Eigen::VectorXd u = Eigen::VectorXd::Zero(k);
        Eigen::VectorXd col(N);
        chart.atlas->phi(u, x);
        for (Eigen::Index c = 0; c < k; ++c)
        {
            u.setZero();
            u[c] = 1.0;
            chart.atlas->phi(u, col);
            chart.basis.col(c) = col - x;
        }
        return x;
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
    std::atomic<std::size_t> tasks_{0};
    std::atomic<std::size_t> uniform_{0}, near_{0}, gaussian_{0};
    const ompl::base::PlannerTerminationCondition *stop_{nullptr};
    std::exception_ptr error_;
};
}  // namespace foliated

#endif
