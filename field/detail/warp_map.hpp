#pragma once
// Warps and transforms (SPEC §2.2, BlobTree warps [WGG99]). A warp node
// evaluates its child at the inverse-warped point q = W⁻¹(p); the gradient
// follows by the chain rule, ∇_p f = Jᵀ ∇_q f with J = ∂q/∂p, which every
// inverse map below returns analytically, and so does the Hessian,
// H_p f = Jᵀ H_q f J + Σ_i ∂f/∂q_i · ∂²q_i/∂p², with the second derivatives
// of each inverse map in closed form.
//
//   transform  p = translate + scale · Rz Ry Rx · q   (rotate_deg in x, y, z order)
//   twist      rotation about `axis` by angle rate · q_axis
//   taper      the two other coordinates scaled by s = 1 + rate · q_axis
//              (clamped below at kMinTaperScale; the loader rejects models
//              whose child bounds reach the clamp, so it never shapes a surface)
//   bend       the `axis` line bent into a circular arc of curvature `rate`,
//              towards the next axis cyclically (x→y, y→z, z→x); the loader
//              rejects models whose child bounds leave the arc's valid range
//              (|rate · q_axis| < π, 1 − rate · q_next > 0)

#include "field/blob_tree.hpp"

#include <glm/glm.hpp>

namespace smarticles::field::detail {

inline constexpr double kMinTaperScale = 0.05;

/// A warp ready for evaluation.
struct CompiledWarp {
    NodeKind kind = NodeKind::transform;
    int a = 2, b = 0, c = 1;  ///< axis and the two following axes, cyclically
    double rate = 0.0;
    glm::dmat3 inv_linear{1.0};  ///< transform: Rᵀ / scale
    glm::dvec3 translate{0.0};
    glm::dmat3 forward_linear{1.0};  ///< transform: scale · R
};

CompiledWarp compile_warp(NodeKind kind, const WarpParams& params);

/// q = W⁻¹(p) and J = ∂q/∂p.
void inverse_warp(const CompiledWarp& w, const glm::dvec3& p, glm::dvec3& q, glm::dmat3& jacobian);

/// @brief q = W⁻¹(p), J = ∂q/∂p and the second derivatives of the inverse
/// map: second[i] is the (symmetric) Hessian ∂²q_i/∂p² of component i.
/// @return false when W⁻¹ is affine here (every second[i] is zero: a
/// transform, a straight bend, a taper at its clamp), so that the caller may
/// skip the second-order terms of the chain rule.
bool inverse_warp(const CompiledWarp& w, const glm::dvec3& p, glm::dvec3& q, glm::dmat3& jacobian,
                  glm::dmat3 (&second)[3]);

/// Forward map p = W(q) (for bounds and tests).
glm::dvec3 forward_warp(const CompiledWarp& w, const glm::dvec3& q);

/// Bounds of W(child) for a child box; exact or slightly conservative.
Box warp_bounds(const CompiledWarp& w, const Box& child);

/// @brief A run of nested transforms as one affine map over the bounds of
/// the node below the run. Boxing once through the composed map keeps the
/// bounds of a deep chain tight (a box per level grows with every rotation)
/// and costs one step per node when built bottom-up.
struct TransformRun {
    glm::dmat3 linear{1.0};
    glm::dvec3 translate{0.0};
    Box base;  ///< bounds of the first node below the run, in its frame

    /// The run of transform `w` over a child with bounds `child`: `w` alone,
    /// or `w` composed with the child's own run when the child is a transform.
    static TransformRun over(const CompiledWarp& w, const Box& child, const TransformRun* child_run);
    /// Bounds of the run's image of its base.
    [[nodiscard]] Box bounds() const;
};

/// Empty string when W is well defined over the child's bounds, otherwise
/// what is wrong (for the loader's message).
std::string warp_domain_problem(const CompiledWarp& w, const Box& child);

}  // namespace smarticles::field::detail
