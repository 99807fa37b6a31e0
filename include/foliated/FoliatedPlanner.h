/* FoliatedRepMap (and MTG, ALEF) over an application's own constraints and collision checker
   (BSD-3-Clause, part of the `foliated` project). */

#ifndef FOLIATED_FOLIATED_PLANNER_
#define FOLIATED_FOLIATED_PLANNER_

#include <foliated.h>
#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/ConstrainedStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "foliated/GuidedStateSampler.h"
#include "foliated/foliated.hpp"

namespace foliated
{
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

/** \brief The paper's task planners over manifolds the application defines.

    The application gives a Problem it built (foliations, intersections, queries; see foliated.h), a factory
   of ompl::base::Constraint per manifold (nullptr for a manifold without constraint) and a factory of
    ompl::base::StateValidityChecker per manifold. The task planner (in the library) chooses the leads and
   learns from every motion; each motion task is planned here with OMPL: RRT-Connect on a ProjectedStateSpace
   over the problem's joint bounds (or on the joint space itself), sampling from the task's guidance through
    GuidedStateSampler, every sample reported back to the task planner with its status.

    \code
    foliated::FoliatedPlanner planner(problem, "repmap", &gmm, constraintOf, checkerOf, lower, upper);
    foliated::Solution s = planner.solve(0);
    \endcode */
class FoliatedPlanner
{
public:
    /** \brief A manifold's constraint, or nullptr when the manifold is the whole joint space. */
    using ConstraintFactory = std::function<ompl::base::ConstraintPtr(const foliated_manifold &)>;
    /** \brief A manifold's validity checker for the space information of its motion task. */
    using ValidityFactory = std::function<ompl::base::StateValidityCheckerPtr(
        const ompl::base::SpaceInformationPtr &, const foliated_manifold &)>;

    /** \brief Planner \a name over \a problem (whose bounds are \a lower, \a upper); the `repmap*` planners
       need \a gmm. */
    FoliatedPlanner(const Problem &problem, const std::string &name, const Gmm *gmm,
                    ConstraintFactory constraints, ValidityFactory validity, std::vector<double> lower,
                    std::vector<double> upper)
        : planner_(name, problem, gmm),
          constraints_(std::move(constraints)),
          validity_(std::move(validity)),
          lower_(std::move(lower)),
          upper_(std::move(upper))
    {
        if (lower_.size() != upper_.size() || lower_.empty())
            throw Error(FOLIATED_ERROR_SIZE, "FoliatedPlanner: bounds of different or zero length");
    }

    /** \brief Solves query \a query. Throws Error on misuse; a query without solution is not an error. */
    Solution solve(std::size_t query, const foliated_options &options = defaultOptions())
    {
        return planner_.solveWith(query, &FoliatedPlanner::motion, this, options);
    }

    /** \brief Radius of the tangent balls chart points are drawn from (the atlas's rho). Default 0.4. */
    void setChartRadius(double rho) { rho_ = rho; }

    /** \brief RRT-Connect's range (the longest extension); 0 (default) lets OMPL choose. */
    void setRange(double range) { range_ = range; }

    /** \brief Motion tasks planned so far. */
    std::size_t motionTasks() const { return tasks_; }

private:
    /** The guidance of one task, drawn through the C ABI. */
    class Source : public GuidanceSource
    {
    public:
        explicit Source(foliated_sampler *s) : s_(s) {}
        GuidedDraw draw(double *q, std::size_t n, double *u, std::size_t k) override
        {
            std::int64_t chart = -1;
            GuidedDraw d;
            if (foliated_sampler_draw(s_, q, n, u, k, &chart) != FOLIATED_OK)
                return d;  // Failed: the sampler throws
            if (chart < 0)
                d.kind = GuidedDraw::Kind::Configuration;
            else
            {
                d.kind = GuidedDraw::Kind::ChartPoint;
                d.chart = static_cast<std::size_t>(chart);
            }
            return d;
        }

    private:
        foliated_sampler *s_;
    };

    /** Reports every sample with its status (paper Sec. V-A.3). */
    class Recorder : public SampleObserver
    {
    public:
        Recorder(foliated_motion_result *r, const ompl::base::SpaceInformationPtr &si, std::size_t n)
            : r_(r), si_(si), n_(n), state_(si->allocState())
        {
        }
        ~Recorder() override { si_->freeState(state_); }

