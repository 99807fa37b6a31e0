// A C++ OMPL application using the FoliatedRepMap planner through the C ABI (include/foliated.h) and the C++
// layer (include/foliated/foliated.hpp, FoliatedPlanner.h):
//
//   1. every C function rejects NULL handles and wrong sizes with an error status and a message;
//   2. its own foliated problem: a point in R^3 moving from one sphere to another through the circle where
//   they
//      meet, around an obstacle, with its own ompl::base::Constraint and StateValidityChecker, solved by
//      `repmap`, `repmap-atlas-dynamic` and `mtg` on a GMM fitted to its own paths; every solution is checked
//      here;
//   3. a shipped task (Fetch sliding a cup) loaded and solved in the library's own world.
//
// Exits non-zero on the first failed check.

#include <foliated.h>
#include <foliated/FoliatedPlanner.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <foliated/foliated.hpp>
#include <random>
#include <string>
#include <vector>

#include "check.h"
#include "spheres.h"

namespace
{
using check::expect;
using check::rejects;

void null_handles_and_wrong_sizes_are_rejected()
{
    const double lo[3] = {-2, -2, -2}, hi[3] = {2, 2, 2}, q[3] = {0, 0, 0};
    foliated_problem *p = nullptr;
    rejects(foliated_problem_create(lo, hi, 3, nullptr), FOLIATED_ERROR_NULL, "create without out");
    rejects(foliated_problem_create(nullptr, hi, 3, &p), FOLIATED_ERROR_NULL, "create without lower");
    rejects(foliated_problem_create(lo, hi, 0, &p), FOLIATED_ERROR_SIZE, "create with dof 0");
    rejects(foliated_problem_create(hi, lo, 3, &p), FOLIATED_ERROR_INVALID, "create with lower > upper");
    rejects(foliated_problem_load(nullptr, "slide_cup", 0, &p), FOLIATED_ERROR_NULL, "load without robot");
    rejects(foliated_problem_load("no-such-robot", "slide_cup", 0, &p), FOLIATED_ERROR_NOT_FOUND,
            "load unknown");
    rejects(foliated_problem_add_foliation(nullptr, "a", 1, nullptr, 0, nullptr), FOLIATED_ERROR_NULL,
            "add_foliation on NULL");
    const foliated_manifold m{0, 0};
    rejects(foliated_problem_add_intersection(nullptr, m, m, q, 3), FOLIATED_ERROR_NULL,
            "add_intersection NULL");
    rejects(foliated_problem_add_query(nullptr, m, q, m, q, 3, nullptr), FOLIATED_ERROR_NULL,
            "add_query NULL");
    foliated_problem_info pinfo{};
    pinfo.struct_size = sizeof pinfo;
    rejects(foliated_problem_get_info(nullptr, &pinfo), FOLIATED_ERROR_NULL, "get_info on NULL");
    size_t size = 0;
    rejects(foliated_problem_foliation_size(nullptr, 0, &size), FOLIATED_ERROR_NULL, "foliation_size NULL");

    if (foliated_problem_create(lo, hi, 3, &p) != FOLIATED_OK)
    {
        expect(false, "create a problem");
        return;
    }
    const double bad_similarity[3] = {1, 0, 0};
    rejects(foliated_problem_add_foliation(p, "a", 2, bad_similarity, 3, nullptr), FOLIATED_ERROR_SIZE,
            "similarity of the wrong size");
    const double asymmetric[4] = {1, 0.5, 0.2, 1};
    rejects(foliated_problem_add_foliation(p, "a", 2, asymmetric, 4, nullptr), FOLIATED_ERROR_INVALID,
            "asymmetric similarity");
    expect(foliated_problem_add_foliation(p, "a", 1, nullptr, 0, nullptr) == FOLIATED_OK, "add foliation a");
    expect(foliated_problem_add_foliation(p, "b", 1, nullptr, 0, nullptr) == FOLIATED_OK, "add foliation b");
    rejects(foliated_problem_add_intersection(p, m, foliated_manifold{1, 0}, q, 2), FOLIATED_ERROR_SIZE,
            "intersection of the wrong dof");
    rejects(foliated_problem_add_intersection(p, m, foliated_manifold{1, 5}, q, 3), FOLIATED_ERROR_INVALID,
            "intersection in a co-parameter out of range");
    rejects(foliated_problem_add_intersection(p, m, m, q, 3), FOLIATED_ERROR_INVALID,
            "intersection within one foliation");
    pinfo.struct_size = sizeof pinfo - 1;
    rejects(foliated_problem_get_info(p, &pinfo), FOLIATED_ERROR_SIZE, "info with a wrong struct_size");
    rejects(foliated_problem_foliation_size(p, 7, &size), FOLIATED_ERROR_INVALID, "foliation out of range");

    foliated_planner *planner = nullptr;
    rejects(foliated_planner_create("no-such-planner", p, nullptr, &planner), FOLIATED_ERROR_NOT_FOUND,
            "unknown planner");
    rejects(foliated_planner_create("repmap", p, nullptr, &planner), FOLIATED_ERROR_INVALID,
            "repmap without a GMM");
    rejects(foliated_planner_create("mtg", nullptr, nullptr, &planner), FOLIATED_ERROR_NULL,
            "planner on NULL");
    expect(foliated_planner_create("mtg", p, nullptr, &planner) == FOLIATED_OK, "create mtg");
    foliated_solution *s = nullptr;
    rejects(foliated_planner_solve_with(planner, 0, nullptr, nullptr, nullptr, &s), FOLIATED_ERROR_NULL,
            "solve_with without a callback");
    rejects(foliated_planner_solve(planner, 0, nullptr, &s), FOLIATED_ERROR_INVALID,
            "solve a query that is not");
    foliated_options o{};
    expect(foliated_options_default(&o) == FOLIATED_OK, "default options");
    o.struct_size = 3;
    rejects(foliated_planner_solve(planner, 0, &o, &s), FOLIATED_ERROR_SIZE,
            "options with a wrong struct_size");
    rejects(foliated_planner_solve(nullptr, 0, nullptr, &s), FOLIATED_ERROR_NULL, "solve on NULL");

    foliated_gmm *g = nullptr;
    rejects(foliated_gmm_load("no-such-gmm.json", &g), FOLIATED_ERROR_NOT_FOUND, "unknown GMM");
    const size_t lengths[1] = {4};
    rejects(foliated_gmm_fit(q, 1, 3, lengths, 1, 2, 0, &g), FOLIATED_ERROR_SIZE,
            "path lengths that do not add up");
    size_t k = 0, dof = 0;
    rejects(foliated_gmm_size(nullptr, &k, &dof), FOLIATED_ERROR_NULL, "gmm_size on NULL");

    foliated_motion_task_info tinfo{};
    tinfo.struct_size = sizeof tinfo;
    double buf[3];
    rejects(foliated_motion_task_get_info(nullptr, &tinfo), FOLIATED_ERROR_NULL, "task info on NULL");
    rejects(foliated_motion_task_start(nullptr, buf, 3), FOLIATED_ERROR_NULL, "task start on NULL");
    rejects(foliated_motion_task_goal(nullptr, buf, 3), FOLIATED_ERROR_NULL, "task goal on NULL");
    double w = 0;
    rejects(foliated_motion_task_chart(nullptr, 0, buf, 3, &w), FOLIATED_ERROR_NULL, "task chart on NULL");
    rejects(foliated_motion_result_set_path(nullptr, buf, 1, 3), FOLIATED_ERROR_NULL, "set_path on NULL");
    rejects(foliated_motion_result_add_sample(nullptr, buf, 3, 0, 0), FOLIATED_ERROR_NULL,
            "add_sample on NULL");
    rejects(foliated_motion_result_set_failure(nullptr, "x"), FOLIATED_ERROR_NULL, "set_failure on NULL");
    foliated_sampler *sampler = nullptr;
    rejects(foliated_sampler_create(nullptr, &sampler), FOLIATED_ERROR_NULL, "sampler on NULL");
    const uint8_t usable[1] = {1};
    rejects(foliated_sampler_set_charts(nullptr, usable, 1, 0.4), FOLIATED_ERROR_NULL, "set_charts on NULL");
    int64_t chart = 0;
    rejects(foliated_sampler_draw(nullptr, buf, 3, nullptr, 0, &chart), FOLIATED_ERROR_NULL, "draw on NULL");
    foliated_solution_info sinfo{};
    sinfo.struct_size = sizeof sinfo;
    rejects(foliated_solution_get_info(nullptr, &sinfo), FOLIATED_ERROR_NULL, "solution info on NULL");
    foliated_manifold sm{};
    rejects(foliated_solution_segment(nullptr, 0, &sm, &size), FOLIATED_ERROR_NULL, "segment on NULL");
    rejects(foliated_solution_waypoints(nullptr, 0, buf, 3), FOLIATED_ERROR_NULL, "waypoints on NULL");
    expect(std::strlen(foliated_solution_failure(nullptr)) == 0, "failure of NULL is empty");

    foliated_planner_free(planner);
    foliated_problem_free(p);
    foliated_problem_free(nullptr);
    foliated_gmm_free(nullptr);
    foliated_planner_free(nullptr);
    foliated_solution_free(nullptr);
    foliated_sampler_free(nullptr);
}

// ---- The application's own problem: two spheres meeting in a circle (tests/cpp/spheres.h)

void own_problem_is_solved()
{
    spheres::Spheres sp = spheres::make_spheres();
    const auto info = sp.problem.info();
    expect(info.dof == 3 && info.foliations == 2 && info.manifolds == 3 && info.queries == 1 &&
               info.has_world == 0,
           "problem info");
    for (const std::string name : {"repmap", "repmap-atlas-dynamic", "mtg"})
    {
        foliated::FoliatedPlanner planner(sp.problem, name, name == "mtg" ? nullptr : &sp.gmm,
                                          spheres::constraints(), spheres::validity(), spheres::kLower,
                                          spheres::kUpper);
        planner.setRange(0.3);
        foliated_options options = foliated::defaultOptions();
        options.seed = 3;
        options.max_attempts = 20;
        const foliated::Solution s = planner.solve(0, options);
        const auto si = s.info();
        std::printf(
            "own problem, %s: success %d, %zu segment(s), %zu attempt(s), %zu motion task(s), %zu samples, "
            "%.3f s\n",
            name.c_str(), si.success, si.segments, si.attempts, si.motion_tasks, si.samples,
            si.planning_time_s);
        expect(si.success == 1, name + ": no solution: " + s.failure());
        expect(si.samples > 0, name + ": no samples were reported");
        expect(planner.motionTasks() == si.motion_tasks, name + ": motion tasks counted differently");
        if (si.success)
            spheres::check_segments(s.segments(), sp.intersections, name);
    }
}

void shipped_task_is_solved()
{
    const foliated::Problem problem = foliated::Problem::load("fetch", "slide_cup", 0);
    expect(problem.info().has_world == 1, "a loaded problem has its world");
    const foliated::Gmm gmm = foliated::Gmm::load("fetch-k91");
    foliated::Planner planner("repmap", problem, &gmm);
    const foliated::Solution s = planner.solve(0);
    const auto i = s.info();
    std::printf("fetch slide_cup, repmap: success %d, %zu segment(s), %.3f s\n", i.success, i.segments,
                i.planning_time_s);
    expect(i.success == 1, "slide_cup: " + s.failure());
    expect(i.dof == 7 && i.segments >= 3, "slide_cup: segments and dof");
    try
    {
        foliated::Planner mtg("mtg", problem);
        auto r = mtg.solveWith(99, nullptr, nullptr);
        expect(false, "solveWith on a query out of range did not throw");
    }
    catch (const foliated::Error &e)
    {
        expect(e.status() == FOLIATED_ERROR_NULL || e.status() == FOLIATED_ERROR_INVALID, "Error status");
    }
}
}  // namespace

int main()
{
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    expect(foliated_abi_version() == FOLIATED_ABI_VERSION, "ABI version");
    std::printf("foliated %s, ABI %u\n", foliated_version(), foliated_abi_version());
    null_handles_and_wrong_sizes_are_rejected();
    return check::run(
        []
        {
            own_problem_is_solved();
            shipped_task_is_solved();
        });
}
