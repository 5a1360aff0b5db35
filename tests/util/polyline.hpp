#pragma once
// Distance from a point to a traced path, for the tracer tests.

#include "agents/surface_probe.hpp"

#include <algorithm>
#include <vector>

namespace smarticles::test {

/// The distance from p to the polyline through the path's points (closed:
/// with the segment from the last point back to the first).
inline double polyline_distance(const std::vector<agents::SurfacePoint>& line, bool closed, const glm::dvec3& p) {
    double best = 1e300;
    const std::size_t n = line.size();
    for (std::size_t i = 0; i + 1 < n + (closed ? 1 : 0); ++i) {
        const glm::dvec3 a = line[i].position, b = line[(i + 1) % n].position;
        const double t = std::clamp(glm::dot(p - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
        best = std::min(best, glm::length(p - (a + t * (b - a))));
    }
    return best;
}

}  // namespace smarticles::test
