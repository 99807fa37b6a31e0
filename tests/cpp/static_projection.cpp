// A constrained projection in libompl (ompl::base::Constraint::project, which runs Eigen's JacobiSVD) from an
// application that also links the foliated library. Built by tests/cpp_client.rs with FOLIATED_USE_STATIC=ON:
// libfoliated.a carries its own instantiations of Eigen templates (the pose constraint of the shim); if the
// executable exported them, they would replace libompl's (compiled with other flags) and the first projection
// would abort inside Eigen (issue 13). Also built and run against the shared library by the other tests.
//
// Exits non-zero on a failed check.

#include <foliated.h>
#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/util/RandomNumbers.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "check.h"

namespace
{
// |x| - 1 = 0 in R^3.
class UnitSphere : public ompl::base::Constraint
{
public:
    UnitSphere() : ompl::base::Constraint(3, 1) {}

    void function(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::VectorXd> out) const override
    {
        out[0] = x.norm() - 1.0;
    }

    void jacobian(const Eigen::Ref<const Eigen::VectorXd> &x, Eigen::Ref<Eigen::MatrixXd> out) const override
    {
        out = x.transpose().normalized();
    }
};
}  // namespace

int main()
{
    using check::expect;
    // The library is linked and used: its objects are in the executable.
    std::printf("foliated %s\n", foliated_version());
    const double lo[3] = {-2, -2, -2}, hi[3] = {2, 2, 2};
    foliated_problem *p = nullptr;
    expect(foliated_problem_create(lo, hi, 3, &p) == FOLIATED_OK, "create a problem");
    foliated_problem_free(p);

    auto ambient = std::make_shared<ompl::base::RealVectorStateSpace>(3);
    ompl::base::RealVectorBounds bounds(3);
    bounds.setLow(-2);
    bounds.setHigh(2);
    ambient->setBounds(bounds);
    auto constraint = std::make_shared<UnitSphere>();
    auto space = std::make_shared<ompl::base::ProjectedStateSpace>(ambient, constraint);
    auto si = std::make_shared<ompl::base::ConstrainedSpaceInformation>(space);
    si->setup();
    ompl::RNG rng(11);
    int converged = 0;
    const int count = 200;
    for (int i = 0; i < count; ++i)
    {
        Eigen::VectorXd x(3);
        for (int j = 0; j < 3; ++j) x[j] = rng.uniformReal(-2, 2);
        if (x.norm() < 1e-3)
            continue;
        if (constraint->project(x) && std::abs(x.norm() - 1.0) < 1e-4)
            ++converged;
    }
    std::printf("%d of %d projections converged onto the sphere\n", converged, count);
    expect(converged > count * 9 / 10, "projections onto the unit sphere converge");
    // Sampling through the constrained space projects as well.
    auto sampler = space->allocStateSampler();
    ompl::base::State *s = space->allocState();
    int on = 0;
    for (int i = 0; i < 50; ++i)
    {
        sampler->sampleUniform(s);
        const double *q = s->as<ompl::base::ConstrainedStateSpace::StateType>()->data();
        on += std::abs(Eigen::Map<const Eigen::Vector3d>(q).norm() - 1.0) < 1e-4 ? 1 : 0;
    }
    space->freeState(s);
    expect(on > 40, "constrained samples lie on the sphere (" + std::to_string(on) + " of 50)");
    return check::failures == 0 ? 0 : 1;
}
