/* atlas_guided: an OMPL application using foliated::GuidedStateSampler with a stock planner (BSD-3-Clause,
   part of the `foliated` project).

   A point in R^3 constrained to the unit sphere |x| = 1, planned with OMPL's RRT-Connect on an
   AtlasStateSpace whose samples come from a GuidedStateSampler. A wall, the band |x| < 0.1 (a great circle
   through the poles), separates the start (1, 0, 0) from the goal (-1, 0, 0); the only way through is a
   small window at latitude 30 degrees on the y < 0 side. The guidance is this program's own seeded source:
   Gaussian draws around a few points on the sphere, Gaussian points of a tangent chart at the window and,
   sometimes, uniform draws in the ambient bounds.

   Usage: atlas_guided [BENCHMARK_LOG]

   Exits 0 only when the query is solved, every state of the interpolated path is on the sphere (within
   1e-3) and valid, and the guided sampler was really used. With BENCHMARK_LOG, it then benchmarks
   RRT-Connect with the atlas's own sampler against RRT-Connect with the guided sampler and writes OMPL's
   benchmark log there (read it with `ompl_benchmark_statistics BENCHMARK_LOG -d results.db`). */

#include <foliated/GuidedStateSampler.h>
#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/AtlasStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/tools/benchmark/Benchmark.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{
/// Half-width of the wall |x| < kWall.
constexpr double kWall = 0.1;
/// Height of the centre of the window through the wall, on the y < 0 side.
constexpr double kWindowZ = 0.5;
/// Half-height of the window: |z - kWindowZ| < kWindow.
constexpr double kWindow = 0.08;
/// How far a path state may be from the sphere.
constexpr double kOnSphere = 1e-3;
/// RRT-Connect's step (OMPL's default here, 20% of the space's extent, would cross half the sphere at once).
constexpr double kRange = 0.25;
/// The seed of OMPL's process-wide generator and of the guidance.
constexpr std::uint32_t kSeed = 7;

/// F(x) = |x| - 1: the unit sphere in R^3, a 2-manifold, with the analytic Jacobian x^T / |x|.
class SphereConstraint : public ob::Constraint
{
public:
    SphereConstraint() : ob::Constraint(3, 1) {}

    void function(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::VectorXd> out) const override
    {
        out[0] = x.norm() - 1.0;
    }

    void jacobian(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::MatrixXd> out) const override
    {
        out = x.transpose().normalized();
    }
};

/// Valid unless inside the wall |x| < kWall, except in its window (y < 0, |z - kWindowZ| < kWindow).
bool isValid(const ob::State *state)
{
    const auto &x = *state->as<ob::ConstrainedStateSpace::StateType>();
    if (std::abs(x[0]) >= kWall)
        return true;
    return x[1] < 0.0 && std::abs(x[2] - kWindowZ) < kWindow;
}

/// The guidance: a seeded mixture over configurations and points of one tangent chart.
///
/// With probability \c uniform a configuration uniform in the ambient bounds; with probability \c chart a
/// Gaussian point (standard deviation \c sigma) of the tangent space of chart 0; otherwise a configuration
/// drawn from a Gaussian (standard deviation \c sigma) around one of \c centres, chosen uniformly.
class SeededGaussianSource : public foliated::GuidanceSource
{
public:
    SeededGaussianSource(std::uint32_t seed, std::vector<Eigen::Vector3d> centres, double sigma,
                         double uniform, double chart, double low, double high)
        : rng_(seed),
          centres_(std::move(centres)),
          sigma_(sigma),
          uniform_(uniform),
          chart_(chart),
          box_(low, high),
          pick_(0, centres_.size() - 1)
    {
    }

    foliated::GuidedDraw draw(double *q, std::size_t n, double *u, std::size_t k) override
    {
        using Kind = foliated::GuidedDraw::Kind;
        if (n != 3 || k != 2 || centres_.empty())
            return {Kind::Failed, 0};
        const double r = unit_(rng_);
        if (r < uniform_)
        {
            ++counts_[0];
            for (std::size_t i = 0; i < n; ++i) q[i] = box_(rng_);
            return {Kind::Configuration, 0};
        }
        if (r < uniform_ + chart_)
        {
            ++counts_[1];
            for (std::size_t i = 0; i < k; ++i) u[i] = sigma_ * normal_(rng_);
            return {Kind::ChartPoint, 0};
        }
        ++counts_[2];
        const Eigen::Vector3d &c = centres_[pick_(rng_)];
        for (std::size_t i = 0; i < n; ++i) q[i] = c[static_cast<Eigen::Index>(i)] + sigma_ * normal_(rng_);
        return {Kind::Configuration, 0};
    }

