/* The deadline of a motion task's search, inside OMPL's loops (BSD-3-Clause, part of the `foliated` project).

   Part of one-manifold planning (ManifoldPlanning.h). */

#ifndef FOLIATED_SEARCH_GUARD_
#define FOLIATED_SEARCH_GUARD_

#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>

#include <chrono>
#include <memory>
#include <utility>

namespace foliated
{
namespace detail
{
/** When the search of a motion task must end: a deadline on the steady clock and, optionally, a termination
    condition. Inactive outside the search. */
class SearchClock
{
public:
    void begin(std::chrono::steady_clock::time_point deadline,
               const ompl::base::PlannerTerminationCondition *stop)
    {
        deadline_ = deadline;
        stop_ = stop;
        active_ = true;
    }
    void end()
    {
        active_ = false;
        stop_ = nullptr;
    }
    bool active() const { return active_; }
    bool expired() const
    {
        return std::chrono::steady_clock::now() > deadline_ || (stop_ != nullptr && (*stop_)());
    }

private:
    bool active_{false};
    std::chrono::steady_clock::time_point deadline_{};
    const ompl::base::PlannerTerminationCondition *stop_{nullptr};
};

/** The application's (or the world's) checker, refusing every state once the search is over time: OMPL
    1.5's RRT-Connect connect loop (`while (gsc == ADVANCED)`) never looks at the termination condition, and
    on a constrained space it can advance for minutes; with every state invalid each extension is trapped and
    the search returns within one extension. */
class SearchGuard : public ompl::base::StateValidityChecker
{
public:
    SearchGuard(const ompl::base::SpaceInformationPtr &si, ompl::base::StateValidityCheckerPtr inner,
                std::shared_ptr<const SearchClock> clock)
        : ompl::base::StateValidityChecker(si), inner_(std::move(inner)), clock_(std::move(clock))
    {
    }

    bool isValid(const ompl::base::State *state) const override
    {
        if (clock_->active() && clock_->expired())
            return false;
        return inner_->isValid(state);
    }

    const ompl::base::StateValidityChecker *inner() const { return inner_.get(); }

private:
    ompl::base::StateValidityCheckerPtr inner_;
    std::shared_ptr<const SearchClock> clock_;
};

/** The constrained motion validator, refusing during the search a motion of zero length (an extension the
    projection could not move counts as trapped, instead of adding the same state forever; OMPL 1.5.2's
    RRT-Connect has no progress check) and every motion once the search is over time. */
class GuardedMotionValidator : public ompl::base::MotionValidator
{
public:
    GuardedMotionValidator(const ompl::base::SpaceInformationPtr &si,
                           std::shared_ptr<const SearchClock> clock)
        : ompl::base::MotionValidator(si),
          inner_(std::make_shared<ompl::base::ConstrainedMotionValidator>(si)),
          clock_(std::move(clock))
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

private:
    bool refuse(const ompl::base::State *s1, const ompl::base::State *s2) const
    {
        return clock_->active() && (clock_->expired() || si_->distance(s1, s2) <= 0.0);
    }

    std::shared_ptr<ompl::base::ConstrainedMotionValidator> inner_;
    std::shared_ptr<const SearchClock> clock_;
};
}  // namespace detail
}  // namespace foliated

#endif
