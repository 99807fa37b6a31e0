// The adapter that makes the Rust guidance object (src/motion/guidance.rs) a GuidanceSource.
// GuidedStateSampler itself is defined inline in include/foliated/GuidedStateSampler.h.

#include <cstdint>
#include <memory>
#include <vector>

#include "foliated/GuidedStateSampler.h"
#include "foliated/src/ffi.rs.h"
#include "manifold_planner.h"

namespace foliated
{
namespace
{
/// The Rust guidance object as a GuidanceSource: one call into Rust per sample, writing into OMPL's memory.
class RustGuidance : public GuidanceSource
{
public:
    explicit RustGuidance(GuidedSampler &sampler) : sampler_(sampler) {}

    GuidedDraw draw(double *q, std::size_t n, double *u, std::size_t k) override
    {
        const std::int64_t r = sampler_.draw(rust::Slice<double>(q, n), rust::Slice<double>(u, k));
        if (r == -1)
            return GuidedDraw{GuidedDraw::Kind::Configuration, 0};
        if (r >= 0)
            return GuidedDraw{GuidedDraw::Kind::ChartPoint, static_cast<std::size_t>(r)};
        return GuidedDraw{GuidedDraw::Kind::Failed, 0};
    }

    void setCharts(const std::vector<std::uint8_t> &usable, double radius) override
    {
        sampler_.set_charts(rust::Slice<const std::uint8_t>(usable.data(), usable.size()), radius);
    }

private:
    GuidedSampler &sampler_;
};
}  // namespace

std::shared_ptr<GuidanceSource> rust_guidance(GuidedSampler &sampler)
{
    return std::make_shared<RustGuidance>(sampler);
}
}  // namespace foliated