    /// Draws so far: uniform, chart point, Gaussian configuration.
    const std::array<std::size_t, 3> &counts() const { return counts_; }

private:
    std::mt19937 rng_;
    std::vector<Eigen::Vector3d> centres_;
    double sigma_;
    double uniform_;
    double chart_;
    std::uniform_real_distribution<double> box_;
    std::uniform_int_distribution<std::size_t> pick_;
    std::uniform_real_distribution<double> unit_{0.0, 1.0};
    std::normal_distribution<double> normal_{0.0, 1.0};
    std::array<std::size_t, 3> counts_{};
};

using AtlasSpace = foliated::WithStateSampler<ob::AtlasStateSpace>;

/// The problem, its guided sampler allocator and every sampler that allocator made.
struct Sphere
{
    std::shared_ptr<AtlasSpace> space;
    ob::ConstrainedSpaceInformationPtr si;
    std::shared_ptr<og::SimpleSetup> setup;
    std::shared_ptr<SeededGaussianSource> source;
    ob::StateSamplerAllocator guided;
    std::shared_ptr<std::vector<std::shared_ptr<foliated::GuidedStateSampler>>> samplers;

    /// Sum of getSampleCount() over every guided sampler made so far.
    std::size_t guidedSamples() const
    {
        std::size_t n = 0;
        for (const auto &s : *samplers) n += s->getSampleCount();
        return n;
    }
};

Sphere makeSphere()
{
    Sphere p;
    auto ambient = std::make_shared<ob::RealVectorStateSpace>(3);
    ambient->setBounds(-2.0, 2.0);
    p.space = std::make_shared<AtlasSpace>(ambient, std::make_shared<SphereConstraint>());
    p.si = std::make_shared<ob::ConstrainedSpaceInformation>(p.space);
    p.setup = std::make_shared<og::SimpleSetup>(p.si);
    p.setup->setStateValidityChecker(isValid);

    ob::ScopedState<> start(p.space);
    ob::ScopedState<> goal(p.space);
    start->as<ob::ConstrainedStateSpace::StateType>()->copy(Eigen::Vector3d(1.0, 0.0, 0.0));
    goal->as<ob::ConstrainedStateSpace::StateType>()->copy(Eigen::Vector3d(-1.0, 0.0, 0.0));
    // Anchor charts persist through AtlasStateSpace::clear(), so every benchmark run starts from them.
    p.space->anchorChart(start.get());
    p.space->anchorChart(goal.get());
    p.setup->setStartAndGoalStates(start, goal);

    // Chart 0: at the window's centre w = (0, -cos 30deg, sin 30deg), tangent plane spanned by x and the
    // meridian direction (0, sin 30deg, cos 30deg); atlas = nullptr: its points are projected by the
    // constraint. The Gaussian centres only roughly follow the way (along the equator, below the window).
    const double c = std::sqrt(1.0 - kWindowZ * kWindowZ);
    foliated::TangentChart window;
    window.origin = Eigen::Vector3d(0.0, -c, kWindowZ);
    window.basis = Eigen::MatrixXd::Zero(3, 2);
    window.basis(0, 0) = 1.0;
    window.basis(1, 1) = kWindowZ;
    window.basis(2, 1) = c;
    const double h = std::sqrt(0.5);
    std::vector<Eigen::Vector3d> centres{{h, -h, 0.0}, {0.0, -1.0, 0.0}, {-h, -h, 0.0}};
    // 30% uniform in the bounds, 20% chart points, 50% around the centres; standard deviation 0.25.
    p.source = std::make_shared<SeededGaussianSource>(kSeed, std::move(centres), 0.25, 0.3, 0.2, -2.0, 2.0);
    p.samplers = std::make_shared<std::vector<std::shared_ptr<foliated::GuidedStateSampler>>>();
    auto source = p.source;
    auto samplers = p.samplers;
    std::vector<foliated::TangentChart> charts{window};
    p.guided = [source, samplers, charts](const ob::StateSpace *space)
    {
        auto s = std::make_shared<foliated::GuidedStateSampler>(space, source, charts);
        samplers->push_back(s);
        return s;
    };
    p.space->setSamplerAllocator(p.guided);
    return p;
}

