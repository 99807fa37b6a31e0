// foliated::GuidedStateSampler's sampleUniformNear and sampleGaussian, and GuidedValidStateSampler over it
// (include/foliated/GuidedStateSampler.h), on the left sphere of the two-sphere problem:
//
//   1. sampleUniformNear steers from the given state towards the guidance's draw: with a source that always
//      draws the same point g, every near sample is on the sphere, closer to g than the state it started
//      from, within the box OMPL's samplers use (before projection), and counted as one guided draw; the same
//      for sampleGaussian; on a ProjectedStateSpace, an AtlasStateSpace and the ambient RealVectorStateSpace;
//   2. GuidedValidStateSampler's sample() and sampleNear() return valid states on the sphere, drawn through
//      the guided sampler (its counts grow), and it refuses a space whose sampler is not guided.
//
// Exits non-zero on a failed check.

#include <foliated/GuidedStateSampler.h>
#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/AtlasStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/util/RandomNumbers.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "check.h"
#include "spheres.h"

namespace
{
namespace ob = ompl::base;
using check::expect;

// Always the same configuration.
class FixedSource : public foliated::GuidanceSource
{
public:
    explicit FixedSource(Eigen::Vector3d g) : g_(std::move(g)) {}

    foliated::GuidedDraw draw(double *q, std::size_t n, double *, std::size_t) override
    {
        ++draws;
        if (n != 3)
            return {};
        for (std::size_t i = 0; i < n; ++i) q[i] = g_[static_cast<Eigen::Index>(i)];
        return {foliated::GuidedDraw::Kind::Configuration, 0};
    }

    std::size_t draws{0};

private:
    Eigen::Vector3d g_;
};

// The left sphere, and a point of it far from the start.
const Eigen::Vector3d kTarget(-0.5, 0.0, -1.0);

Eigen::Vector3d point(const ob::State *s, bool constrained)
{
    const double *v = constrained ? s->as<ob::ConstrainedStateSpace::StateType>()->data()
                                  : s->as<ob::RealVectorStateSpace::StateType>()->values;
    return Eigen::Vector3d(v[0], v[1], v[2]);
}

double offSphere(const Eigen::Vector3d &x) { return std::abs((x - spheres::kLeft.centre).norm() - 1.0); }

template <typename Space>
void near_and_gaussian_are_guided(const std::string &name)
{
    auto ambient = std::make_shared<ob::RealVectorStateSpace>(3);
    ambient->setBounds(-2, 2);
    std::shared_ptr<foliated::WithStateSampler<Space>> space;
    if constexpr (std::is_same_v<Space, ob::RealVectorStateSpace>)
    {
        space = std::make_shared<foliated::WithStateSampler<Space>>(3);
        space->setBounds(-2, 2);
    }
    else
        space = std::make_shared<foliated::WithStateSampler<Space>>(
            ambient, std::make_shared<spheres::SphereConstraint>(spheres::kLeft));
    const bool constrained = !std::is_same_v<Space, ob::RealVectorStateSpace>;
    ob::SpaceInformationPtr si;
    if (constrained)
        si = std::make_shared<ob::ConstrainedSpaceInformation>(space);
    else
        si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker([](const ob::State *) { return true; });
    si->setup();
    auto source = std::make_shared<FixedSource>(kTarget);
    foliated::GuidedStateSampler sampler(space.get(), source);

    ob::ScopedState<> from(space), to(space);
    double *f = constrained ? from->as<ob::ConstrainedStateSpace::StateType>()->data()
                            : from->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int j = 0; j < 3; ++j) f[j] = spheres::kStart[j];
    if constexpr (std::is_same_v<Space, ob::AtlasStateSpace>)
        space->anchorChart(from.get());
    const Eigen::Vector3d start = point(from.get(), constrained);
    const double d0 = (start - kTarget).norm();
    const double distance = 0.2;
    for (int i = 0; i < 20; ++i)
    {
        sampler.sampleUniformNear(to.get(), from.get(), distance);
        const Eigen::Vector3d x = point(to.get(), constrained);
        expect((x - kTarget).norm() < d0 - 1e-3, name + ": a near sample does not move towards the guidance");
        expect((x - start).lpNorm<Eigen::Infinity>() < 2.0 * distance, name + ": a near sample is not near");
        if (constrained)
            expect(offSphere(x) < 1e-3, name + ": a near sample is off the sphere");
    }
    for (int i = 0; i < 20; ++i)
    {
        sampler.sampleGaussian(to.get(), from.get(), 0.1);
        const Eigen::Vector3d x = point(to.get(), constrained);
        expect((x - kTarget).norm() <= d0 + 1e-9, name + ": a Gaussian sample moves away from the guidance");
        if (constrained)
            expect(offSphere(x) < 1e-3, name + ": a Gaussian sample is off the sphere");
    }
    std::printf("%s: %zu near and %zu Gaussian samples, %zu draws of the source\n", name.c_str(),
                sampler.getNearSampleCount(), sampler.getGaussianSampleCount(), source->draws);
    expect(sampler.getNearSampleCount() == 20 && sampler.getGaussianSampleCount() == 20 &&
               sampler.getSampleCount() == 0,
           name + ": the sampler's counts");
    expect(source->draws == 40, name + ": every near and Gaussian sample is one draw of the source");
}

