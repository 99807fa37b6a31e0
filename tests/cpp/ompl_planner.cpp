// foliated::FoliatedRepMap as an ompl::base::Planner, used the OMPL way (include/foliated/FoliatedRepMap.h):
//
//   1. SimpleSetup::setPlanner with the plain, Atlas and MTG variants on the two-sphere problem: the path and
//      its segments are checked here (on their spheres, free of the obstacles, meeting at intersections);
//   2. the termination condition is honoured inside a motion task (a motion limit of 30 s, a condition of
//      0.3 s);
//   3. misuse throws ompl::Exception: a constraint of the wrong ambient dimension, a joint space of the wrong
//      dimension or bounds, a missing constraint for a manifold not declared free, no start manifold;
//   4. no growth over many solves: OMPL's list of live state spaces is the same after 40 solves as after one
//      (the per-solve cycle Recorder -> SpaceInformation -> sampler allocator -> Recorder of issue 13);
//      and RSS grows by less than 5 MB over 1,000 FoliatedRepMap solves after 100 to warm up;
//   5. another motion planner (KPIECE1) through setMotionPlannerAllocator, guided through sampleUniformNear
//      (the only sampling call KPIECE1 makes);
//   6. the Atlas variants plan on an AtlasStateSpace in the foliations declared thin (Problem::setThin), and
//      only there;
//   7. ompl::tools::Benchmark::addPlanner with two variants, writing the log named by argv[1] (if any) that
//      ompl_benchmark_statistics reads (tests/cpp_client.rs loads it).
//
// Exits non-zero on a failed check.

#include <foliated/FoliatedRepMap.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/tools/benchmark/Benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "check.h"
#include "spheres.h"