        void raw(const double *q, bool onManifold) override
        {
            const bool valid = check(q);
            const int status =
                !valid ? FOLIATED_SAMPLE_ENV_COLLISION
                       : (onManifold ? FOLIATED_SAMPLE_VALID : FOLIATED_SAMPLE_CONSTRAINT_VIOLATED);
            foliated_motion_result_add_sample(r_, q, n_, FOLIATED_STAGE_BEFORE, status);
        }

        void projected(const double *q, bool converged) override
        {
            const int status = !converged
                                   ? FOLIATED_SAMPLE_PROJECTION_FAILED
                                   : (check(q) ? FOLIATED_SAMPLE_VALID : FOLIATED_SAMPLE_ENV_COLLISION);
            foliated_motion_result_add_sample(r_, q, n_, FOLIATED_STAGE_AFTER, status);
        }

    private:
        bool check(const double *q)
        {
            double *x = values(si_.get(), state_);
            for (std::size_t i = 0; i < n_; ++i) x[i] = q[i];
            return si_->isValid(state_);
        }

        foliated_motion_result *r_;
        ompl::base::SpaceInformationPtr si_;
        std::size_t n_;
        ompl::base::State *state_;
    };

    static double *values(const ompl::base::SpaceInformation *si, ompl::base::State *s)
    {
        if (dynamic_cast<const ompl::base::ConstrainedStateSpace *>(si->getStateSpace().get()) != nullptr)
            return s->as<ompl::base::ConstrainedStateSpace::StateType>()->data();
        return s->as<ompl::base::RealVectorStateSpace::StateType>()->values;
    }

    static foliated_status motion(void *self, const foliated_motion_task *task,
                                  foliated_motion_result *result) noexcept
    {
        auto *me = static_cast<FoliatedPlanner *>(self);
        try
        {
            me->plan(task, result);
        }
        catch (const std::exception &e)
        {
            foliated_motion_result_set_failure(result, e.what());
        }
        catch (...)
        {
            foliated_motion_result_set_failure(result, "unknown exception in the motion planner");
        }
        return FOLIATED_OK;
    }

    void plan(const foliated_motion_task *task, foliated_motion_result *result)
    {
        namespace ob = ompl::base;
        namespace og = ompl::geometric;
        ++tasks_;
        foliated_motion_task_info info{};
        info.struct_size = sizeof info;
        check(foliated_motion_task_get_info(task, &info));
        const std::size_t n = info.dof;
        if (n != lower_.size())
            throw Error(FOLIATED_ERROR_SIZE, "FoliatedPlanner: the task's dof differs from the bounds");
        Eigen::VectorXd start(static_cast<Eigen::Index>(n));
        check(foliated_motion_task_start(task, start.data(), n));
        std::size_t goal_count = 0;
        check(foliated_motion_task_goal_count(task, &goal_count));
        std::vector<Eigen::VectorXd> goals(goal_count, Eigen::VectorXd(static_cast<Eigen::Index>(n)));
        for (std::size_t g = 0; g < goal_count; ++g)
            check(foliated_motion_task_goal_at(task, g, goals[g].data(), n));

        auto ambient = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned int>(n));
        ob::RealVectorBounds bounds(static_cast<unsigned int>(n));
        for (std::size_t j = 0; j < n; ++j)
        {
            bounds.setLow(static_cast<unsigned int>(j), lower_[j]);
            bounds.setHigh(static_cast<unsigned int>(j), upper_[j]);
        }
        ambient->setBounds(bounds);
        const ob::ConstraintPtr constraint = constraints_(info.manifold);

