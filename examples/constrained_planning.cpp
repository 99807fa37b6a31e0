/* constrained_planning: a foliated problem planned with foliated::FoliatedRepMap through OMPL's SimpleSetup,
   in the style of OMPL's demos/constraint/ (BSD-3-Clause, part of the `foliated` project).

   The problem (two_spheres.h): a point in R^3 moves from a sphere to another through the circles where they
   meet, around two obstacles. Unlike OMPL's constrained demos, no single constraint holds along the whole
   path: each segment lies in one manifold of a foliation, and consecutive segments meet at an intersection.
   The task planner (--planner) chooses the manifolds; every motion task inside one is planned by OMPL on a
   constrained state space (--space).

   Usage: example_constrained_planning [options]
     -p, --planner NAME    repmap (default), repmap-dynamic, repmap-atlas, repmap-atlas-dynamic, mtg, alef
     -s, --space NAME      variant (default: the task planner's choice per motion task), projected (PJ) or
                           atlas (AT) for every motion task. The repmap-atlas* variants choose an atlas for
                           a manifold whose constraint the problem describes as thin (the shipped tasks); a
                           problem built in C++, as this one, describes none, so --space atlas is the way to
                           plan its motion tasks on an AtlasStateSpace
     -t, --time SECONDS    the planning time (default 10)
     -m, --motion-time S   the time limit of one motion task (default 1)
         --seed N          the planner's seed (default 3)
     -o, --output FILE     write the solution path there, one state a line (PathGeometric::printAsMatrix)
     -v, --verbose         OMPL's informational messages
     -h, --help

   Prints the solution's segments and checks them: every waypoint on its sphere and free of the obstacles,
   from the start to the goal, consecutive segments meeting at an intersection. Exits 0 when solved and
   correct, 1 when not, 2 on bad options.

   The path is not simplified: SimpleSetup::simplifySolution() shortcuts in the joint space, and a shortcut
   between states of two different manifolds (or across an intersection) leaves both manifolds. */

#include <foliated/FoliatedRepMap.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/util/Console.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "two_spheres.h"

namespace
{
namespace ob = ompl::base;
namespace og = ompl::geometric;

struct Options
{
    std::string planner{"repmap"};
    foliated::ManifoldMotion::Space space{foliated::ManifoldMotion::Space::Variant};
    double time{10.0};
    double motionTime{1.0};
    unsigned int seed{3};
    std::string output;
    bool verbose{false};
};

const char *const kUsage =
    "usage: example_constrained_planning [-p|--planner repmap|repmap-dynamic|repmap-atlas|"
    "repmap-atlas-dynamic|mtg|alef]\n"
    "       [-s|--space variant|projected|PJ|atlas|AT] [-t|--time SECONDS] [-m|--motion-time SECONDS]\n"
    "       [--seed N] [-o|--output FILE] [-v|--verbose] [-h|--help]\n";

// False (with a message) on a bad option.
bool parse(int argc, char **argv, Options &o)
{
    for (int i = 1; i < argc; ++i)
    {
        const std::string a = argv[i];
        const auto value = [&](std::string &out)
        {
            if (i + 1 >= argc)
            {
                std::fprintf(stderr, "%s needs a value\n", a.c_str());
                return false;
            }
            out = argv[++i];
            return true;
        };
        const auto number = [&](double &out)
        {
            std::string v;
            if (!value(v))
                return false;
            char *end = nullptr;
            out = std::strtod(v.c_str(), &end);
            if (end == v.c_str() || *end != '\0' || !(out > 0.0))
            {
                std::fprintf(stderr, "%s: `%s` is not a positive number\n", a.c_str(), v.c_str());
                return false;
            }
            return true;
        };
        std::string v;
        double x = 0.0;
        if (a == "-h" || a == "--help")
        {
            std::printf("%s", kUsage);
            std::exit(0);
        }
        else if (a == "-v" || a == "--verbose")
            o.verbose = true;
        else if (a == "-p" || a == "--planner")
        {
            if (!value(o.planner))
                return false;
        }
        else if (a == "-s" || a == "--space")
        {
            if (!value(v))
                return false;
            if (v == "variant")
                o.space = foliated::ManifoldMotion::Space::Variant;
            else if (v == "projected" || v == "PJ")
                o.space = foliated::ManifoldMotion::Space::Projected;
            else if (v == "atlas" || v == "AT")
                o.space = foliated::ManifoldMotion::Space::Atlas;
            else
            {
                std::fprintf(stderr, "--space: `%s` is not variant, projected (PJ) or atlas (AT)\n",
                             v.c_str());
                return false;
            }
        }
        else if (a == "-t" || a == "--time")
        {
            if (!number(o.time))
                return false;
        }
        else if (a == "-m" || a == "--motion-time")
        {
            if (!number(o.motionTime))
                return false;
        }
        else if (a == "--seed")
        {
            if (!number(x))
                return false;
            o.seed = static_cast<unsigned int>(x);
        }
        else if (a == "-o" || a == "--output")
        {
            if (!value(o.output))
                return false;
        }
        else
        {
            std::fprintf(stderr, "unknown option `%s`\n", a.c_str());
            return false;
        }
    }
    return true;
}

const char *spaceName(foliated::ManifoldMotion::Space s, const std::string &planner)
{
    switch (s)
    {
        case foliated::ManifoldMotion::Space::Projected:
            return "ProjectedStateSpace";
        case foliated::ManifoldMotion::Space::Atlas:
            return "AtlasStateSpace";
        case foliated::ManifoldMotion::Space::Variant:
            break;
    }
    return planner.rfind("repmap-atlas", 0) == 0 ? "Atlas or Projected state space (the variant's choice)"
                                                 : "ProjectedStateSpace (the variant's choice)";
}
}  // namespace