void valid_state_sampler_is_guided()
{
    auto ambient = std::make_shared<ob::RealVectorStateSpace>(3);
    ambient->setBounds(-2, 2);
    auto space = std::make_shared<foliated::WithStateSampler<ob::ProjectedStateSpace>>(
        ambient, std::make_shared<spheres::SphereConstraint>(spheres::kLeft));
    auto si = std::make_shared<ob::ConstrainedSpaceInformation>(space);
    si->setStateValidityChecker(
        [](const ob::State *s)
        { return spheres::free_of_obstacle(s->as<ob::ConstrainedStateSpace::StateType>()->data()); });
    si->setup();
    bool refused = false;
    try
    {
        foliated::GuidedValidStateSampler unguided(si.get());
    }
    catch (const ompl::Exception &)
    {
        refused = true;
    }
    expect(refused, "GuidedValidStateSampler accepted a space whose sampler is not guided");

    auto source = std::make_shared<FixedSource>(kTarget);
    std::shared_ptr<foliated::GuidedStateSampler> made;
    space->setSamplerAllocator(
        [&](const ob::StateSpace *s)
        {
            made = std::make_shared<foliated::GuidedStateSampler>(s, source);
            return made;
        });
    si->setValidStateSamplerAllocator([](const ob::SpaceInformation *s)
                                      { return std::make_shared<foliated::GuidedValidStateSampler>(s); });
    const ob::ValidStateSamplerPtr valid = si->allocValidStateSampler();
    ob::ScopedState<> s(space), near(space);
    std::copy(spheres::kStart.begin(), spheres::kStart.end(),
              near->as<ob::ConstrainedStateSpace::StateType>()->data());
    for (int i = 0; i < 10; ++i)
    {
        expect(valid->sample(s.get()), "GuidedValidStateSampler::sample failed");
        expect((point(s.get(), true) - kTarget).norm() < 1e-9, "sample() is not the guidance's draw");
        expect(valid->sampleNear(s.get(), near.get(), 0.2), "GuidedValidStateSampler::sampleNear failed");
        const Eigen::Vector3d x = point(s.get(), true);
        expect(offSphere(x) < 1e-3 && spheres::free_of_obstacle(x.data()), "sampleNear() is not valid");
    }
    expect(made != nullptr && made->getSampleCount() == 10 && made->getNearSampleCount() == 10,
           "GuidedValidStateSampler did not draw through the guided sampler");
    std::printf("GuidedValidStateSampler: %zu uniform and %zu near guided draws\n",
                made ? made->getSampleCount() : 0, made ? made->getNearSampleCount() : 0);
}
}  // namespace

int main()
{
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(5);
    return check::run(
        []
        {
            near_and_gaussian_are_guided<ob::ProjectedStateSpace>("ProjectedStateSpace");
            near_and_gaussian_are_guided<ob::AtlasStateSpace>("AtlasStateSpace");
            near_and_gaussian_are_guided<ob::RealVectorStateSpace>("RealVectorStateSpace");
            valid_state_sampler_is_guided();
        });
}
