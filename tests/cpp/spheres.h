// The two-sphere foliated problem of examples/two_spheres.h, with its segment check as counted failures
// (check.h) for the C++ clients.
#ifndef FOLIATED_TESTS_SPHERES_H_
#define FOLIATED_TESTS_SPHERES_H_

#include <string>
#include <vector>

#include "check.h"
#include "two_spheres.h"

namespace spheres
{
// Each fault of segment_faults() is a failed check, prefixed with the planner's name.
inline void check_segments(const std::vector<foliated::Segment> &segments,
                           const std::vector<std::vector<double>> &intersections, const std::string &planner)
{
    for (const std::string &fault : segment_faults(segments, intersections))
        check::expect(false, planner + ": " + fault);
}
}  // namespace spheres

#endif
