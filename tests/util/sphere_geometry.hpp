#pragma once
// Closed-form feature curves of unions of spheres (SPEC §5.3): creases are
// circles where two spheres meet, outside every other sphere; silhouettes
// are each sphere's contour circle for the eye, outside every other sphere.

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>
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
/// Inside a sphere other than the two given.
inline bool inside_other(const std::vector<Sphere>& s, std::pair<std::size_t, std::size_t> selves, const glm::dvec3& p) {
    for (std::size_t i = 0; i < s.size(); ++i)
        if (i != selves.first && i != selves.second && glm::length(p - s[i].c) < s[i].r - 1e-9) return true;
    return false;
}

/// A circle: centre, unit axis, radius.
struct Circle {
    glm::dvec3 centre, axis;
    double radius = 0.0;
    /// Its point at angle t, in a frame fixed by the axis.
    [[nodiscard]] glm::dvec3 at(double t) const {
        const glm::dvec3 helper = std::abs(axis.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        const glm::dvec3 u = glm::normalize(glm::cross(axis, helper)), v = glm::cross(axis, u);
        return centre + radius * (std::cos(t) * u + std::sin(t) * v);
    }
};

// Samples of a circle (centre, unit axis, radius).
inline std::vector<glm::dvec3> circle(const glm::dvec3& centre, const glm::dvec3& axis, double radius, int n) {
    const Circle c{centre, axis, radius};
    std::vector<glm::dvec3> out;
    for (int i = 0; i < n; ++i) out.push_back(c.at(2.0 * std::numbers::pi * i / n));
    return out;
}

/// The circle where two spheres meet, if they do.
inline std::optional<Circle> intersection(const Sphere& a, const Sphere& b) {
    const glm::dvec3 d = b.c - a.c;
    const double l = glm::length(d);
    if (l >= a.r + b.r || l <= std::abs(a.r - b.r)) return std::nullopt;
    const double x = (l * l + a.r * a.r - b.r * b.r) / (2.0 * l);
    return Circle{a.c + (x / l) * d, d / l, std::sqrt(a.r * a.r - x * x)};
}

/// The angles in [0, 2π) where g changes sign: a scan of `scan` steps, each
/// sign change bisected to the last bit.
template <class G>
std::vector<double> sign_changes(G&& g, int scan = 720) {
    std::vector<double> out;
    for (int i = 0; i < scan; ++i) {
        double lo = 2.0 * std::numbers::pi * i / scan, hi = 2.0 * std::numbers::pi * (i + 1) / scan;
        if ((g(lo) < 0.0) == (g(hi) < 0.0)) continue;
        for (int k = 0; k < 60; ++k) {
            const double mid = 0.5 * (lo + hi);
            ((g(mid) < 0.0) == (g(lo) < 0.0) ? lo : hi) = mid;
        }
        out.push_back(lo);
    }
    return out;
}

/// Where the silhouette of a sphere centred at `own`, seen from `eye`, meets
/// a circle on that sphere: (p − own) · (eye − p) = 0.
inline std::vector<glm::dvec3> silhouette_crossings(const Circle& c, const glm::dvec3& own, const glm::dvec3& eye) {
    std::vector<glm::dvec3> out;
    for (const double t : sign_changes([&](double t) { return glm::dot(c.at(t) - own, eye - c.at(t)); }))
        out.push_back(c.at(t));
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
        for (std::size_t j = i + 1; j < s.size(); ++j)
            if (const std::optional<Circle> c = intersection(s[i], s[j]))
                for (const glm::dvec3& p : circle(c->centre, c->axis, c->radius, circle_samples(c->radius, n, spacing)))
                    if (!inside_other(s, {i, j}, p)) out.push_back(p);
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
/// sphere, where either of its two spheres' silhouettes crosses it.
inline std::vector<glm::dvec3> union_silhouette_crease_junctions(const std::vector<Sphere>& s, const glm::dvec3& eye) {
    std::vector<glm::dvec3> out;
    for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = i + 1; j < s.size(); ++j)
            if (const std::optional<Circle> c = intersection(s[i], s[j]))
                for (const std::size_t own : {i, j})
                    for (const glm::dvec3& p : silhouette_crossings(*c, s[own].c, eye))
                        if (!inside_other(s, {i, j}, p)) out.push_back(p);
    return out;
}

/// Distance from p to the nearest of a set of points.
inline double nearest(const std::vector<glm::dvec3>& set, const glm::dvec3& p) {
    double best = 1e300;
    for (const glm::dvec3& q : set) best = std::min(best, glm::length(q - p));
    return best;
}

}  // namespace smarticles::test