namespace
{
namespace ob = ompl::base;
namespace og = ompl::geometric;
using check::expect;
using namespace spheres;

template <typename F>
bool throws_ompl(F &&f, const std::string &what)
{
    try
    {
        f();
    }
    catch (const ompl::Exception &e)
    {
        std::printf("%s: ompl::Exception: %s\n", what.c_str(), e.what());
        return true;
    }
    catch (const std::exception &e)
    {
        std::printf("%s: other exception: %s\n", what.c_str(), e.what());
        return false;
    }
    return false;
}

void simple_setup_solves(const Spheres &p)
{
    for (const std::string variant : {"repmap", "repmap-atlas", "mtg"})
    {
        auto ss = simple_setup();
        auto planner = make_planner(ss, p, variant);
        ss->setPlanner(planner);
        const ob::PlannerStatus status = ss->solve(20.0);
        std::printf("SimpleSetup, %s: %s, %zu segment(s), %zu path states\n", planner->getName().c_str(),
                    status.asString().c_str(), planner->segments().size(),
                    ss->haveSolutionPath() ? ss->getSolutionPath().getStateCount() : 0);
        expect(status == ob::PlannerStatus::EXACT_SOLUTION, variant + ": no exact solution");
        if (status != ob::PlannerStatus::EXACT_SOLUTION)
            continue;
        std::vector<foliated::Segment> segments;
        for (const auto &s : planner->segments())
        {
            expect(s.constraint != nullptr, variant + ": a segment without its constraint");
            segments.push_back({s.manifold, s.waypoints});
        }
        check_segments(segments, p.intersections, variant);
        const og::PathGeometric &path = ss->getSolutionPath();
        const double *first = path.getState(0)->as<ob::RealVectorStateSpace::StateType>()->values;
        const double *last =
            path.getState(path.getStateCount() - 1)->as<ob::RealVectorStateSpace::StateType>()->values;
        expect(distance({first, first + 3}, kStart) < 1e-9 && distance({last, last + 3}, kGoal) < 1e-9,
               variant + ": the path does not run from the start to the goal");
        std::size_t waypoints = 0;
        for (const auto &s : segments) waypoints += s.waypoints.size();
        expect(path.getStateCount() == waypoints - (segments.size() - 1),
               variant + ": the path is not the segments one after another");
        ob::PlannerData data(ss->getSpaceInformation());
        planner->getPlannerData(data);
        expect(data.numVertices() == p.intersections.size() + 2 && data.numEdges() > 0,
               variant + ": planner data is not the task graph");
        expect(!planner->getPlannerProgressProperties().empty(), variant + ": no progress properties");
        expect(planner->params().hasParam("motion_time") && planner->params().hasParam("max_attempts"),
               variant + ": parameters not declared");
        if (variant != "mtg")
        {
            expect(planner->params().setParam("sample_ratio", "0.5"), variant + ": sample_ratio not set");
            expect(std::abs(planner->getTunable("sample_ratio") - 0.5) < 1e-12, variant + ": sample_ratio");
            expect(
                throws_ompl([&] { planner->params().setParam("sample_ratio", "1.5"); }, "sample_ratio 1.5"),
                variant + ": sample_ratio 1.5 accepted");
        }
    }
}

void termination_condition_is_honoured_inside_a_motion_task(const Spheres &p)
{
    auto ss = simple_setup();
    // The goal sphere walled off beyond x = 0.3, the goal itself excepted: the motion task into it runs until
    // its limit, or the termination condition.
    auto planner = make_planner(
        ss, p, "repmap",
        validity([](const double *q)
                 { return free_of_obstacle(q) && (q[0] < 0.3 || distance({q, q + 3}, kGoal) < 1e-9); }));
    planner->setMotionTime(30.0);
    ss->setPlanner(planner);
    const double limit = 0.3;
    const auto t0 = std::chrono::steady_clock::now();
    const ob::PlannerStatus status = ss->solve(limit);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("termination condition of %.2f s with a 30 s motion limit: %s after %.3f s (%.0f ms late)\n",
                limit, status.asString().c_str(), took, (took - limit) * 1e3);
    expect(status != ob::PlannerStatus::EXACT_SOLUTION, "the walled-off goal was reached");
    // 50 ms is the target; the bound leaves room for a loaded machine.
    expect(took < limit + 0.25,
           "the solve overshot its termination condition by " + std::to_string(took - limit) + " s");
}

// |x_{0,1}| - 1 = 0 on a 2-dimensional ambient space: the wrong dimension for the 3-joint problem.
class Circle2 : public ob::Constraint
{
public:
    Circle2() : ob::Constraint(2, 1) {}
    void function(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::VectorXd> out) const override
    {
        out[0] = x.norm() - 1.0;
    }
};

void misuse_throws(const Spheres &p)
{
    expect(throws_ompl(
               [&]
               {
                   auto ss = simple_setup();
                   auto planner = std::make_shared<foliated::FoliatedRepMap>(
                       ss->getSpaceInformation(), p.problem, &p.gmm,
                       [](const foliated_manifold &) -> ob::ConstraintPtr
                       { return std::make_shared<Circle2>(); },
                       validity(), "repmap");
                   planner->setStartManifold({0, 0});
                   planner->setGoalManifold({1, 0});
                   ss->setPlanner(planner);
                   ss->solve(5.0);
               },
               "ambient dimension 2 on a 3-joint problem"),
           "a constraint of the wrong ambient dimension does not throw ompl::Exception");
    expect(throws_ompl(
               [&]
               {
                   auto space = std::make_shared<ob::RealVectorStateSpace>(2);
                   space->setBounds(-2, 2);
                   auto si = std::make_shared<ob::SpaceInformation>(space);
                   foliated::FoliatedRepMap planner(si, p.problem, &p.gmm, constraints(), validity());
               },
               "a joint space of dimension 2"),
           "a joint space of the wrong dimension does not throw ompl::Exception");
    expect(throws_ompl(
               [&]
               {
                   auto space = std::make_shared<ob::RealVectorStateSpace>(3);
                   space->setBounds(-3, 3);
                   auto si = std::make_shared<ob::SpaceInformation>(space);
                   foliated::FoliatedRepMap planner(si, p.problem, &p.gmm, constraints(), validity());
               },
               "joint bounds of [-3, 3]"),
           "joint bounds other than the problem's do not throw ompl::Exception");
    expect(throws_ompl(
               [&]
               {
                   auto ss = simple_setup();
                   auto planner = std::make_shared<foliated::FoliatedRepMap>(
                       ss->getSpaceInformation(), p.problem, &p.gmm,
                       [](const foliated_manifold &) -> ob::ConstraintPtr { return nullptr; }, validity());
                   planner->setStartManifold({0, 0});
                   planner->setGoalManifold({1, 0});
                   ss->setPlanner(planner);
                   ss->solve(5.0);
               },
               "a nullptr constraint"),
           "a nullptr constraint for a manifold not declared free does not throw ompl::Exception");
    expect(throws_ompl(
               [&]
               {
                   auto ss = simple_setup();
                   auto planner = std::make_shared<foliated::FoliatedRepMap>(
                       ss->getSpaceInformation(), p.problem, &p.gmm, constraints(), validity());
                   ss->setPlanner(planner);
                   ss->solve(5.0);
               },
               "no start manifold"),
           "solve without setStartManifold does not throw ompl::Exception");
    expect(throws_ompl(
               [&]
               {
                   auto ss = simple_setup();
                   auto planner = make_planner(ss, p, "repmap");
                   planner->setGoalManifold({1, 7});
               },
               "manifold <1, 7>"),
           "a manifold outside the problem does not throw ompl::Exception");
}

std::size_t live_state_spaces()
{
    std::ostringstream out;
    ob::StateSpace::List(out);
    std::size_t lines = 0;
    for (char c : out.str()) lines += c == '\n' ? 1 : 0;
    return lines;
}

long rss_kb()
{
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("VmRSS:", 0) == 0)
            return std::stol(line.substr(6));
    return -1;
}

