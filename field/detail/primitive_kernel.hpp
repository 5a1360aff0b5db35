#pragma once
// Skeletal primitives and the soft-object kernel (SPEC §2.1, seed §2.2.1):
// f = w (1 - d²/R²)³ for d < R, 0 otherwise, with d the distance to the
// skeleton. Hot path: no allocation, no exceptions.
//
// The kernel is a polynomial in d², so its Hessian is closed form once the
// Hessian of d² is known, and that is piecewise constant in the closest
// skeleton feature (with c the closest point, e a unit edge direction and n a
// unit plane normal):
//   closest point fixed (a point, a segment's end, a rect's corner)  2 I
//   closest point sliding along a line (a segment's interior, a rect's edge)
//                                                                    2 (I − e eᵀ)
//   closest point sliding in a plane (a disc's or a rect's interior) 2 n nᵀ
//   closest point on a ring of radius ρ (circle, a disc's rim)       2 I − 2 ρ/|r⊥| (P − û ûᵀ)
// where r⊥ is the part of q − centre in the ring's plane, û = r⊥/|r⊥| and
// P = I − n nᵀ. Across a change of closest feature the Hessian jumps (d² is
// C¹ there, not C²), so which formula applies is decided by the same tests
// that choose the closest point.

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
    // rect: inverse Gram matrix of (u, v) and the unit normal of their plane
    double g_uu = 0.0, g_uv = 0.0, g_vv = 0.0;
    glm::dvec3 normal{0.0};
};

CompiledPrimitive compile_primitive(NodeKind kind, const PrimitiveParams& params);

/// Parameter of the point of the line a + t·ab closest to q (unclamped).
inline double segment_parameter(const glm::dvec3& a, const glm::dvec3& ab, double inv_len2, const glm::dvec3& q) {
    return glm::dot(q - a, ab) * inv_len2;
}

inline glm::dvec3 closest_on_segment(const glm::dvec3& a, const glm::dvec3& ab, double inv_len2,
                                     const glm::dvec3& q) {
    return a + std::clamp(segment_parameter(a, ab, inv_len2, q), 0.0, 1.0) * ab;
}

/// Hessian of d² to a segment with direction ab: 2 (I − ab abᵀ/|ab|²) where
/// the closest point is inside (0 < t < 1), 2 I at an end.
inline glm::dmat3 segment_distance2_hessian(const glm::dvec3& ab, double inv_len2, double t) {
    if (t > 0.0 && t < 1.0) return 2.0 * (glm::dmat3(1.0) - inv_len2 * glm::outerProduct(ab, ab));
    return glm::dmat3(2.0);
}

/// @brief Squared distance from q to the skeleton, its gradient with respect
/// to q (2 (q − closest point)) and, when kHessian, its Hessian.
template <bool kHessian>
inline double skeleton_distance2(const CompiledPrimitive& p, const glm::dvec3& q, glm::dvec3& grad_d2,
                                 [[maybe_unused]] glm::dmat3* hess_d2) {
    glm::dvec3 closest;
    switch (p.kind) {
    case NodeKind::point:
        closest = p.p0;
        if constexpr (kHessian) *hess_d2 = glm::dmat3(2.0);
        break;
    case NodeKind::line: {
        const double t = segment_parameter(p.p0, p.p1, p.inv_len2, q);
        closest = p.p0 + std::clamp(t, 0.0, 1.0) * p.p1;
        if constexpr (kHessian) *hess_d2 = segment_distance2_hessian(p.p1, p.inv_len2, t);
        break;
    }
    case NodeKind::circle:
    case NodeKind::disc: {
        const glm::dvec3 r = q - p.p0;
        const glm::dvec3 radial = r - glm::dot(r, p.p1) * p.p1;
        const double rl = glm::length(radial);
        if (p.kind == NodeKind::disc && rl <= p.size) {
            closest = p.p0 + radial;
            if constexpr (kHessian) *hess_d2 = 2.0 * glm::outerProduct(p.p1, p.p1);
        } else if (rl > 1e-300) {
            closest = p.p0 + (p.size / rl) * radial;
            if constexpr (kHessian) {
                const glm::dvec3 u = radial / rl;
                const glm::dmat3 in_plane = glm::dmat3(1.0) - glm::outerProduct(p.p1, p.p1);
                *hess_d2 = glm::dmat3(2.0) - (2.0 * p.size / rl) * (in_plane - glm::outerProduct(u, u));
            }
        } else {
            // On the axis of a circle: every point of the ring is closest; the
            // squared distance |r|² + ring² has gradient 2r there. d² has a
            // cone point on the axis (no Hessian); 2 I is its radial average
            // plus the part along the axis, kept finite.
            grad_d2 = 2.0 * r;
            if constexpr (kHessian) *hess_d2 = glm::dmat3(2.0);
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
            if constexpr (kHessian) *hess_d2 = 2.0 * glm::outerProduct(p.normal, p.normal);
        } else {
            // Outside the parallelogram's projection: the closest point is on
            // one of its four edges.
            const glm::dvec3 u2 = 2.0 * p.p1, v2 = 2.0 * p.p2;
            const double iu = 1.0 / glm::dot(u2, u2), iv = 1.0 / glm::dot(v2, v2);
            const glm::dvec3 base = p.p0 - p.p1 - p.p2;
            const glm::dvec3 start[4] = {base, base + v2, base, base + u2};
            const glm::dvec3* dir[4] = {&u2, &u2, &v2, &v2};
            const double inv[4] = {iu, iu, iv, iv};
            double param[4];
            glm::dvec3 cand[4];
            for (int i = 0; i < 4; ++i) {
                param[i] = segment_parameter(start[i], *dir[i], inv[i], q);
                cand[i] = start[i] + std::clamp(param[i], 0.0, 1.0) * *dir[i];
            }
            int best_i = 0;
            double best = glm::dot(q - cand[0], q - cand[0]);
            for (int i = 1; i < 4; ++i) {
                const double d2 = glm::dot(q - cand[i], q - cand[i]);
                if (d2 < best) { best = d2; best_i = i; }
            }
            closest = cand[best_i];
            if constexpr (kHessian) *hess_d2 = segment_distance2_hessian(*dir[best_i], inv[best_i], param[best_i]);
        }
        break;
    }
    default:
        closest = p.p0;
        if constexpr (kHessian) *hess_d2 = glm::dmat3(2.0);
        break;
    }
    const glm::dvec3 d = q - closest;
    grad_d2 = 2.0 * d;
    return glm::dot(d, d);
}