        ob::StateSpacePtr space;
        ob::SpaceInformationPtr si;
        SamplerAllocatorHook *hook = nullptr;
        std::vector<TangentChart> charts;
        std::vector<std::uint8_t> usable(info.charts, 0);
        if (constraint)
        {
            auto s = std::make_shared<WithStateSampler<ob::ProjectedStateSpace>>(ambient, constraint);
            hook = s.get();
            space = s;
            si = std::make_shared<ob::ConstrainedSpaceInformation>(space);
            // Charts at the guidance's chart seeds: the origin projected, the tangent space the Jacobian's
            // kernel.
            const auto k = static_cast<Eigen::Index>(n - constraint->getCoDimension());
            for (std::size_t c = 0; c < info.charts; ++c)
            {
                Eigen::VectorXd origin(static_cast<Eigen::Index>(n));
                double weight = 0.0;
                check(foliated_motion_task_chart(task, c, origin.data(), n, &weight));
                TangentChart chart;
                chart.origin = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), std::nan(""));
                chart.basis = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), k);
                if (constraint->project(origin))
                {
                    Eigen::MatrixXd jac(constraint->getCoDimension(), static_cast<Eigen::Index>(n));
                    constraint->jacobian(origin, jac);
                    Eigen::FullPivLU<Eigen::MatrixXd> lu(jac);
                    const Eigen::MatrixXd kernel = lu.kernel();
                    if (kernel.cols() == k)
                    {
                        Eigen::HouseholderQR<Eigen::MatrixXd> qr(kernel);
                        chart.origin = origin;
                        chart.basis =
                            qr.householderQ() * Eigen::MatrixXd::Identity(static_cast<Eigen::Index>(n), k);
                        usable[c] = 1;
                    }
                }
                charts.push_back(std::move(chart));
            }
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
        si->setStateValidityChecker(validity_(si, info.manifold));
        si->setup();

        foliated_sampler *raw = nullptr;
        check(foliated_sampler_create(task, &raw));
        std::unique_ptr<foliated_sampler, void (*)(foliated_sampler *)> sampler(raw, foliated_sampler_free);
        if (info.charts > 0)
            check(foliated_sampler_set_charts(sampler.get(), usable.data(), usable.size(), rho_));
        auto source = std::make_shared<Source>(sampler.get());
        auto recorder = std::make_shared<Recorder>(result, si, n);
        hook->setSamplerAllocator(
            [source, charts, recorder](const ob::StateSpace *s)
            { return std::make_shared<GuidedStateSampler>(s, source, charts, recorder); });

        og::SimpleSetup ss(si);
        ob::ScopedState<> a(space);
        for (std::size_t j = 0; j < n; ++j)
            values(si.get(), a.get())[j] = start[static_cast<Eigen::Index>(j)];
        ss.setStartState(a);
        // Every goal of the task: the first one reached ends the search (the task planner reads which).
        auto goal_states = std::make_shared<ob::GoalStates>(si);
        for (const Eigen::VectorXd &g : goals)
        {
            ob::ScopedState<> b(space);
            for (std::size_t j = 0; j < n; ++j)
                values(si.get(), b.get())[j] = g[static_cast<Eigen::Index>(j)];
            goal_states->addState(b);
        }
        ss.setGoal(goal_states);
        auto rrt = std::make_shared<og::RRTConnect>(si);
        if (range_ > 0.0)
            rrt->setRange(range_);
        ss.setPlanner(rrt);
        const ob::PlannerStatus status = ss.solve(info.time_limit);
        if (status != ob::PlannerStatus::EXACT_SOLUTION)
        {
            if (status != ob::PlannerStatus::TIMEOUT)
                foliated_motion_result_set_failure(result, status.asString().c_str());
            return;  // no path: a timeout
        }
        og::PathGeometric path = ss.getSolutionPath();
        // The goal reached: the nearest of the task's goals to the path's last state.
        const Eigen::Map<const Eigen::VectorXd> end(values(si.get(), path.getState(path.getStateCount() - 1)),
                                                    static_cast<Eigen::Index>(n));
        std::size_t reached = 0;
        for (std::size_t g = 1; g < goals.size(); ++g)
            if ((goals[g] - end).squaredNorm() < (goals[reached] - end).squaredNorm())
                reached = g;
        const Eigen::VectorXd &goal = goals[reached];
        path.interpolate();
        std::vector<double> flat;
        for (std::size_t i = 0; i < path.getStateCount(); ++i)
        {
            const double *x = values(si.get(), path.getState(i));
            if (!si->isValid(path.getState(i)))
                throw Error(FOLIATED_ERROR_INVALID, "FoliatedPlanner: an interpolated state is invalid");
            if (constraint)
            {
                const Eigen::Map<const Eigen::VectorXd> v(x, static_cast<Eigen::Index>(n));
                if (!constraint->isSatisfied(v))
                    throw Error(FOLIATED_ERROR_INVALID,
                                "FoliatedPlanner: an interpolated state is off the manifold");
            }
            flat.insert(flat.end(), x, x + n);
        }
        // The path runs from the start state to the goal state; write them exactly.
        for (std::size_t j = 0; j < n; ++j)
        {
            flat[j] = start[static_cast<Eigen::Index>(j)];
            flat[flat.size() - n + j] = goal[static_cast<Eigen::Index>(j)];
        }
        check(foliated_motion_result_set_path(result, flat.data(), flat.size() / n, flat.size()));
    }

    Planner planner_;
    ConstraintFactory constraints_;
    ValidityFactory validity_;
    std::vector<double> lower_, upper_;
    double rho_{0.4};
    double range_{0.0};
    std::size_t tasks_{0};
};
}  // namespace foliated

#endif
