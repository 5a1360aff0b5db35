#pragma once
// Axis-aligned boxes in object space: node bounds, voxel regions, Embree
// primitive bounds.

#include <glm/glm.hpp>

#include <algorithm>
#include <limits>

namespace smarticles::field {

/// @brief An axis-aligned box; default-constructed boxes are empty.
struct Box {
    glm::dvec3 lo{std::numeric_limits<double>::infinity()};
    glm::dvec3 hi{-std::numeric_limits<double>::infinity()};

    [[nodiscard]] bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    [[nodiscard]] glm::dvec3 center() const { return 0.5 * (lo + hi); }
    [[nodiscard]] glm::dvec3 extent() const { return hi - lo; }
    [[nodiscard]] double diagonal() const { return empty() ? 0.0 : glm::length(hi - lo); }

    void extend(const glm::dvec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    void extend(const Box& b) {
        if (b.empty()) return;
        lo = glm::min(lo, b.lo);
        hi = glm::max(hi, b.hi);
    }
    [[nodiscard]] Box inflated(double r) const { return empty() ? *this : Box{lo - r, hi + r}; }
    [[nodiscard]] bool contains(const glm::dvec3& p) const {
        return p.x >= lo.x && p.y >= lo.y && p.z >= lo.z && p.x <= hi.x && p.y <= hi.y && p.z <= hi.z;
    }
    [[nodiscard]] bool overlaps(const Box& b) const {
        return !empty() && !b.empty() && lo.x <= b.hi.x && lo.y <= b.hi.y && lo.z <= b.hi.z &&
               b.lo.x <= hi.x && b.lo.y <= hi.y && b.lo.z <= hi.z;
    }
    /// The i-th of the eight corners (bit 0: x, bit 1: y, bit 2: z).
    [[nodiscard]] glm::dvec3 corner(int i) const {
        return {(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
    }
};

/// Intersection of two boxes (empty when they do not overlap).
inline Box intersect(const Box& a, const Box& b) {
    Box r{glm::max(a.lo, b.lo), glm::min(a.hi, b.hi)};
    return r.empty() ? Box{} : r;
}

/// Two unit vectors spanning the plane perpendicular to the unit vector n,
/// so that (a, b, n) is right-handed.
inline void perpendicular_basis(const glm::dvec3& n, glm::dvec3& a, glm::dvec3& b) {
    const glm::dvec3 helper = n.x < 0.9 && n.x > -0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    a = glm::normalize(glm::cross(n, helper));
    b = glm::cross(n, a);
}

}  // namespace smarticles::field
