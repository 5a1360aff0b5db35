#pragma once
// Closed-form feature curves of unions of spheres (SPEC §5.3): creases are
// circles where two spheres meet, outside every other sphere; silhouettes
// are each sphere's contour circle for the eye, outside every other sphere.

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace smarticles::test {

struct Sphere {
    glm::dvec3 c;
    double r;
};

inline bool inside_other(const std::vector<Sphere>& s, std::size_t self, const glm::dvec3& p, double slack = 1e-9) {
    for (std::size_t i = 0; i < s.size(); ++i)
        if (i != self && glm::length(p - s[i].c) < s[i].r - slack) return true;
    return false;
}

// Samples of a circle (centre, unit axis, radius).
inline std::vector<glm::dvec3> circle(const glm::dvec3& centre, const glm::dvec3& axis, double radius, int n) {
    const glm::dvec3 helper = std::abs(axis.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(axis, helper)), v = glm::cross(axis, u);
    std::vector<glm::dvec3> out;
    for (int i = 0; i < n; ++i) {
        const double t = 2.0 * std::numbers::pi * i / n;
        out.push_back(centre + radius * (std::cos(t) * u + std::sin(t) * v));
    }
    return out;
}

/// Samples per circle: n, or with a spacing, one sample per `spacing` of arc
/// (so that every length of curve weighs the same in a coverage).
inline int circle_samples(double radius, int n, double spacing) {
    if (spacing <= 0.0) return n;
    return std::max(8, static_cast<int>(std::ceil(2.0 * std::numbers::pi * radius / spacing)));
}

/// Samples of every crease of the union (n per intersection circle, or one
/// per `spacing` of arc, before culling).
inline std::vector<glm::dvec3> union_creases(const std::vector<Sphere>& s, int n = 720, double spacing = 0.0) {
    std::vector<glm::dvec3> out;
    for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = i + 1; j < s.size(); ++j) {
            const glm::dvec3 d = s[j].c - s[i].c;
            const double l = glm::length(d);
            if (l >= s[i].r + s[j].r || l <= std::abs(s[i].r - s[j].r)) continue;
            const double x = (l * l + s[i].r * s[i].r - s[j].r * s[j].r) / (2.0 * l);
            const double rho = std::sqrt(s[i].r * s[i].r - x * x);
            for (const glm::dvec3& p : circle(s[i].c + (x / l) * d, d / l, rho, circle_samples(rho, n, spacing))) {
                bool hidden = false;
                for (std::size_t k = 0; k < s.size(); ++k)
                    if (k != i && k != j && glm::length(p - s[k].c) < s[k].r - 1e-9) hidden = true;
                if (!hidden) out.push_back(p);
            }
        }
    return out;
}

/// Samples of every silhouette of the union seen from a perspective eye.
inline std::vector<glm::dvec3> union_silhouettes(const std::vector<Sphere>& s, const glm::dvec3& eye, int n = 720,
                                                 double spacing = 0.0) {
    std::vector<glm::dvec3> out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const glm::dvec3 e = eye - s[i].c;
        const double d = glm::length(e);
        if (d <= s[i].r) continue;
        const glm::dvec3 centre = s[i].c + (s[i].r * s[i].r / (d * d)) * e;
        const double rho = s[i].r * std::sqrt(1.0 - s[i].r * s[i].r / (d * d));
        for (const glm::dvec3& p : circle(centre, e / d, rho, circle_samples(rho, n, spacing)))
            if (!inside_other(s, i, p)) out.push_back(p);
    }
    return out;
}

/// Where a sphere's silhouette, seen from a perspective eye, ends on a
/// crease of the union: on each intersection circle, outside every other
/// sphere, the points where (p − c) · (eye − p) = 0 for either of its two
/// spheres (c their centre), found by a scan of 720 and bisection.
inline std::vector<glm::dvec3> union_silhouette_crease_junctions(const std::vector<Sphere>& s, const glm::dvec3& eye) {
    std::vector<glm::dvec3> out;
    for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = i + 1; j < s.size(); ++j) {
            const glm::dvec3 d = s[j].c - s[i].c;
            const double l = glm::length(d);
            if (l >= s[i].r + s[j].r || l <= std::abs(s[i].r - s[j].r)) continue;
            const double x = (l * l + s[i].r * s[i].r - s[j].r * s[j].r) / (2.0 * l);
            const double rho = std::sqrt(s[i].r * s[i].r - x * x);
            const glm::dvec3 axis = d / l, centre = s[i].c + x * axis;
            const glm::dvec3 helper = std::abs(axis.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
            const glm::dvec3 u = glm::normalize(glm::cross(axis, helper)), v = glm::cross(axis, u);
            auto at = [&](double t) { return centre + rho * (std::cos(t) * u + std::sin(t) * v); };
            for (const std::size_t own : {i, j}) {
                auto g = [&](double t) { return glm::dot(at(t) - s[own].c, eye - at(t)); };
                constexpr int kScan = 720;
                for (int k = 0; k < kScan; ++k) {
                    double lo = 2.0 * std::numbers::pi * k / kScan, hi = 2.0 * std::numbers::pi * (k + 1) / kScan;
                    if ((g(lo) < 0.0) == (g(hi) < 0.0)) continue;
                    for (int it = 0; it < 60; ++it) {
                        const double mid = 0.5 * (lo + hi);
                        ((g(mid) < 0.0) == (g(lo) < 0.0) ? lo : hi) = mid;
                    }
                    const glm::dvec3 p = at(lo);
                    bool hidden = false;
                    for (std::size_t q = 0; q < s.size(); ++q)
                        if (q != i && q != j && glm::length(p - s[q].c) < s[q].r - 1e-9) hidden = true;
                    if (!hidden) out.push_back(p);
                }
            }
        }
    return out;
}

/// Distance from p to the nearest of a set of points.
inline double nearest(const std::vector<glm::dvec3>& set, const glm::dvec3& p) {
    double best = 1e300;
    for (const glm::dvec3& q : set) best = std::min(best, glm::length(q - p));
    return best;
}

}  // namespace smarticles::test
