// Eigen 3.4 trips -Wmaybe-uninitialized inside its triangular products (a false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "manifold_planner.h"

#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/AtlasChart.h>
#include <ompl/base/spaces/constraint/AtlasStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <Eigen/LU>
#include <Eigen/QR>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "constraint.h"
#include "foliated/GuidedStateSampler.h"
#include "foliated/src/ffi.rs.h"
#include "guard.h"
#include "world.h"

namespace foliated
{
namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{
// Record codes, shared with src/motion/mod.rs (SampleStatus, Stage).
enum RecordStatus : std::uint8_t
{
    kValid = 0,
    kEnvCollision = 1,
    kObjectCollision = 2,
    kConstraintViolated = 3,
    kProjectionFailed = 4,
};
constexpr std::uint8_t kBefore = 0;
constexpr std::uint8_t kAfter = 1;

const char *validity_name(Validity v)
{
    switch (v)
    {
        case Validity::Valid:
            return "valid";
        case Validity::JointLimits:
            return "joint_limits";
        case Validity::SelfCollision:
            return "self_collision";
        case Validity::EnvCollision:
            return "env_collision";
        case Validity::ObjectCollision:
            return "object_collision";
    }
    return "invalid";
}

std::uint_fast32_t ompl_seed(std::uint64_t seed)
{
    // splitmix64, folded to OMPL's (0, 2^31) seed range.
    std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    const std::uint_fast32_t s = static_cast<std::uint_fast32_t>(z & 0x7fffffffULL);
    return s == 0 ? 1 : s;
}

double max_abs(const Eigen::VectorXd &a, const Eigen::VectorXd &b)
{
    return (b - a).cwiseAbs().maxCoeff();
}

/// A constrained space whose interpolate() walks only as far as it is asked to.
///
/// OMPL 1.5's ConstrainedStateSpace::interpolate(from, to, t) traverses the whole geodesic from `from` to
/// `to` (one projection per delta of distance) and then picks the state at fraction t; RRT-Connect calls it
/// with t = range / d for every extension towards a far sample, so each extension costs d / delta projections
/// instead of range / delta. This override walks the constrained space's own discreteGeodesic (projection or
/// chart steps) from `from` towards the ambient point at fraction t of the way to `to`, and returns its last
/// state: on the manifold, about t * d from `from` along the manifold, or `from` itself when no step succeeds
/// or the walk ends no closer to `to` (which RRT-Connect reads as "trapped", as for OMPL's version).
template <typename Base>
class PlanningSpace : public WithStateSampler<Base>
{
public:
    using WithStateSampler<Base>::WithStateSampler;

    void interpolate(const ob::State *from, const ob::State *to, double t, ob::State *state) const override
    {
        if (t >= 1.0)
        {
            Base::interpolate(from, to, t, state);
            return;
        }
        ob::State *target = this->allocState();
        const auto *a = from->as<ob::ConstrainedStateSpace::StateType>();
        const auto *b = to->as<ob::ConstrainedStateSpace::StateType>();
        auto *p = target->as<ob::ConstrainedStateSpace::StateType>();
        for (unsigned int i = 0; i < this->getAmbientDimension(); ++i)
            (*p)[i] = (*a)[i] + t * ((*b)[i] - (*a)[i]);
        std::vector<ob::State *> geodesic;
        this->discreteGeodesic(from, target, true, &geodesic);
        const ob::State *reached = geodesic.empty() ? from : geodesic.back();
        // No closer to `to` than `from` is: no progress, so `from` (trapped). Otherwise RRT-Connect's connect
        // loop adds the state and extends again from the same nearest state, to the same state, until the
        // deadline (95 % of the extensions of a failing atlas transport on Fetch pour_water were such).
        if (reached != from && this->distance(reached, to) >= this->distance(from, to))
            reached = from;
        this->copyState(state, reached);
        for (ob::State *s : geodesic) this->freeState(s);
        this->freeState(target);
    }
};

/// RRT-Connect that tells how many states its two trees hold.
class CountingRRTConnect : public og::RRTConnect
{
public:
    using og::RRTConnect::RRTConnect;

    std::size_t states() const
    {
        return (tStart_ ? tStart_->size() : 0) + (tGoal_ ? tGoal_->size() : 0);
    }
};

/// State validity = World::validity(q) == Valid (joint limits, self, environment and object collisions).
class WorldValidityChecker : public ob::StateValidityChecker
{
public:
    WorldValidityChecker(const ob::SpaceInformationPtr &si, World &world, bool constrained)
        : ob::StateValidityChecker(si), world_(&world), constrained_(constrained)
    {
    }

    bool isValid(const ob::State *state) const override
    {
        // RRT-Connect's connect loop (`while (gsc == ADVANCED)`) does not look at the termination
        // condition; on a constrained space it can advance for minutes. Past the deadline every state is
        // invalid, so each extension is trapped and the search returns on time.
        if (deadline_ && std::chrono::steady_clock::now() > *deadline_)
            return false;
        const double *q = constrained_ ? state->as<ob::ConstrainedStateSpace::StateType>()->data()
                                       : state->as<ob::RealVectorStateSpace::StateType>()->values;
        return world_->validity(q, nullptr) == Validity::Valid;
    }

    /// Makes every state invalid after `deadline` (during the search only); `std::nullopt` lifts it.
    void setDeadline(std::optional<std::chrono::steady_clock::time_point> deadline) { deadline_ = deadline; }

private:
    World *world_;
    bool constrained_;
    std::optional<std::chrono::steady_clock::time_point> deadline_;
};

/// The constrained motion validator with two guards for the search (OMPL 1.5.2's RRT-Connect has no
/// progress check): a motion of zero length is refused, so an extension that did not move (the projection
/// could not step) counts as trapped instead of adding a duplicate state forever; and past the deadline every
/// motion is refused, so the connect loop, which ignores the termination condition, ends on time.
class GuardedMotionValidator : public ob::MotionValidator
{
public:
    explicit GuardedMotionValidator(const ob::SpaceInformationPtr &si)
        : ob::MotionValidator(si), inner_(std::make_shared<ob::ConstrainedMotionValidator>(si))
    {
    }

    bool checkMotion(const ob::State *s1, const ob::State *s2) const override
    {
        if (searching_ && (expired() || si_->distance(s1, s2) <= 0.0))
            return false;
        return inner_->checkMotion(s1, s2);
    }

    bool checkMotion(const ob::State *s1, const ob::State *s2,
                     std::pair<ob::State *, double> &last) const override
    {
        if (searching_ && (expired() || si_->distance(s1, s2) <= 0.0))
        {
            if (last.first != nullptr)
                si_->copyState(last.first, s1);
            last.second = 0.0;
            return false;
        }
        return inner_->checkMotion(s1, s2, last);
    }

    /// Turns the guards on until `deadline`, or off with `std::nullopt`.
    void setSearch(std::optional<std::chrono::steady_clock::time_point> deadline)
    {
        searching_ = deadline.has_value();
        deadline_ = deadline.value_or(std::chrono::steady_clock::time_point{});
    }

private:
    bool expired() const { return std::chrono::steady_clock::now() > deadline_; }

    std::shared_ptr<ob::ConstrainedMotionValidator> inner_;
    bool searching_ = false;
    std::chrono::steady_clock::time_point deadline_{};
};

/// Classifies and records every sample (see manifold_planner.h for the mapping).
class Recorder : public SampleObserver
{
public:
    Recorder(World &world, PlanReply &reply, std::size_t dof) : world_(world), reply_(reply), n_(dof) {}

    void raw(const double *q, bool on_manifold) override
    {
        std::uint8_t status;
        switch (world_.validity(q, nullptr))
        {
            case Validity::Valid:
                status = on_manifold ? kValid : kConstraintViolated;
                break;
            case Validity::ObjectCollision:
                status = kObjectCollision;
                break;
            default:  // JointLimits, SelfCollision, EnvCollision: the robot alone is infeasible
                status = kEnvCollision;
                break;
        }
        push(q, kBefore, status);
    }

    void projected(const double *q, bool converged) override
    {
        std::uint8_t status = kProjectionFailed;
        if (converged)
        {
            switch (world_.validity(q, nullptr))
            {
                case Validity::Valid:
                    status = kValid;
                    break;
                case Validity::ObjectCollision:
                    status = kObjectCollision;
                    break;
                case Validity::JointLimits:  // projected outside the joint space: the projection failed
                    status = kProjectionFailed;
                    break;
                default:
                    status = kEnvCollision;
                    break;
            }
        }
        push(q, kAfter, status);
    }

private:
    void push(const double *q, std::uint8_t stage, std::uint8_t status)
    {
        for (std::size_t i = 0; i < n_; ++i) reply_.record_q.push_back(q[i]);
        reply_.record_tag.push_back(static_cast<std::uint8_t>(stage * 8 + status));
    }

    World &world_;
    PlanReply &reply_;
    std::size_t n_;
};

/// One query, from request to reply.
class ManifoldPlanner
{
public:
    ManifoldPlanner(World &world, const PlanRequest &request, GuidedSampler &sampler)
        : world_(world),
          req_(request),
          sampler_(sampler),
          kin_(world.kinematics()),
          n_(kin_.dof()),
          t0_(std::chrono::steady_clock::now())
    {
    }

    PlanReply run()
    {
        reply_.status = PlanStatus::Solved;
        reply_.index = 0;
        reply_.time_s = 0.0;
        reply_.validity = Validity::Valid;
        reply_.violation = 0.0;
        reply_.atlas_charts = 0;
        reply_.tree_states = 0;
        plan();
        // OMPL objects go before the reply leaves: nothing may record into it afterwards.
        planner_.reset();
        pdef_.reset();
        si_.reset();
        space_.reset();
        reply_.time_s = elapsed();
        return std::move(reply_);
    }

private:
    double elapsed() const
    {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    }

    void fail(PlanStatus status, const std::string &message)
    {
        reply_.status = status;
        reply_.message = rust::String(message);
    }

    // Rust validates requests before they get here; this guards the C++ side against a mismatch.
    bool validate_request()
    {
        std::string bad;
        if (req_.start.size() != n_)
            bad =
                "start has " + std::to_string(req_.start.size()) + " values, expected " + std::to_string(n_);
        else if (req_.goals.empty() || req_.goals.size() % n_ != 0)
            bad = "goals must hold a positive multiple of " + std::to_string(n_) + " values";
        else if (req_.chart_origins.size() % n_ != 0)
            bad = "chart origins must hold a multiple of " + std::to_string(n_) + " values";
        else if (!(req_.time_limit > 0.0))
            bad = "time limit must be positive";
        else if (!(req_.delta > 0.0) || !(req_.waypoint_step > 0.0) || !(req_.check_step > 0.0))
            bad = "delta, waypoint_step and check_step must be positive";
        if (bad.empty())
            return true;
        fail(PlanStatus::BadRequest, bad);
        return false;
    }

    // ---- spaces -------------------------------------------------------------------------------------------

    void build_spaces()
    {
        auto ambient = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned int>(n_));
        ob::RealVectorBounds bounds(static_cast<unsigned int>(n_));
        for (std::size_t j = 0; j < n_; ++j)
        {
            bounds.setLow(static_cast<unsigned int>(j), kin_.lower(j));
            bounds.setHigh(static_cast<unsigned int>(j), kin_.upper(j));
        }
        ambient->setBounds(bounds);
        if (!req_.constrained)
        {
            auto space =
                std::make_shared<WithStateSampler<ob::RealVectorStateSpace>>(static_cast<unsigned int>(n_));
            space->setBounds(bounds);
            guided_ = space.get();
            space_ = space;
            si_ = std::make_shared<ob::SpaceInformation>(space_);
            // Motion checks every 0.008 rad (Euclidean) of joint motion: finer than the 0.01 rad per joint of
            // the dense re-check, so that a path OMPL accepts is not rejected by the re-check.
            si_->setStateValidityCheckingResolution(std::min(1.0, 0.008 / space_->getMaximumExtent()));
            return;
        }
        constraint_ = PoseConstraint::from_data(kin_, req_.constraint);
        if (req_.space == SpaceKind::Atlas)
        {
            auto space = std::make_shared<PlanningSpace<ob::AtlasStateSpace>>(ambient, constraint_,
                                                                              req_.atlas.separate);
            space->setExploration(req_.atlas.exploration);
            space->setEpsilon(req_.atlas.epsilon);
            space->setRho(req_.atlas.rho);
            space->setAlpha(req_.atlas.alpha);
            space->setMaxChartsPerExtension(req_.atlas.max_charts_per_extension);
            atlas_ = space.get();
            guided_ = space.get();
            space_ = space;
        }
        else
        {
            auto space = std::make_shared<PlanningSpace<ob::ProjectedStateSpace>>(ambient, constraint_);
            guided_ = space.get();
            space_ = space;
        }
        constrained_space_ = space_->as<ob::ConstrainedStateSpace>();
        constrained_space_->setDelta(req_.delta);
        si_ = std::make_shared<ob::ConstrainedSpaceInformation>(space_);
        motion_validator_ = std::make_shared<GuardedMotionValidator>(si_);
        si_->setMotionValidator(motion_validator_);
    }

    double *values(ob::State *s) const
    {
        return req_.constrained ? s->as<ob::ConstrainedStateSpace::StateType>()->data()
                                : s->as<ob::RealVectorStateSpace::StateType>()->values;
    }

    ob::State *make_state(const double *q) const
    {
        ob::State *s = si_->allocState();
        std::copy(q, q + n_, values(s));
        return s;
    }

    // ---- start / goal checks ------------------------------------------------------------------------------

    // Returns false (with the reply's status set) when q is not a valid configuration of the manifold.
    bool check_endpoint(const double *q, bool is_start, std::size_t index)
    {
        std::vector<std::pair<std::string, std::string>> pairs;
        const Validity v = world_.validity(q, &pairs);
        const std::string who = is_start ? std::string("start") : "goal " + std::to_string(index);
        if (v != Validity::Valid)
        {
            std::ostringstream m;
            m << who << " configuration is invalid: " << validity_name(v);
            for (std::size_t i = 0; i < pairs.size() && i < 4; ++i)
                m << (i == 0 ? " (" : ", ") << pairs[i].first << " -- " << pairs[i].second;
            if (!pairs.empty())
                m << ")";
            fail(is_start ? PlanStatus::StartInvalid : PlanStatus::GoalInvalid, m.str());
            reply_.validity = v;
            reply_.index = index;
            return false;
        }
        if (constraint_)
        {
            const Eigen::Map<const Eigen::VectorXd> x(q, static_cast<Eigen::Index>(n_));
            if (!constraint_->isSatisfied(x))
            {
                reply_.violation = constraint_->violation(q);
                reply_.index = index;
                fail(is_start ? PlanStatus::StartOffManifold : PlanStatus::GoalOffManifold,
                     who + " configuration is off the manifold: |F| = " + std::to_string(reply_.violation) +
                         " > tolerance " + std::to_string(constraint_->getTolerance()));
                return false;
            }
        }
        return true;
    }

    // ---- charts -------------------------------------------------------------------------------------------

    bool tangent_basis(const Eigen::VectorXd &q, Eigen::MatrixXd &basis) const
    {
        if (!constraint_->full_rank(q.data()))
            return false;
        const std::size_t m = constraint_->getCoDimension();
        Eigen::MatrixXd j(m, n_);
        constraint_->jacobian(q, j);
        Eigen::FullPivLU<Eigen::MatrixXd> lu = j.fullPivLu();
        const std::size_t k = n_ - m;
        basis = lu.kernel().householderQr().householderQ() * Eigen::MatrixXd::Identity(n_, k);
        return true;
    }

    // Anchors start and goals in the atlas; false (status set) when one is degenerate.
    bool anchor_endpoints()
    {
        for (std::size_t i = 0; i <= goal_count(); ++i)
        {
            const double *q = i == 0 ? req_.start.data() : req_.goals.data() + (i - 1) * n_;
            const std::string who = i == 0 ? std::string("start") : "goal " + std::to_string(i - 1);
            if (!constraint_->full_rank(q))
            {
                fail(PlanStatus::DegenerateChart, "the constraint Jacobian is rank deficient at the " + who +
                                                      ": no atlas chart can be made there");
                reply_.index = i == 0 ? 0 : i - 1;
                return false;
            }
            ob::State *s = make_state(q);
            try
            {
                atlas_->anchorChart(s);
            }
            catch (const ompl::Exception &e)
            {
                si_->freeState(s);
                fail(PlanStatus::DegenerateChart, "atlas chart at the " + who + ": " + e.what());
                reply_.index = i == 0 ? 0 : i - 1;
                return false;
            }
            si_->freeState(s);
        }
        return true;
    }

    // One TangentChart per guidance chart origin, in the guidance's order (Rust draws chart indices by
    // origin). An origin that cannot be projected onto the manifold, or where the Jacobian is rank deficient,
    // gets an unusable entry (NaN origin) and is reported; Rust is told not to draw it.
    void build_guidance_charts()
    {
        const std::size_t count = req_.chart_origins.size() / n_;
        const std::size_t k = constraint_ ? n_ - constraint_->getCoDimension() : n_;
        std::vector<std::uint8_t> usable(count, 0);
        charts_.assign(count, TangentChart{});
        for (auto &c : charts_)
        {
            c.origin = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n_),
                                                 std::numeric_limits<double>::quiet_NaN());
            c.basis = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_), static_cast<Eigen::Index>(k));
        }
        double rho_s = 0.0;
        if (constraint_)
        {
            rho_s = atlas_ != nullptr ? atlas_->getRho_s()
                                      : req_.atlas.rho / std::pow(1.0 - req_.atlas.exploration, 1.0 / k);
            for (std::size_t i = 0; i < count; ++i)
            {
                Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(req_.chart_origins.data() + i * n_,
                                                                      static_cast<Eigen::Index>(n_));
                if (!constraint_->isSatisfied(x) && !constraint_->project(x))
                    continue;  // cannot put the origin on the manifold
                TangentChart chart;
                if (!tangent_basis(x, chart.basis))
                    continue;  // degenerate
                if (atlas_ != nullptr)
                {
                    ob::State *s = make_state(x.data());
                    try
                    {
                        chart.atlas = atlas_->anchorChart(s);
                    }
                    catch (const ompl::Exception &)
                    {
                        chart.atlas = nullptr;
                    }
                    si_->freeState(s);
                    if (chart.atlas == nullptr)
                        continue;
                    // The atlas chart's own origin and basis, so that phi here agrees with the chart's psi.
                    Eigen::VectorXd u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(k));
                    Eigen::VectorXd col(static_cast<Eigen::Index>(n_));
                    chart.atlas->phi(u, x);
                    for (std::size_t c = 0; c < k; ++c)
                    {
                        u.setZero();
                        u[static_cast<Eigen::Index>(c)] = 1.0;
                        chart.atlas->phi(u, col);
                        chart.basis.col(static_cast<Eigen::Index>(c)) = col - x;
                    }
                }
                chart.origin = x;
                charts_[i] = std::move(chart);
                usable[i] = 1;
            }
        }
        reply_.charts_usable.reserve(count);
        for (auto u : usable) reply_.charts_usable.push_back(u);
        sampler_.set_charts(rust::Slice<const std::uint8_t>(usable.data(), usable.size()), rho_s);
    }

    std::size_t goal_count() const { return req_.goals.size() / n_; }

    // ---- planning -----------------------------------------------------------------------------------------

    void plan()
    {
        ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
        // OMPL's internal generators (nearest neighbours, simplifier, atlas) draw their seeds from one
        // process-wide generator; re-seeding it per query makes them repeatable when queries do not run
        // concurrently. The samples themselves come from the Rust guidance's own seeded generator.
        ompl::RNG::setSeed(ompl_seed(req_.seed));
        if (!validate_request())
            return;
        reply_.record_q.reserve(req_.record_capacity * n_);
        reply_.record_tag.reserve(req_.record_capacity);

        build_spaces();
        checker_ = std::make_shared<WorldValidityChecker>(si_, world_, req_.constrained);
        si_->setStateValidityChecker(checker_);
        si_->setup();

        if (!check_endpoint(req_.start.data(), true, 0))
            return;
        for (std::size_t g = 0; g < goal_count(); ++g)
            if (!check_endpoint(req_.goals.data() + g * n_, false, g))
                return;
        if (atlas_ != nullptr && !anchor_endpoints())
            return;
        build_guidance_charts();

        auto source = rust_guidance(sampler_);
        auto observer = std::make_shared<Recorder>(world_, reply_, n_);
        auto charts = std::make_shared<std::vector<TangentChart>>(charts_);
        guided_->setSamplerAllocator(
            [source, observer, charts](const ob::StateSpace *space)
            { return std::make_shared<GuidedStateSampler>(space, source, *charts, observer); });

        pdef_ = std::make_shared<ob::ProblemDefinition>(si_);
        ob::State *start = make_state(req_.start.data());
        pdef_->addStartState(start);
        si_->freeState(start);
        auto goals = std::make_shared<ob::GoalStates>(si_);
        for (std::size_t g = 0; g < goal_count(); ++g)
        {
            ob::State *s = make_state(req_.goals.data() + g * n_);
            goals->addState(s);
            si_->freeState(s);
        }
        pdef_->setGoal(goals);

        planner_ = std::make_shared<CountingRRTConnect>(si_);
        // Exact, and free of random pivots (GNAT's come from the process-wide seed sequence): the trees grow
        // the same way for the same samples whatever else runs in the process.
        planner_->setNearestNeighbors<ompl::NearestNeighborsLinear>();
        if (req_.range > 0.0)
            planner_->setRange(req_.range);
        planner_->setProblemDefinition(pdef_);
        planner_->setup();

        const double remaining = req_.time_limit - elapsed();
        if (remaining <= 0.0)
        {
            fail(PlanStatus::Timeout, "the time limit was spent before planning started (chart anchoring)");
            return;
        }
        const auto deadline = std::chrono::steady_clock::now() +
                              std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(remaining));
        // A path the dense re-check of finish() rejects (a chord grazing an obstacle between the states
        // the search checked) is not a solution: the search starts again, within the time that is left.
        std::string rejected;
        for (;;)
        {
            const double left = req_.time_limit - elapsed();
            if (!(left > 0.0))
                break;
            checker_->setDeadline(deadline);
            if (motion_validator_)
                motion_validator_->setSearch(deadline);
            const ob::PlannerStatus status = planner_->solve(ob::timedPlannerTerminationCondition(left));
            checker_->setDeadline(std::nullopt);
            if (motion_validator_)
                motion_validator_->setSearch(std::nullopt);
            if (atlas_ != nullptr)
                reply_.atlas_charts = atlas_->getChartCount();
            reply_.tree_states = planner_->states();
            if (status == ob::PlannerStatus::TIMEOUT || status == ob::PlannerStatus::APPROXIMATE_SOLUTION)
                break;
            if (status != ob::PlannerStatus::EXACT_SOLUTION)
                throw std::runtime_error(std::string("RRT-Connect: ") + status.asString());

            og::PathGeometric path(*pdef_->getSolutionPath()->as<og::PathGeometric>());
            if (req_.simplify)
                shortcut(path);
            finish(path);
            if (reply_.status != PlanStatus::PathRejected)
                return;
            rejected = std::string(reply_.message);
            planner_->clear();
            pdef_->clearSolutionPaths();
        }
        if (!rejected.empty())
            fail(PlanStatus::PathRejected, rejected + " (and no other path within the time limit)");
        else
            fail(PlanStatus::Timeout, "no path within " + std::to_string(req_.time_limit) + " s");
    }

    // Random shortcuts (a pair of path states joined by the space's own motion check replaces the states
    // between them), drawn from a generator seeded by the request rather than OMPL's PathSimplifier, whose
    // generator comes from the process-wide seed sequence. Stops early only when the time limit is reached.
    void shortcut(og::PathGeometric &path)
    {
        std::mt19937_64 rng(req_.seed ^ 0x5bd1e9955bd1e995ULL);
        auto &states = path.getStates();
        const std::size_t attempts = std::min<std::size_t>(4 * states.size() + 20, 400);
        for (std::size_t a = 0; a < attempts && states.size() > 2; ++a)
        {
            if (elapsed() > req_.time_limit)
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

    // ---- the returned path --------------------------------------------------------------------------------

    std::string describe(const Eigen::VectorXd &q) const
    {
        std::vector<std::pair<std::string, std::string>> pairs;
        const Validity v = world_.validity(q.data(), &pairs);
        std::string s = validity_name(v);
        if (!pairs.empty())
            s += " (" + pairs[0].first + " -- " + pairs[0].second + ")";
        return s;
    }

    // Checks the chord from a to b at check_step and b itself, refining a chord that leaves the manifold with
    // projected midpoints (at most `depth` bisections). Appends the states after a up to b to `out`.
    bool refine(const Eigen::VectorXd &a, const Eigen::VectorXd &b, int depth,
                std::vector<Eigen::VectorXd> &out, std::string &why)
    {
        const double d = max_abs(a, b);
        if (constraint_ && d > 2.0 * req_.waypoint_step + 1e-12)
        {
            why = "discontinuity: consecutive waypoints differ by " + std::to_string(d) + " rad";
            return false;
        }
        // ceil(d / check_step) points at j / m: the grid of the independent verifier (src/verify/, the same
        // formula with its step, 0.01 rad = the default check_step), so a grazing contact cannot pass here
        // and fail there.
        const int m = std::max(1, static_cast<int>(std::ceil(d / req_.check_step)));
        Eigen::VectorXd x(static_cast<Eigen::Index>(n_));
        bool chord_on_manifold = true;
        for (int j = 1; j <= m; ++j)
        {
            x = a + (b - a) * (static_cast<double>(j) / m);
            if (world_.validity(x.data(), nullptr) != Validity::Valid)
            {
                why = (j == m ? "waypoint " : "between waypoints: ") + describe(x);
                return false;
            }
            if (constraint_ && !constraint_->isSatisfied(x))
            {
                if (j == m)
                {
                    why = "waypoint off the manifold: |F| = " +
                          std::to_string(constraint_->violation(x.data()));
                    return false;
                }
                chord_on_manifold = false;
                break;
            }
        }
        if (chord_on_manifold)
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

    void finish(og::PathGeometric &path)
    {
        std::vector<Eigen::VectorXd> coarse;
        for (std::size_t i = 0; i < path.getStateCount(); ++i)
            coarse.emplace_back(
                Eigen::Map<const Eigen::VectorXd>(values(path.getState(i)), static_cast<Eigen::Index>(n_)));
        if (coarse.empty())
            throw std::runtime_error("RRT-Connect returned an empty path");

        // Densify: along the constrained space's geodesic (delta steps), then linear + projected steps of at
        // most waypoint_step per joint between geodesic states.
        std::vector<Eigen::VectorXd> dense{coarse.front()};
        std::string why;
        if (constraint_)
        {
            for (std::size_t i = 0; i + 1 < coarse.size(); ++i)
            {
                std::vector<Eigen::VectorXd> pts;
                std::vector<ob::State *> geodesic;
                const bool ok = constrained_space_->discreteGeodesic(path.getState(i), path.getState(i + 1),
                                                                     true, &geodesic);
                for (ob::State *s : geodesic)
                {
                    Eigen::VectorXd p =
                        Eigen::Map<const Eigen::VectorXd>(values(s), static_cast<Eigen::Index>(n_));
                    const Eigen::VectorXd &last = pts.empty() ? coarse[i] : pts.back();
                    if (max_abs(last, p) > 1e-12)
                        pts.push_back(p);
                    si_->freeState(s);
                }
                (void)ok;  // a failed geodesic leaves the rest of the segment to the projected steps below
                if (pts.empty() || max_abs(pts.back(), coarse[i + 1]) > 1e-12)
                    pts.push_back(coarse[i + 1]);
                Eigen::VectorXd prev = coarse[i];
                for (const auto &p : pts)
                {
                    const double d = max_abs(prev, p);
                    const int m = std::max(1, static_cast<int>(std::ceil(d / req_.waypoint_step)));
                    for (int j = 1; j < m; ++j)
                    {
                        Eigen::VectorXd x = prev + (p - prev) * (static_cast<double>(j) / m);
                        if (!constraint_->project(x))
                        {
                            fail(PlanStatus::PathRejected, "projection failed while densifying segment " +
                                                               std::to_string(i) + " of the path");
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

        // Re-check densely: every waypoint and the chords between them (collision and constraint).
        if (world_.validity(dense.front().data(), nullptr) != Validity::Valid)
        {
            fail(PlanStatus::PathRejected, "path rejected: first waypoint " + describe(dense.front()));
            return;
        }
        std::vector<Eigen::VectorXd> checked{dense.front()};
        for (std::size_t i = 0; i + 1 < dense.size(); ++i)
            if (!refine(dense[i], dense[i + 1], 6, checked, why))
            {
                fail(PlanStatus::PathRejected, "path rejected at segment " + std::to_string(i) + ": " + why);
                return;
            }

        // The reached goal: the one nearest to the last waypoint (RRT-Connect ends exactly on one).
        std::size_t best = 0;
        double best_d = std::numeric_limits<double>::infinity();
        for (std::size_t g = 0; g < goal_count(); ++g)
        {
            const Eigen::Map<const Eigen::VectorXd> goal(req_.goals.data() + g * n_,
                                                         static_cast<Eigen::Index>(n_));
            const double d = (goal - checked.back()).norm();
            if (d < best_d)
            {
                best_d = d;
                best = g;
            }
        }
        reply_.index = best;
        reply_.path.reserve(checked.size() * n_);
        for (const auto &w : checked)
            for (std::size_t j = 0; j < n_; ++j) reply_.path.push_back(w[static_cast<Eigen::Index>(j)]);
        reply_.status = PlanStatus::Solved;
    }

    World &world_;
    const PlanRequest &req_;
    GuidedSampler &sampler_;
    const Kinematics &kin_;
    const std::size_t n_;
    const std::chrono::steady_clock::time_point t0_;
    PlanReply reply_;

    std::shared_ptr<PoseConstraint> constraint_;
    ob::StateSpacePtr space_;
    ob::ConstrainedStateSpace *constrained_space_{nullptr};
    ob::AtlasStateSpace *atlas_{nullptr};
    SamplerAllocatorHook *guided_{nullptr};  // the space, as the owner of the sampler allocator
    ob::SpaceInformationPtr si_;
    ob::ProblemDefinitionPtr pdef_;
    std::shared_ptr<CountingRRTConnect> planner_;
    std::shared_ptr<WorldValidityChecker> checker_;
    std::shared_ptr<GuardedMotionValidator> motion_validator_;
    std::vector<TangentChart> charts_;
};
}  // namespace

PlanReply plan_in_manifold(World &world, const PlanRequest &request, GuidedSampler &sampler)
{
    return guarded("plan_in_manifold", [&] { return ManifoldPlanner(world, request, sampler).run(); });
}
}  // namespace foliated