void no_growth_over_many_solves(const Spheres &p)
{
    auto ss = simple_setup();
    auto planner = make_planner(ss, p, "mtg");
    ss->setPlanner(planner);
    ss->solve(10.0);
    const std::size_t spaces = live_state_spaces();
    const long rss = rss_kb();
    const std::size_t tasks = planner->getPlannerProgressProperties().size();
    const int solves = 40;
    int solved = 0;
    for (int i = 0; i < solves; ++i)
    {
        ss->clear();
        solved += ss->solve(10.0) == ob::PlannerStatus::EXACT_SOLUTION ? 1 : 0;
    }
    const std::size_t spaces_after = live_state_spaces();
    std::printf("%d solves (%d solved): live state spaces %zu -> %zu, RSS %ld -> %ld kB\n", solves, solved,
                spaces, spaces_after, rss, rss_kb());
    expect(tasks == 3, "progress properties");
    expect(solved > solves / 2, "most solves solve");
    expect(spaces_after <= spaces, "state spaces outlive their solves: " + std::to_string(spaces) + " -> " +
                                       std::to_string(spaces_after));
}

// AddressSanitizer keeps freed memory in quarantine, so RSS grows under it without a leak.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// 1,000 FoliatedRepMap solves after 100 to warm up (OMPL's and the allocator's caches): RSS grows by less
// than 5 MB (issue 13's leak: 14.5 MB per 1,000 solves), and no state space outlives its solve.
void bounded_memory_over_1000_solves(const Spheres &p)
{
    auto ss = simple_setup();
    auto planner = make_planner(ss, p, "repmap");
    ss->setPlanner(planner);
    const auto solve = [&]
    {
        ss->clear();
        return ss->solve(10.0) == ob::PlannerStatus::EXACT_SOLUTION ? 1 : 0;
    };
    for (int i = 0; i < 100; ++i) solve();
    const std::size_t spaces = live_state_spaces();
    const long rss = rss_kb();
    const auto t0 = std::chrono::steady_clock::now();
    const int solves = 1000;
    int solved = 0;
    for (int i = 0; i < solves; ++i) solved += solve();
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const long growth = rss_kb() - rss;
    const std::size_t spaces_after = live_state_spaces();
    std::printf("%d repmap solves (%d solved) in %.2f s: RSS %ld kB %+ld kB, state spaces %zu -> %zu%s\n",
                solves, solved, took, rss, growth, spaces, spaces_after,
                kSanitized ? " (AddressSanitizer: RSS not bounded)" : "");
    expect(solved > solves * 9 / 10, "most of the 1,000 solves solve");
    expect(spaces_after <= spaces, "state spaces outlive their solves: " + std::to_string(spaces) + " -> " +
                                       std::to_string(spaces_after));
    expect(kSanitized || growth < 5 * 1024,
           "RSS grew by " + std::to_string(growth) + " kB over 1,000 solves (bound: 5,120 kB)");
}

void another_motion_planner(const Spheres &p)
{
    auto ss = simple_setup();
    auto planner = make_planner(ss, p, "repmap");
    planner->setMotionPlannerAllocator([](const ob::SpaceInformationPtr &si)
                                       { return std::make_shared<og::KPIECE1>(si); });
    ss->setPlanner(planner);
    const ob::PlannerStatus status = ss->solve(20.0);
    const auto guided = planner->guidedSamples();
    std::printf("repmap with KPIECE1 motions: %s; guided draws: %zu uniform, %zu near, %zu Gaussian\n",
                status.asString().c_str(), guided.uniform, guided.near, guided.gaussian);
    expect(status == ob::PlannerStatus::EXACT_SOLUTION, "repmap with KPIECE1 motions: no solution");
    // KPIECE1 samples only through sampleUniformNear (issue 13: 0 guided draws while only sampleUniform was).
    expect(guided.near > 0, "KPIECE1 made no guided draw through sampleUniformNear");
    if (status == ob::PlannerStatus::EXACT_SOLUTION)
    {
        std::vector<foliated::Segment> segments;
        for (const auto &s : planner->segments()) segments.push_back({s.manifold, s.waypoints});
        check_segments(segments, p.intersections, "KPIECE1");
    }
}

