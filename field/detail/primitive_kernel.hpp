#pragma once
// Skeletal primitives and the soft-object kernel (SPEC §2.1, seed §2.2.1):
// f = w (1 - d²/R²)³ for d < R, 0 otherwise, with d the distance to the
// skeleton. Hot path: no allocation, no exceptions.

#include "field/blob_tree.hpp"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace smarticles::field::detail {

/// A primitive ready for evaluation: the parameters of PrimitiveParams plus
/// derived constants, so that the kernel does no divisions it can avoid.
struct CompiledPrimitive {
    NodeKind kind = NodeKind::point;
    glm::dvec3 p0{0.0}, p1{0.0}, p2{0.0};
    double size = 0.0;
    double weight = 1.0;
    double r2 = 1.0;      ///< R²
    double inv_r2 = 1.0;  ///< 1/R²
    // line: p1 holds b - a and inv_len2 = 1/|b - a|² (0 for a point-like segment)
    double inv_len2 = 0.0;
    // rect: inverse Gram matrix of (u, v)
    double g_uu = 0.0, g_uv = 0.0, g_vv = 0.0;
};

CompiledPrimitive compile_primitive(NodeKind kind, const PrimitiveParams& params);

inline glm::dvec3 closest_on_segment(const glm::dvec3& a, const glm::dvec3& ab, double inv_len2,
                                     const glm::dvec3& q) {
    const double t = std::clamp(glm::dot(q - a, ab) * inv_len2, 0.0, 1.0);
    return a + t * ab;
}

/// Squared distance from q to the skeleton and the gradient of that squared
/// distance with respect to q (2 (q - closest point)).
inline double skeleton_distance2(const CompiledPrimitive& p, const glm::dvec3& q, glm::dvec3& grad_d2) {
    glm::dvec3 closest;
    switch (p.kind) {
    case NodeKind::point:
        closest = p.p0;
        break;
    case NodeKind::line:
        closest = closest_on_segment(p.p0, p.p1, p.inv_len2, q);
        break;
    case NodeKind::circle:
    case NodeKind::disc: {
        const glm::dvec3 r = q - p.p0;
        const glm::dvec3 radial = r - glm::dot(r, p.p1) * p.p1;
        const double rl = glm::length(radial);
        if (p.kind == NodeKind::disc && rl <= p.size) {
            closest = p.p0 + radial;
        } else if (rl > 1e-300) {
            closest = p.p0 + (p.size / rl) * radial;
        } else {
            // On the axis of a circle: every point of the ring is closest; the
            // squared distance |r|² + ring² has gradient 2r there.
            grad_d2 = 2.0 * r;
            return glm::dot(r, r) + p.size * p.size;
        }
        break;
    }
    case NodeKind::rect: {
        const glm::dvec3 r = q - p.p0;
        const double ru = glm::dot(r, p.p1), rv = glm::dot(r, p.p2);
        const double s = p.g_uu * ru + p.g_uv * rv;
        const double t = p.g_uv * ru + p.g_vv * rv;
        if (std::abs(s) <= 1.0 && std::abs(t) <= 1.0) {
            closest = p.p0 + s * p.p1 + t * p.p2;
        } else {
            // Outside the parallelogram's projection: the closest point is on
            // one of its four edges.
            const glm::dvec3 u2 = 2.0 * p.p1, v2 = 2.0 * p.p2;
            const double iu = 1.0 / glm::dot(u2, u2), iv = 1.0 / glm::dot(v2, v2);
            const glm::dvec3 base = p.p0 - p.p1 - p.p2;
            const glm::dvec3 cand[4] = {
                closest_on_segment(base, u2, iu, q),
                closest_on_segment(base + v2, u2, iu, q),
                closest_on_segment(base, v2, iv, q),
                closest_on_segment(base + u2, v2, iv, q),
            };
            closest = cand[0];
            double best = glm::dot(q - cand[0], q - cand[0]);
            for (int i = 1; i < 4; ++i) {
                const double d2 = glm::dot(q - cand[i], q - cand[i]);
                if (d2 < best) { best = d2; closest = cand[i]; }
            }
        }
        break;
    }
    default:
        closest = p.p0;
        break;
    }
    const glm::dvec3 d = q - closest;
    grad_d2 = 2.0 * d;
    return glm::dot(d, d);
}

/// Kernel value; the gradient (with respect to q) is written to grad.
inline double primitive_value(const CompiledPrimitive& p, const glm::dvec3& q, glm::dvec3& grad) {
    if (p.kind == NodeKind::point) {  // the common case, kept branch-light
        const glm::dvec3 d = q - p.p0;
        const double d2 = glm::dot(d, d);
        if (d2 >= p.r2) { grad = glm::dvec3(0.0); return 0.0; }
        const double t = 1.0 - d2 * p.inv_r2;
        grad = (-6.0 * p.weight * t * t * p.inv_r2) * d;
        return p.weight * t * t * t;
    }
    glm::dvec3 g_d2;
    const double d2 = skeleton_distance2(p, q, g_d2);
    if (d2 >= p.r2) { grad = glm::dvec3(0.0); return 0.0; }
    const double t = 1.0 - d2 * p.inv_r2;
    grad = (-3.0 * p.weight * t * t * p.inv_r2) * g_d2;
    return p.weight * t * t * t;
}

/// Conservative support bounds of a primitive (the region where f may be non-zero).
Box primitive_support(NodeKind kind, const PrimitiveParams& params);

}  // namespace smarticles::field::detail