int main(int argc, char **argv)
{
    Options o;
    if (!parse(argc, argv, o))
    {
        std::fprintf(stderr, "%s", kUsage);
        return 2;
    }
    ompl::msg::setLogLevel(o.verbose ? ompl::msg::LOG_INFO : ompl::msg::LOG_WARN);
    try
    {
        const spheres::Spheres p = spheres::make_spheres();
        og::SimpleSetupPtr ss = spheres::simple_setup();
        foliated::FoliatedRepMapPtr planner = spheres::make_planner(ss, p, o.planner);
        planner->setMotionSpace(o.space);
        planner->setMotionTime(o.motionTime);
        planner->setSeed(o.seed);
        ss->setPlanner(planner);
        ss->setup();
        std::printf("%s on the two-sphere problem, motion tasks in a %s, %.2f s\n",
                    planner->getName().c_str(), spaceName(o.space, o.planner), o.time);

        const ob::PlannerStatus status = ss->solve(o.time);
        std::printf("%s after %.3f s\n", status.asString().c_str(), ss->getLastPlanComputationTime());
        if (status != ob::PlannerStatus::EXACT_SOLUTION)
            return 1;
        // No ss->simplifySolution(): its shortcuts would leave the manifolds (see the top of this file).
        const og::PathGeometric &path = ss->getSolutionPath();
        std::vector<foliated::Segment> segments;
        for (const foliated::RepMapSegment &s : planner->segments())
        {
            const char *foliation = s.manifold.foliation == 0 ? "left" : "right";
            std::printf("  segment in <%zu, %zu> (%s sphere, radius %.1f): %zu waypoints\n",
                        s.manifold.foliation, s.manifold.co_parameter, foliation,
                        spheres::sphere_of(s.manifold).radius, s.waypoints.size());
            segments.push_back({s.manifold, s.waypoints});
        }
        std::printf("path: %zu states, length %.3f\n", path.getStateCount(), path.length());
        if (!o.output.empty())
        {
            std::ofstream out(o.output);
            path.printAsMatrix(out);
            if (!out)
            {
                std::fprintf(stderr, "cannot write %s\n", o.output.c_str());
                return 1;
            }
            std::printf("path written to %s\n", o.output.c_str());
        }
        const std::vector<std::string> faults = spheres::segment_faults(segments, p.intersections);
        for (const std::string &f : faults) std::fprintf(stderr, "check failed: %s\n", f.c_str());
        if (!faults.empty())
            return 1;
        std::printf("check: every waypoint on its sphere and free, segments meeting at intersections\n");
        return 0;
    }
    catch (const std::exception &e)
    {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
}
