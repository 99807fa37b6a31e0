// Eigen 3.4 trips -Wmaybe-uninitialized inside its triangular products (a false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

// The binary's motion tasks (src/motion/mod.rs -> src/ffi.rs -> here): the request of the bridge turned into
// a foliated::ManifoldPlanning (include/foliated/ManifoldPlanning.h, the one implementation of one-manifold
// planning, shared with the public ManifoldMotion.h) over the robot's pose constraint, the world's validity
// and a recorder of the world's sample statuses, and its result turned into the bridge's reply.

#include "manifold_planner.h"

#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "constraint.h"
#include "foliated/GuidedStateSampler.h"
#include "foliated/ManifoldPlanning.h"
#include "foliated/src/ffi.rs.h"
#include "guard.h"
#include "world.h"

namespace foliated
{
namespace ob = ompl::base;

namespace
{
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

/// State validity = World::validity(q) == Valid (joint limits, self, environment and object collisions).
/// ManifoldPlanning's search guard wraps it (the deadline).
class WorldValidityChecker : public ob::StateValidityChecker
{
public:
    WorldValidityChecker(const ob::SpaceInformationPtr &si, World &world, bool constrained)
        : ob::StateValidityChecker(si), world_(&world), constrained_(constrained)
    {
    }

    bool isValid(const ob::State *state) const override
    {
        const double *q = constrained_ ? state->as<ob::ConstrainedStateSpace::StateType>()->data()
                                       : state->as<ob::RealVectorStateSpace::StateType>()->values;
        return world_->validity(q, nullptr) == Validity::Valid;
    }

private:
    World *world_;
    bool constrained_;
};

/// The world's classes of a sample (see manifold_planner.h for the mapping, SampleRecorder for the statuses),
/// recorded into the reply.
class WorldRecorder : public SampleRecorder
{
public:
    WorldRecorder(World &world, PlanReply &reply, std::size_t dof) : world_(world), reply_(reply), n_(dof) {}

    StateClass classify(const double *q) override
    {
        switch (world_.validity(q, nullptr))
        {
            case Validity::Valid:
                return StateClass::Valid;
            case Validity::ObjectCollision:
                return StateClass::ObjectCollision;
            case Validity::JointLimits:
                return StateClass::OutOfBounds;
            default:  // SelfCollision, EnvCollision: the robot alone is infeasible
                return StateClass::Invalid;
        }
    }

