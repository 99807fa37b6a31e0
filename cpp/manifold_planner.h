// Planning inside one manifold (paper Sec. III-A, V-A.3, V-B) for the binary: the bridge's request planned by
// foliated::ManifoldPlanning (include/foliated/ManifoldPlanning.h, the one implementation, shared with the
// public ManifoldMotion.h), on a ProjectedStateSpace or AtlasStateSpace (or the plain joint space when
// nothing is constrained), sampled by a GuidedStateSampler fed by the Rust guidance, with every sample
// recorded and every returned path densified and re-checked.
#pragma once

#include <rust/cxx.h>

#include <memory>

namespace foliated
{
class World;
class GuidanceSource;
struct PlanRequest;
struct PlanReply;
struct GuidedSampler;

/// One planning query. Never throws past the bridge except as std::runtime_error (through guarded()): bad
/// input that Rust could not catch and OMPL failures. A request that is well-formed but unsolvable (invalid
/// start, off-manifold goal, degenerate chart, timeout, rejected path) is a status of the reply.
///
/// Records: every sample drawn by the planner's sampler gets a record "before projection" (stage 0); when a
/// projection ran (constrained spaces, sample not already on the manifold), a record "after projection"
/// (stage 1) follows it immediately. Status mapping (World::validity -> record; foliated::SampleRecorder),
/// documented in src/motion/mod.rs: joint limits and self-collision count as environment collisions before
/// projection (robot-only infeasibility, independent of the co-parameter); after projection, leaving the
/// joint limits or a failed Newton projection is ProjectionFailed and self-collision counts as an environment
/// collision.
///
/// Deviations from stock OMPL 1.5 (for speed and repeatability, see foliated::ManifoldPlanning): the
/// constrained space's interpolate() walks only as far as asked (RRT-Connect's `range`) instead of the whole
/// geodesic to the sample; the trees use exact linear nearest-neighbour search; the path is shortcut with a
/// generator seeded by the request instead of OMPL's PathSimplifier.
PlanReply plan_in_manifold(World &world, const PlanRequest &request, GuidedSampler &sampler);

/// The Rust guidance object as a GuidanceSource (cpp/guided_sampler.cpp).
std::shared_ptr<GuidanceSource> rust_guidance(GuidedSampler &sampler);
}  // namespace foliated
