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
#include "foliated/ManifoldMotion.h"
#include "foliated/foliated.hpp"

namespace foliated
{
/** \brief Checks that \a lower and \a upper are the joint bounds of \a problem; throws ompl::Exception naming
    the first joint that differs. */
inline void checkBounds(const Problem &problem, const std::vector<double> &lower,
                        const std::vector<double> &upper, const std::string &who)
{
    const std::size_t n = problem.info().dof;
    if (lower.size() != n || upper.size() != n)
        throw ompl::Exception(who + ": bounds of " + std::to_string(lower.size()) + " and " +
                              std::to_string(upper.size()) + " values, but the problem has " +
                              std::to_string(n) + " joints");
    std::vector<double> lo(n), hi(n);
    check(foliated_problem_bounds(problem.get(), lo.data(), hi.data(), n));
    for (std::size_t j = 0; j < n; ++j)
        if (lo[j] != lower[j] || hi[j] != upper[j])
            throw ompl::Exception(who + ": the bounds of joint " + std::to_string(j) + " are [" +
                                  std::to_string(lower[j]) + ", " + std::to_string(upper[j]) +
                                  "], but the problem's are [" + std::to_string(lo[j]) + ", " +
                                  std::to_string(hi[j]) + "]");
}

/** \brief The paper's task planners over manifolds the application defines (see FoliatedRepMap.h for the
    same as an ompl::base::Planner).

    The application gives a Problem it built (foliations, intersections, queries; see foliated.h), a factory
    of ompl::base::Constraint per manifold (nullptr for a manifold without constraint) and a factory of
    ompl::base::StateValidityChecker per manifold. The task planner (in the library) chooses the leads and
    learns from every motion; each motion task is planned here with OMPL by ManifoldMotion (RRT-Connect, or
    the planner of setPlannerAllocator(), on a ProjectedStateSpace or an AtlasStateSpace as the variant asks),
    sampling from the task's guidance through GuidedStateSampler, every sample reported back to the task
    planner with its status.

    \code
    foliated::FoliatedPlanner planner(problem, "repmap", &gmm, constraintOf, checkerOf, lower, upper);
    foliated::Solution s = planner.solve(0);
    \endcode */
class FoliatedPlanner
{
public:
    /** \brief A manifold's constraint, or nullptr when the manifold is the whole joint space. */
    using ConstraintFactory = ManifoldMotion::ConstraintFactory;
    /** \brief A manifold's validity checker for the space information of its motion task. */
    using ValidityFactory = ManifoldMotion::ValidityFactory;

    /** \brief Planner \a name over \a problem (whose bounds must be \a lower, \a upper: ompl::Exception
        otherwise); the `repmap*` planners need \a gmm. */
    FoliatedPlanner(const Problem &problem, const std::string &name, const Gmm *gmm,
                    ConstraintFactory constraints, ValidityFactory validity, std::vector<double> lower,
                    std::vector<double> upper)
        : planner_(name, problem, gmm), motion_(std::move(constraints), std::move(validity), lower, upper)
    {
        checkBounds(problem, lower, upper, "foliated::FoliatedPlanner");
        // This class's documented convention: a nullptr constraint is the whole joint space.
        motion_.setAllFreeWhenUnconstrained(true);
    }

    /** \brief Solves query \a query. Throws ompl::Exception on misuse (e.g. a constraint of the wrong
        ambient dimension) and foliated::Error for a failed call; a query without solution is not an error. */
    Solution solve(std::size_t query, const foliated_options &options = defaultOptions())
    {
        return motion_.run(
            [&](foliated_motion_fn fn, void *user, foliated_solution **out)
            { return foliated_planner_solve_with(planner_.get(), query, &options, fn, user, out); },
            ompl::base::plannerNonTerminatingCondition());
    }

    /** \brief Radius of the tangent balls chart points are drawn from (the atlas's rho). Default 0.4. */
    void setChartRadius(double rho) { motion_.setChartRadius(rho); }

    /** \brief RRT-Connect's range (the longest extension); 0 (default) lets OMPL choose. */
    void setRange(double range) { motion_.setRange(range); }

    /** \brief The OMPL planner of every motion task (RRT-Connect when empty). */
    void setPlannerAllocator(ompl::base::PlannerAllocator allocator)
    {
        motion_.setPlannerAllocator(std::move(allocator));
    }

    /** \brief Motion tasks planned so far. */
    std::size_t motionTasks() const { return motion_.motionTasks(); }

private:
    Planner planner_;
    ManifoldMotion motion_;
};
}  // namespace foliated

#endif