    void record(const double *q, int stage, int status) override
    {
        for (std::size_t i = 0; i < n_; ++i) reply_.record_q.push_back(q[i]);
        reply_.record_tag.push_back(static_cast<std::uint8_t>(stage * 8 + status));
    }

private:
    World &world_;
    PlanReply &reply_;
    std::size_t n_;
};

// Rust validates requests before they get here; this guards the C++ side against a mismatch.
std::string bad_request(const PlanRequest &req, std::size_t n)
{
    if (req.start.size() != n)
        return "start has " + std::to_string(req.start.size()) + " values, expected " + std::to_string(n);
    if (req.goals.empty() || req.goals.size() % n != 0)
        return "goals must hold a positive multiple of " + std::to_string(n) + " values";
    if (req.chart_origins.size() % n != 0)
        return "chart origins must hold a multiple of " + std::to_string(n) + " values";
    if (!(req.time_limit > 0.0))
        return "time limit must be positive";
    if (!(req.delta > 0.0) || !(req.waypoint_step > 0.0) || !(req.check_step > 0.0))
        return "delta, waypoint_step and check_step must be positive";
    return {};
}

std::vector<Eigen::VectorXd> split(const rust::Vec<double> &flat, std::size_t n)
{
    std::vector<Eigen::VectorXd> out;
    for (std::size_t i = 0; i + n <= flat.size(); i += n)
        out.emplace_back(Eigen::Map<const Eigen::VectorXd>(flat.data() + i, static_cast<Eigen::Index>(n)));
    return out;
}

PlanStatus reply_status(ManifoldPlanningResult::Status s)
{
    using S = ManifoldPlanningResult::Status;
    switch (s)
    {
        case S::Solved:
            return PlanStatus::Solved;
        case S::Timeout:
        case S::Stopped:  // (no termination condition is given here)
            return PlanStatus::Timeout;
        case S::PathRejected:
            return PlanStatus::PathRejected;
        case S::StartInvalid:
            return PlanStatus::StartInvalid;
        case S::GoalInvalid:
            return PlanStatus::GoalInvalid;
        case S::StartOffManifold:
            return PlanStatus::StartOffManifold;
        case S::GoalOffManifold:
            return PlanStatus::GoalOffManifold;
        case S::DegenerateChart:
            return PlanStatus::DegenerateChart;
    }
    return PlanStatus::Timeout;
}

PlanReply plan(World &world, const PlanRequest &req, GuidedSampler &sampler)
{
    const auto t0 = std::chrono::steady_clock::now();
    const Kinematics &kin = world.kinematics();
    const std::size_t n = kin.dof();
    PlanReply reply;
    reply.status = PlanStatus::Solved;
    reply.index = 0;
    reply.time_s = 0.0;
    reply.validity = Validity::Valid;
    reply.violation = 0.0;
    reply.atlas_charts = 0;
    reply.tree_states = 0;

    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    // OMPL's internal generators (nearest neighbours, simplifier, atlas) draw their seeds from one
    // process-wide generator; re-seeding it per query makes them repeatable when queries do not run
    // concurrently. The samples themselves come from the Rust guidance's own seeded generator.
    ompl::RNG::setSeed(ompl_seed(req.seed));
    if (const std::string bad = bad_request(req, n); !bad.empty())
    {
        reply.status = PlanStatus::BadRequest;
        reply.message = rust::String(bad);
        reply.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return reply;
    }
    reply.record_q.reserve(req.record_capacity * n);
    reply.record_tag.reserve(req.record_capacity);

    std::shared_ptr<PoseConstraint> constraint;
    if (req.constrained)
        constraint = PoseConstraint::from_data(kin, req.constraint);
    ManifoldPlanningSettings s;
    s.space = req.space == SpaceKind::Atlas ? ManifoldPlanningSettings::Space::Atlas
                                            : ManifoldPlanningSettings::Space::Projected;
    s.timeLimit = req.time_limit;
    s.started = t0;
    s.seed = req.seed;
    s.range = req.range;
    s.delta = req.delta;
    s.waypointStep = req.waypoint_step;
    s.checkStep = req.check_step;
    s.simplify = req.simplify;
    s.atlas = ManifoldPlanningSettings::Atlas{req.atlas.epsilon,
                                              req.atlas.rho,
                                              req.atlas.alpha,
                                              req.atlas.exploration,
                                              req.atlas.max_charts_per_extension,
                                              req.atlas.separate};
    if (constraint)
    {
        // The tangent balls of the projected space's charts: the rho_s an atlas of these parameters has.
        const double k = static_cast<double>(n - constraint->getCoDimension());
        s.chartRadius = req.atlas.rho / std::pow(1.0 - req.atlas.exploration, 1.0 / k);
        s.violation = [c = constraint.get()](const double *q) { return c->violation(q); };
        // The constraint's own test (the one the binary always used), with its SVD work buffers.
        s.fullRank = [c = constraint.get()](const double *q) { return c->full_rank(q); };
    }
    s.describe = [&world](const double *q)
    {
        std::vector<std::pair<std::string, std::string>> pairs;
        const Validity v = world.validity(q, &pairs);
        std::string d = validity_name(v);
        if (!pairs.empty())
            d += " (" + pairs[0].first + " -- " + pairs[0].second + ")";
        return d;
    };

    {
        // Every OMPL object goes before the reply leaves this block: nothing may record into it afterwards.
        std::vector<double> lower(n), upper(n);
        for (std::size_t j = 0; j < n; ++j)
        {
            lower[j] = kin.lower(j);
            upper[j] = kin.upper(j);
        }
        ManifoldPlanning planning(lower, upper, constraint, std::move(s));
        planning.setValidityChecker(
            std::make_shared<WorldValidityChecker>(planning.getSpaceInformation(), world, req.constrained));
        const Eigen::VectorXd start =
            Eigen::Map<const Eigen::VectorXd>(req.start.data(), static_cast<Eigen::Index>(n));
        const ManifoldPlanningResult r =
            planning.solve(start, split(req.goals, n), rust_guidance(sampler), split(req.chart_origins, n),
                           std::make_shared<WorldRecorder>(world, reply, n));
        reply.status = reply_status(r.status);
        reply.index = r.index;
        reply.violation = r.violation;
        reply.atlas_charts = r.atlasCharts;
        reply.tree_states = r.treeStates;
        reply.charts_usable.reserve(r.chartsUsable.size());
        for (auto u : r.chartsUsable) reply.charts_usable.push_back(u);
        reply.path.reserve(r.path.size());
        for (double x : r.path) reply.path.push_back(x);
        std::string message = r.message;
        if (r.status == ManifoldPlanningResult::Status::StartInvalid ||
            r.status == ManifoldPlanningResult::Status::GoalInvalid)
        {
            // The world's verdict and up to four colliding pairs.
            const bool is_start = r.status == ManifoldPlanningResult::Status::StartInvalid;
            const double *q = is_start ? req.start.data() : req.goals.data() + r.index * n;
            std::vector<std::pair<std::string, std::string>> pairs;
            reply.validity = world.validity(q, &pairs);
            std::ostringstream m;
            m << (is_start ? std::string("start") : "goal " + std::to_string(r.index))
              << " configuration is invalid: " << validity_name(reply.validity);
            for (std::size_t i = 0; i < pairs.size() && i < 4; ++i)
                m << (i == 0 ? " (" : ", ") << pairs[i].first << " -- " << pairs[i].second;
            if (!pairs.empty())
                m << ")";
            message = m.str();
        }
        if (r.status != ManifoldPlanningResult::Status::Solved)
            reply.message = rust::String(message);
    }
    reply.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return reply;
}
}  // namespace

PlanReply plan_in_manifold(World &world, const PlanRequest &request, GuidedSampler &sampler)
{
    return guarded("plan_in_manifold", [&] { return plan(world, request, sampler); });
}
}  // namespace foliated
