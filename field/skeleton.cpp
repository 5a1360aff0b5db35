// Points along a primitive's skeleton in world space: where the engine
// looks for the surface of primitives too small for the blackboard's voxels
// (docs/architecture.md, "Completeness").

#include "field/detail/primitive_kernel.hpp"
#include "field/detail/warp_map.hpp"
#include "field/field.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace smarticles::field {

namespace {

// `count` points evenly along [p, p + d], ends included, tangent d.
void along_segment(const glm::dvec3& p, const glm::dvec3& d, std::size_t count, std::vector<Field::SkeletonSample>& out) {
    const glm::dvec3 t = glm::dot(d, d) > 0.0 ? glm::normalize(d) : glm::dvec3(0.0);
    for (std::size_t k = 0; k < count; ++k) {
        const double s = count == 1 ? 0.5 : static_cast<double>(k) / static_cast<double>(count - 1);
        out.push_back({p + s * d, t});
    }
}

// `count` points around a circle of radius r about c in the plane of (a, b).
void around_circle(const glm::dvec3& c, const glm::dvec3& a, const glm::dvec3& b, double r, std::size_t count,
                   std::vector<Field::SkeletonSample>& out) {
    for (std::size_t k = 0; k < count; ++k) {
        const double phi = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(count);
        out.push_back({c + r * (std::cos(phi) * a + std::sin(phi) * b), -std::sin(phi) * a + std::cos(phi) * b});
    }
}

}  // namespace

std::vector<Field::SkeletonSample> Field::skeleton_samples(std::uint32_t i, double spacing,
                                                           std::size_t max_samples) const {
    const detail::CompiledPrimitive& c = prims_.at(i);
    max_samples = std::max<std::size_t>(1, max_samples);
    auto count_for = [&](double length, std::size_t least) {
        const double n = spacing > 0.0 ? std::ceil(length / spacing) + 1.0 : 1.0;
        return std::clamp(static_cast<std::size_t>(std::min(n, 1e6)), least, max_samples);
    };
    std::vector<SkeletonSample> local;
    switch (c.kind) {
    case NodeKind::point: local.push_back({c.p0, glm::dvec3(0.0)}); break;
    // Its middle too: a segment's ends are often inside what it joins.
    case NodeKind::line: along_segment(c.p0, c.p1, count_for(glm::length(c.p1), 3), local); break;
    case NodeKind::circle:
    case NodeKind::disc: {
        glm::dvec3 a, b;
        perpendicular_basis(c.p1, a, b);
        if (c.kind == NodeKind::disc) local.push_back({c.p0, glm::dvec3(0.0)});
        const std::size_t room = c.kind == NodeKind::disc ? max_samples - 1 : max_samples;
        if (room > 0)
            around_circle(c.p0, a, b, c.size, std::min(room, count_for(2.0 * std::numbers::pi * c.size, 4)), local);
        break;
    }
    case NodeKind::rect: {
        local.push_back({c.p0, glm::dvec3(0.0)});
        // The four edges, corners included, each edge from one corner to the next.
        const glm::dvec3 corners[4] = {c.p0 - c.p1 - c.p2, c.p0 + c.p1 - c.p2, c.p0 + c.p1 + c.p2, c.p0 - c.p1 + c.p2};
        const std::size_t per_edge = (max_samples - 1) / 4;
        for (int e = 0; e < 4 && per_edge > 0; ++e) {
            const glm::dvec3 d = corners[(e + 1) % 4] - corners[e];
            std::vector<SkeletonSample> edge;
            along_segment(corners[e], d, std::min(per_edge + 1, count_for(glm::length(d), 2)), edge);
            local.insert(local.end(), edge.begin(), edge.end() - 1);  // the next edge starts at the corner
        }
        break;
    }
    default: local.push_back({c.p0, glm::dvec3(0.0)}); break;
    }
    if (local.size() > max_samples) local.resize(max_samples);
    // Into world space through the warps above the primitive; the tangent
    // from the image of a short step along it.
    const double h = 1e-4 * std::max(spacing, 1e-6);
    for (SkeletonSample& s : local) {
        glm::dvec3 p = s.position, q = s.position + h * s.tangent;
        for (std::uint32_t w = warp_above_[prim_flat_[i]]; w != kNoWarp; w = warp_above_[w]) {
            p = detail::forward_warp(warps_[flat_[w].arg], p);
            q = detail::forward_warp(warps_[flat_[w].arg], q);
        }
        const glm::dvec3 t = q - p;
        s.position = p;
        s.tangent = glm::dot(s.tangent, s.tangent) > 0.0 && glm::dot(t, t) > 0.0 ? glm::normalize(t) : glm::dvec3(0.0);
    }
    return local;
}

}  // namespace smarticles::field
