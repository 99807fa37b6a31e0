/* two_spheres.h: the foliated problem of the examples (BSD-3-Clause, part of the `foliated` project).

   A point in R^3 moves from the left sphere to the right one through the circle where they meet, around two
   obstacles on the left sphere. Foliation 0 ("left"): the sphere |x - (-0.5, 0, 0)| = 1, one co-parameter.
   Foliation 1 ("right"): spheres of radius 1 and 0.8 around (0.5, 0, 0), two co-parameters, similarity 0.5.
   The intersections are the obstacle-free points of 8 on each circle where the left sphere meets a right
   one. The start (-1.5, 0, 0) lies on the left sphere, the goal (1.5, 0, 0) on the right sphere of radius 1.
   The roadmap is a GMM of 12 components fitted to 40 straight paths between random points of the bounds.

   Everything an application gives foliated::FoliatedRepMap is here: an ompl::base::Constraint per manifold
   (constraints()), a validity checker per manifold (validity()), the foliated::Problem and the Gmm
   (make_spheres()), the SimpleSetup of the joint space (simple_setup()), the planner (make_planner()) and a
   check of a solution's segments (segment_faults()). The examples of this folder and the C++ clients of
   tests/cpp/ share it. */

#ifndef FOLIATED_EXAMPLES_TWO_SPHERES_H_
#define FOLIATED_EXAMPLES_TWO_SPHERES_H_

#include <foliated/FoliatedRepMap.h>
#include <foliated/ManifoldMotion.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>

#include <Eigen/Core>
#include <cmath>
#include <foliated/foliated.hpp>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace spheres
{
struct Sphere
{
    Eigen::Vector3d centre;
    double radius;
};

// |x - c| - r = 0.
class SphereConstraint : public ompl::base::Constraint
{
public:
    explicit SphereConstraint(const Sphere &s) : ompl::base::Constraint(3, 1), s_(s) {}

    void function(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::VectorXd> out) const override
    {
        out[0] = (x - s_.centre).norm() - s_.radius;
    }

    void jacobian(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::MatrixXd> out) const override
    {
        out = (x - s_.centre).transpose().normalized();
    }

private:
    Sphere s_;
};

inline const Sphere kLeft{Eigen::Vector3d(-0.5, 0, 0), 1.0};
inline const Sphere kRight[2] = {{Eigen::Vector3d(0.5, 0, 0), 1.0}, {Eigen::Vector3d(0.5, 0, 0), 0.8}};
inline const Eigen::Vector3d kObstacles[2] = {Eigen::Vector3d(-1.0, 0.0, 0.1),
                                              Eigen::Vector3d(-0.5, 0.0, 1.0)};
inline const double kObstacleRadius = 0.4;
inline const std::vector<double> kLower{-2, -2, -2}, kUpper{2, 2, 2};
inline const std::vector<double> kStart{-1.5, 0, 0}, kGoal{1.5, 0, 0};

inline const Sphere &sphere_of(const foliated_manifold &m)
{
    return m.foliation == 0 ? kLeft : kRight[m.co_parameter];
}

inline bool free_of_obstacle(const double *q)
{
    for (const auto &o : kObstacles)
        if ((Eigen::Map<const Eigen::Vector3d>(q) - o).norm() <= kObstacleRadius)
            return false;
    return true;
}

// Where left(1) meets right(r): x = (1 - r^2) / 2, on a circle of radius sqrt(1 - (x + 0.5)^2).
inline std::vector<std::vector<double>> circle(double r, int count)
{
    const double x = (1.0 - r * r) / 2.0;
    const double rho = std::sqrt(1.0 - (x + 0.5) * (x + 0.5));
    std::vector<std::vector<double>> out;
    for (int i = 0; i < count; ++i)
    {
        const double t = 2.0 * M_PI * (i + 0.5) / count;
        out.push_back({x, rho * std::cos(t), rho * std::sin(t)});
    }
    return out;
}

inline double distance(const std::vector<double> &a, const std::vector<double> &b)
{
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
    return std::sqrt(s);
}

struct Spheres
{
    foliated::Problem problem;
    foliated::Gmm gmm;
    std::vector<std::vector<double>> intersections;
};

inline foliated::Gmm fit_roadmap()
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    std::vector<std::vector<std::vector<double>>> paths;
    for (int p = 0; p < 40; ++p)
    {
        std::vector<double> a{u(rng), u(rng), u(rng)}, b{u(rng), u(rng), u(rng)};
        std::vector<std::vector<double>> path;
        for (int i = 0; i < 25; ++i)
        {
            const double t = i / 24.0;
            path.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])});
        }
        paths.push_back(path);
    }
    return foliated::Gmm::fit(paths, 12, 0);
}

