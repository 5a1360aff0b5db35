#pragma once
// Tracing the zero set of a scalar on the surface with a predictor–corrector
// walk: silhouettes (n·V = 0; §2.4.1 eqs 2.20–2.25, §5.7.2) and curvature
// sign changes (mean curvature H = 0).
//
// Silhouettes: the curve where f = iso meets h = ∇f·(x − eye) = 0 (zero
// where n·V is). Predictor: a step of κ_step along its exact tangent
// ∇f × ∇h (∇h from the closed-form Hessian; eq 2.21's U = ∇f × V only
// where no tangent is known); corrector: Newton's method on both equations (the
// least step onto both linearisations), one evaluation per iteration. Eq
// 2.21's U is perpendicular to the curve at the cusps of a drawn outline.
// Curvature lines: predictor the direction of the last step (the first from
// the tangential gradient of H); correctors the surface corrector (Newton
// steps p ← p − (f − iso)∇f/|∇f|²) and the feature corrector of eq 2.24,
// which moves along U × ∇f; its length comes from a secant on the scalar,
// so its sign always pulls towards the zero set.
// The walk stops at a crease (the straddle function between two steps),
// when it closes a loop (back at its start), when it meets a line traced
// before (the fine spatial grid), when the correctors lose the feature, or
// at the step limit. A path that does not loop is traced both ways from its
// seed.

#include "agents/behaviour.hpp"

#include <optional>

namespace smarticles::agents {

enum class ZeroSet { silhouette, mean_curvature };

class ContourTracer {
public:
    ContourTracer(ZeroSet set, const field::Camera& camera, const TraceSettings& settings)
        : set_(set), camera_(camera), s_(settings) {}

    [[nodiscard]] ZeroSet set() const { return set_; }
    /// The scalar whose zero set is traced, at a surface point.
    double scalar(field::Evaluator& ev, const SurfacePoint& p) const;

    /// Moves p onto the surface and the zero set (`dir`: the feature's
    /// direction, or zero to take the predictor's). A silhouette also gives
    /// its exact tangent there, if asked, and fails beyond `reach` from p
    /// (if positive), and the field's Hessian there (from its last
    /// evaluation), if asked; other zero sets leave `hessian` alone.
    std::optional<SurfacePoint> snap(field::Evaluator& ev, const glm::dvec3& p, glm::dvec3 dir,
                                     glm::dvec3* tangent = nullptr, double reach = 0.0,
                                     glm::dmat3* hessian = nullptr) const;

    /// Whether a point of a curvature line (running along `along`) lies on a
    /// real sign change of H: half a step to either side across it, H has
    /// opposite signs and |H| at least `fraction` of the flat curvature
    /// (always true for silhouettes).
    bool curved(field::Evaluator& ev, const SurfacePoint& p, const glm::dvec3& along, double fraction) const;

    /// The predictor's direction at p, oriented like `previous`.
    glm::dvec3 predictor(field::Evaluator& ev, const SurfacePoint& p, const glm::dvec3& previous) const;

    /// Traces from a seed near the feature with one smarticle, through the
    /// smarticle's loop (run_team); its history records every sample.
    TraceOutcome trace(Smarticle& smarticle, const glm::dvec3& seed) const;

    /// The behaviour of one task.
    std::unique_ptr<Behaviour> behaviour() const;

private:
    /// The silhouette's two equations at x, f = iso and h = ∇f·w = 0 (w the
    /// vector from the eye to x, or the viewing direction of an orthographic
    /// camera; h is zero where n·V is), with their gradients ∇f and
    /// ∇h = H w (+ ∇f for a perspective camera), from the closed-form
    /// Hessian: one evaluation.
    struct Contour {
        SurfacePoint point;
        double h = 0.0;
        glm::dvec3 h_gradient{0.0};
        glm::dmat3 hessian{0.0};
    };
    Contour contour(field::Evaluator& ev, const glm::dvec3& x) const;
    /// Newton's method on both equations at once (the least step onto both
    /// linearisations, at most a step long): quadratic, one evaluation per
    /// iteration. The tangent is ∇f × ∇h. Fails when it goes further than
    /// `reach` (if positive) from x.
    std::optional<SurfacePoint> snap_silhouette(field::Evaluator& ev, glm::dvec3 x, glm::dvec3* tangent,
                                                double reach, glm::dmat3* hessian) const;

    ZeroSet set_;
    const field::Camera& camera_;
    const TraceSettings& s_;
};

}  // namespace smarticles::agents