/// Checks the solution: its ends, and every state of the interpolated path on the sphere and valid.
bool checkSolution(Sphere &p)
{
    if (!p.setup->haveExactSolutionPath())
    {
        std::fprintf(stderr, "atlas_guided: no exact solution\n");
        return false;
    }
    og::PathGeometric path = p.setup->getSolutionPath();
    path.interpolate();
    const auto &start = *path.getState(0)->as<ob::ConstrainedStateSpace::StateType>();
    const auto &goal = *path.getState(path.getStateCount() - 1)->as<ob::ConstrainedStateSpace::StateType>();
    if ((start - Eigen::Vector3d(1.0, 0.0, 0.0)).norm() > 1e-9 ||
        (goal - Eigen::Vector3d(-1.0, 0.0, 0.0)).norm() > 1e-9)
    {
        std::fprintf(stderr, "atlas_guided: the path does not join the start to the goal\n");
        return false;
    }
    for (std::size_t i = 0; i < path.getStateCount(); ++i)
    {
        const auto &x = *path.getState(i)->as<ob::ConstrainedStateSpace::StateType>();
        if (std::abs(x.norm() - 1.0) > kOnSphere)
        {
            std::fprintf(stderr, "atlas_guided: path state %zu (%g, %g, %g) is off the sphere by %g\n", i,
                         x[0], x[1], x[2], std::abs(x.norm() - 1.0));
            return false;
        }
        if (!isValid(path.getState(i)))
        {
            std::fprintf(stderr, "atlas_guided: path state %zu (%g, %g, %g) is in the wall\n", i, x[0], x[1],
                         x[2]);
            return false;
        }
    }
    std::printf("atlas_guided: solved, %zu interpolated states, length %.3f\n", path.getStateCount(),
                path.length());
    return true;
}

/// RRT-Connect with the atlas's own sampler against RRT-Connect with the guided sampler, a few short runs
/// each, logged to \a log in OMPL's benchmark format.
bool benchmark(Sphere &p, const std::string &log)
{
    ompl::tools::Benchmark bench(*p.setup, "atlas_guided_sphere");
    // Names without spaces: ompl_benchmark_statistics keeps only the last word of an experiment's name.
    auto stock = std::make_shared<og::RRTConnect>(p.si);
    stock->setName("RRTConnect_atlas_sampler");
    stock->setRange(kRange);
    auto guided = std::make_shared<og::RRTConnect>(p.si);
    guided->setName("RRTConnect_guided_sampler");
    guided->setRange(kRange);
    bench.addPlanner(stock);
    bench.addPlanner(guided);
    bench.addExperimentParameter("wall_half_width", "REAL", std::to_string(kWall));

    // The sampler belongs to the space, so choose it before each run (after the planner's clear(), before
    // its solve() allocates a sampler); forget the charts the previous run made.
    std::size_t before = 0;
    bench.setPreRunEvent(
        [&](const ob::PlannerPtr &planner)
        {
            p.space->clear();
            p.space->setSamplerAllocator(planner == guided ? p.guided : ob::StateSamplerAllocator());
            before = p.guidedSamples();
        });
    // Shown by ompl_benchmark_statistics as the column guided_samples: 0 for the atlas sampler's runs.
    bench.setPostRunEvent([&](const ob::PlannerPtr &, ompl::tools::Benchmark::RunProperties &run)
                          { run["guided samples INTEGER"] = std::to_string(p.guidedSamples() - before); });

    ompl::tools::Benchmark::Request request(1.0, 1024.0, 5, 0.05, false, false, true);
    bench.benchmark(request);
    if (!bench.saveResultsToFile(log.c_str()))
    {
        std::fprintf(stderr, "atlas_guided: cannot write the benchmark log %s\n", log.c_str());
        return false;
    }
    std::printf("atlas_guided: benchmark log written to %s\n", log.c_str());
    return true;
}
}  // namespace

int main(int argc, char **argv)
{
    if (argc > 2)
    {
        std::fprintf(stderr, "usage: atlas_guided [BENCHMARK_LOG]\n");
        return 2;
    }
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(kSeed);

    Sphere p = makeSphere();
    auto planner = std::make_shared<og::RRTConnect>(p.si);
    planner->setRange(kRange);
    p.setup->setPlanner(planner);
    p.setup->setup();
    const ob::PlannerStatus status = p.setup->solve(5.0);
    std::printf("atlas_guided: %s; %zu guided samples (%zu uniform, %zu chart, %zu Gaussian), %zu charts\n",
                status.asString().c_str(), p.guidedSamples(), p.source->counts()[0], p.source->counts()[1],
                p.source->counts()[2], p.space->getChartCount());
    if (!checkSolution(p))
        return 1;
    if (p.guidedSamples() == 0)
    {
        std::fprintf(stderr, "atlas_guided: the planner never used the guided sampler\n");
        return 1;
    }
    if (argc == 2 && !benchmark(p, argv[1]))
        return 1;
    return 0;
}