inline Spheres make_spheres()
{
    Spheres s{foliated::Problem(kLower, kUpper), fit_roadmap(), {}};
    s.problem.addFoliation("left", 1);
    s.problem.addFoliation("right", 2, {1.0, 0.5, 0.5, 1.0});
    for (size_t r = 0; r < 2; ++r)
        for (const auto &q : circle(kRight[r].radius, 8))
            if (free_of_obstacle(q.data()))
            {
                s.problem.addIntersection({0, 0}, {1, r}, q);
                s.intersections.push_back(q);
            }
    s.problem.addQuery({0, 0}, kStart, {1, 0}, kGoal);
    return s;
}

inline foliated::ManifoldMotion::ConstraintFactory constraints()
{
    return [](const foliated_manifold &m) -> ompl::base::ConstraintPtr
    { return std::make_shared<SphereConstraint>(sphere_of(m)); };
}

inline foliated::ManifoldMotion::ValidityFactory validity(
    std::function<bool(const double *)> valid = free_of_obstacle)
{
    return [valid](const ompl::base::SpaceInformationPtr &si, const foliated_manifold &)
    { return std::make_shared<foliated::ConfigurationValidityChecker>(si, valid); };
}

// The joint space R^3 within the bounds, its validity checker (the obstacles) and the query from kStart to
// kGoal.
inline ompl::geometric::SimpleSetupPtr simple_setup()
{
    namespace ob = ompl::base;
    auto space = std::make_shared<ob::RealVectorStateSpace>(3);
    space->setBounds(kLower[0], kUpper[0]);
    auto ss = std::make_shared<ompl::geometric::SimpleSetup>(space);
    ss->setStateValidityChecker(
        [](const ob::State *s)
        { return free_of_obstacle(s->as<ob::RealVectorStateSpace::StateType>()->values); });
    ob::ScopedState<> a(space), b(space);
    for (int j = 0; j < 3; ++j)
    {
        a[j] = kStart[j];
        b[j] = kGoal[j];
    }
    ss->setStartAndGoalStates(a, b);
    return ss;
}

// Task planner `variant` (repmap, repmap-dynamic, repmap-atlas, repmap-atlas-dynamic, mtg, alef) on the
// problem of `p` in the joint space of `ss`, from the left sphere to the right one of radius 1; RRT-Connect's
// range 0.3, at most 20 motion tasks a query, seed 3.
inline foliated::FoliatedRepMapPtr make_planner(const ompl::geometric::SimpleSetupPtr &ss, const Spheres &p,
                                                const std::string &variant,
                                                foliated::ManifoldMotion::ValidityFactory valid = validity())
{
    auto planner = std::make_shared<foliated::FoliatedRepMap>(
        ss->getSpaceInformation(), p.problem, variant.rfind("repmap", 0) == 0 ? &p.gmm : nullptr,
        constraints(), std::move(valid), variant);
    planner->setStartManifold({0, 0});
    planner->setGoalManifold({1, 0});
    planner->setRange(0.3);
    planner->setMaxAttempts(20);
    planner->setSeed(3);
    return planner;
}

// What is wrong with a solution, one sentence a fault (empty: none): every segment on its sphere (within
// 1e-3) and free of the obstacles, from the start on the left to the goal on the right, waypoints at most 0.3
// apart, consecutive segments meeting at an intersection.
inline std::vector<std::string> segment_faults(const std::vector<foliated::Segment> &segments,
                                               const std::vector<std::vector<double>> &intersections)
{
    std::vector<std::string> faults;
    const auto expect = [&faults](bool ok, const std::string &what)
    {
        if (!ok)
            faults.push_back(what);
    };
    expect(!segments.empty(), "no segments");
    if (segments.empty())
        return faults;
    expect(segments.front().manifold == (foliated_manifold{0, 0}), "does not start on the left");
    expect(segments.back().manifold == (foliated_manifold{1, 0}), "does not end on the right");
    expect(distance(segments.front().waypoints.front(), kStart) < 1e-9, "does not begin at the start");
    expect(distance(segments.back().waypoints.back(), kGoal) < 1e-9, "does not end at the goal");
    for (size_t i = 0; i < segments.size(); ++i)
    {
        const Sphere &sp = sphere_of(segments[i].manifold);
        for (const auto &q : segments[i].waypoints)
        {
            const double off =
                std::abs((Eigen::Map<const Eigen::Vector3d>(q.data()) - sp.centre).norm() - sp.radius);
            expect(off < 1e-3, "a waypoint is off its sphere by " + std::to_string(off));
            expect(free_of_obstacle(q.data()), "a waypoint is inside an obstacle");
        }
        for (size_t k = 1; k < segments[i].waypoints.size(); ++k)
            expect(distance(segments[i].waypoints[k - 1], segments[i].waypoints[k]) < 0.3,
                   "waypoints too far apart");
        if (i + 1 < segments.size())
        {
            const auto &a = segments[i].waypoints.back();
            expect(distance(a, segments[i + 1].waypoints.front()) < 1e-9, "segments do not meet");
            bool at_intersection = false;
            for (const auto &x : intersections) at_intersection = at_intersection || distance(a, x) < 1e-9;
            expect(at_intersection, "segments meet outside an intersection");
        }
    }
    return faults;
}
}  // namespace spheres

#endif