/// @brief Kernel value, its gradient with respect to q and, when kHessian,
/// its Hessian: with t = 1 − d²/R², ∇f = −3 w t²/R² ∇d² and
/// H_f = −3 w t²/R² H_d² + 6 w t/R⁴ ∇d² ∇d²ᵀ.
template <bool kHessian>
inline double primitive_kernel(const CompiledPrimitive& p, const glm::dvec3& q, glm::dvec3& grad,
                               [[maybe_unused]] glm::dmat3* hess) {
    if (p.kind == NodeKind::point) {  // the common case, kept branch-light
        const glm::dvec3 d = q - p.p0;
        const double d2 = glm::dot(d, d);
        if (d2 >= p.r2) {
            grad = glm::dvec3(0.0);
            if constexpr (kHessian) *hess = glm::dmat3(0.0);
            return 0.0;
        }
        const double t = 1.0 - d2 * p.inv_r2;
        const double s = -6.0 * p.weight * t * t * p.inv_r2;
        grad = s * d;
        if constexpr (kHessian)
            *hess = glm::dmat3(s) + (24.0 * p.weight * t * p.inv_r2 * p.inv_r2) * glm::outerProduct(d, d);
        return p.weight * t * t * t;
    }
    glm::dvec3 g_d2;
    glm::dmat3 h_d2;
    const double d2 = skeleton_distance2<kHessian>(p, q, g_d2, &h_d2);
    if (d2 >= p.r2) {
        grad = glm::dvec3(0.0);
        if constexpr (kHessian) *hess = glm::dmat3(0.0);
        return 0.0;
    }
    const double t = 1.0 - d2 * p.inv_r2;
    const double s = -3.0 * p.weight * t * t * p.inv_r2;
    grad = s * g_d2;
    if constexpr (kHessian)
        *hess = s * h_d2 + (6.0 * p.weight * t * p.inv_r2 * p.inv_r2) * glm::outerProduct(g_d2, g_d2);
    return p.weight * t * t * t;
}

/// Kernel value; the gradient (with respect to q) is written to grad.
inline double primitive_value(const CompiledPrimitive& p, const glm::dvec3& q, glm::dvec3& grad) {
    return primitive_kernel<false>(p, q, grad, nullptr);
}

/// Kernel value, gradient and Hessian (with respect to q).
inline double primitive_value(const CompiledPrimitive& p, const glm::dvec3& q, glm::dvec3& grad, glm::dmat3& hess) {
    return primitive_kernel<true>(p, q, grad, &hess);
}

/// Conservative support bounds of a primitive (the region where f may be non-zero).
Box primitive_support(NodeKind kind, const PrimitiveParams& params);

}  // namespace smarticles::field::detail
