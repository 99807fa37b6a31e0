/* planner_benchmark: FoliatedRepMap's variants against MTG and ALEF on one foliated problem with
   ompl::tools::Benchmark (BSD-3-Clause, part of the `foliated` project).

   The six task planners of foliated::FoliatedRepMap (repmap, repmap-dynamic, repmap-atlas,
   repmap-atlas-dynamic, mtg, alef) on the two-sphere problem of two_spheres.h, a few runs each. Besides
   OMPL's own run properties, each run records whether its segments pass the problem's check ("correct
   segments") and how many guided draws its motion tasks made ("guided samples").

   Usage: example_planner_benchmark [-r|--runs N] [-t|--time SECONDS] [-o|--output LOG]
     N runs of each planner (default 3), at most SECONDS each (default 5), the log written to LOG (default
     foliated_benchmark.log). Load it into OMPL's database with
       ompl_benchmark_statistics LOG -d results.db
     and plot it with Planner Arena (plannerarena.org) or ompl_benchmark_statistics -p.

   Exits 0 when every planner solved at least all runs but one and every solved run's segments passed the
   check.

   simplify is off in the request: Benchmark would shortcut the solution in the joint space, and a shortcut
   between states of two manifolds leaves both (a multi-manifold path is only valid segment by segment). */

#include <foliated/FoliatedRepMap.h>
#include <ompl/tools/benchmark/Benchmark.h>
#include <ompl/util/Console.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "two_spheres.h"

namespace
{
namespace ob = ompl::base;

// Whether the last solve of `planner` gave segments that pass the problem's check.
bool correctSegments(const foliated::FoliatedRepMap &planner, const spheres::Spheres &p)
{
    std::vector<foliated::Segment> segments;
    for (const auto &s : planner.segments()) segments.push_back({s.manifold, s.waypoints});
    return !segments.empty() && spheres::segment_faults(segments, p.intersections).empty();
}
}  // namespace

int main(int argc, char **argv)
{
    unsigned int runs = 3;
    double time = 5.0;
    std::string log = "foliated_benchmark.log";
    for (int i = 1; i < argc; ++i)
    {
        const std::string a = argv[i];
        const bool valued = i + 1 < argc;
        if ((a == "-r" || a == "--runs") && valued)
            runs = static_cast<unsigned int>(std::strtoul(argv[++i], nullptr, 10));
        else if ((a == "-t" || a == "--time") && valued)
            time = std::strtod(argv[++i], nullptr);
        else if ((a == "-o" || a == "--output") && valued)
            log = argv[++i];
        else
        {
            std::fprintf(stderr, "usage: example_planner_benchmark [-r|--runs N] [-t|--time SECONDS] "
                                 "[-o|--output LOG]\n");
            return 2;
        }
    }
    if (runs == 0 || !(time > 0.0))
    {
        std::fprintf(stderr, "--runs must be at least 1 and --time positive\n");
        return 2;
    }
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    try
    {
        const spheres::Spheres p = spheres::make_spheres();
        auto ss = spheres::simple_setup();
        // One word: ompl_benchmark_statistics keeps only the last word of an experiment's name.
        ompl::tools::Benchmark bench(*ss, "foliated_two_spheres_planners");
        bench.addExperimentParameter("intersections", "INTEGER", std::to_string(p.intersections.size()));
        std::map<const ob::Planner *, foliated::FoliatedRepMapPtr> planners;
        for (const char *variant :
             {"repmap", "repmap-dynamic", "repmap-atlas", "repmap-atlas-dynamic", "mtg", "alef"})
        {
            foliated::FoliatedRepMapPtr planner = spheres::make_planner(ss, p, variant);
            planners[planner.get()] = planner;
            bench.addPlanner(planner);
        }
        std::size_t before = 0;
        bench.setPreRunEvent(
            [&](const ob::PlannerPtr &planner)
            {
                const auto g = planners.at(planner.get())->guidedSamples();
                before = g.uniform + g.near + g.gaussian;
            });
        bench.setPostRunEvent(
            [&](const ob::PlannerPtr &planner, ompl::tools::Benchmark::RunProperties &run)
            {
                const foliated::FoliatedRepMap &fp = *planners.at(planner.get());
                const auto g = fp.guidedSamples();
                run["correct segments BOOLEAN"] = correctSegments(fp, p) ? "1" : "0";
                run["guided samples INTEGER"] = std::to_string(g.uniform + g.near + g.gaussian - before);
            });

        // time limit, memory limit (MB), runs, progress update period (s), displayProgress,
        // saveConsoleOutput, simplify: off (see the top of this file).
        const ompl::tools::Benchmark::Request request(time, 4096.0, runs, 0.05, false, false, false);
        bench.benchmark(request);
        if (!bench.saveResultsToFile(log.c_str()))
        {
            std::fprintf(stderr, "cannot write the benchmark log %s\n", log.c_str());
            return 1;
        }

        bool ok = true;
        std::printf("%-38s %6s %8s %10s\n", "planner", "solved", "correct", "mean time");
        for (const auto &planner : bench.getRecordedExperimentData().planners)
        {
            std::size_t solved = 0, correct = 0;
            double total = 0.0;
            for (const auto &run : planner.runs)
            {
                const bool s = run.at("solved BOOLEAN") == "1";
                solved += s ? 1 : 0;
                correct += s && run.at("correct segments BOOLEAN") == "1" ? 1 : 0;
                total += std::strtod(run.at("time REAL").c_str(), nullptr);
            }
            std::printf("%-38s %3zu/%-2zu %8zu %9.3fs\n", planner.name.c_str(), solved, planner.runs.size(),
                        correct, total / static_cast<double>(planner.runs.size()));
            ok = ok && solved + 1 >= runs && correct == solved;
        }
        std::printf("benchmark log written to %s (ompl_benchmark_statistics %s -d results.db)\n", log.c_str(),
                    log.c_str());
        return ok ? 0 : 1;
    }
    catch (const std::exception &e)
    {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
}