// A problem built in C++ describes no constraint: the Atlas variants plan on an atlas only in the foliations
// the application declares thin (Problem::setThin), and only those variants do.
void thin_foliations_are_planned_on_an_atlas(const Spheres &plain)
{
    Spheres thin = make_spheres();
    thin.problem.setThin(0);
    thin.problem.setThin(1);
    struct Case
    {
        const Spheres *problem;
        std::string variant;
        bool atlas;
    };
    for (const Case &c : {Case{&thin, "repmap-atlas", true}, Case{&thin, "repmap-atlas-dynamic", true},
                          Case{&thin, "repmap", false}, Case{&plain, "repmap-atlas", false}})
    {
        auto ss = simple_setup();
        auto planner = make_planner(ss, *c.problem, c.variant);
        ss->setPlanner(planner);
        const ob::PlannerStatus status = ss->solve(20.0);
        const std::size_t tasks =
            std::stoul(planner->getPlannerProgressProperties().at("motion tasks INTEGER")());
        const std::string name =
            c.variant + (c.problem == &thin ? " (foliations declared thin)" : " (nothing declared)");
        std::printf("%s: %s, %zu motion task(s), %zu on an atlas\n", name.c_str(), status.asString().c_str(),
                    tasks, planner->atlasMotionTasks());
        expect(status == ob::PlannerStatus::EXACT_SOLUTION, name + ": no exact solution");
        expect(tasks > 0, name + ": no motion task");
        // Every manifold of the problem is constrained, so every task of a thin problem is on an atlas.
        expect(planner->atlasMotionTasks() == (c.atlas ? tasks : 0),
               name + ": " + std::to_string(planner->atlasMotionTasks()) + " of " + std::to_string(tasks) +
                   " motion tasks on an atlas, expected " + (c.atlas ? "all" : "none"));
        if (status == ob::PlannerStatus::EXACT_SOLUTION)
        {
            std::vector<foliated::Segment> segments;
            for (const auto &s : planner->segments()) segments.push_back({s.manifold, s.waypoints});
            check_segments(segments, c.problem->intersections, name);
        }
    }
}

void benchmark(const Spheres &p, const char *log)
{
    auto ss = simple_setup();
    ompl::tools::Benchmark b(*ss, "foliated_two_spheres");
    b.addPlanner(make_planner(ss, p, "repmap"));
    b.addPlanner(make_planner(ss, p, "mtg"));
    // A multi-manifold path must not be shortcut in the joint space (it would leave the manifolds).
    ompl::tools::Benchmark::Request request(10.0, 4096.0, 3, 0.05, false, false, false);
    b.benchmark(request);
    const auto &e = b.getRecordedExperimentData();
    expect(e.planners.size() == 2, "two planners benchmarked");
    for (const auto &planner : e.planners)
    {
        std::size_t solved = 0;
        for (const auto &run : planner.runs)
        {
            const auto it = run.find("solved BOOLEAN");
            solved += it != run.end() && it->second == "1" ? 1 : 0;
        }
        std::printf("benchmark %s: %zu of %zu runs solved\n", planner.name.c_str(), solved,
                    planner.runs.size());
        expect(planner.runs.size() == 3 && solved >= 2, planner.name + ": runs not solved");
    }
    if (log != nullptr)
        expect(b.saveResultsToFile(log), std::string("cannot write ") + log);
}
}  // namespace

int main(int argc, char **argv)
{
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    return check::run(
        [&]
        {
            const Spheres p = make_spheres();
            simple_setup_solves(p);
            termination_condition_is_honoured_inside_a_motion_task(p);
            misuse_throws(p);
            no_growth_over_many_solves(p);
            bounded_memory_over_1000_solves(p);
            another_motion_planner(p);
            thin_foliations_are_planned_on_an_atlas(p);
            benchmark(p, argc > 1 ? argv[1] : nullptr);
        });
}
