#include "agents/surface_probe.hpp"

#include <algorithm>
#include <cmath>

namespace smarticles::agents {

SurfacePoint correct_to_surface(field::Evaluator& ev, glm::dvec3 p, int steps, double tolerance) {
    const double iso = ev.field().iso();
    field::Sample s = ev.sample(p);
    for (int i = 0; i < steps && std::abs(s.value - iso) >= tolerance; ++i) {
        const double g2 = glm::dot(s.gradient, s.gradient);
        if (!(g2 > 0.0)) break;
        p -= ((s.value - iso) / g2) * s.gradient;
        s = ev.sample(p);
    }
    return {p, s.value, s.gradient};
}

void tangent_basis(const glm::dvec3& g, glm::dvec3& t1, glm::dvec3& t2) {
    const glm::dvec3 n = unit_or_zero(g);
    const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    t1 = unit_or_zero(glm::cross(n, helper));
    t2 = glm::cross(n, t1);
}

double gradient_angle(const glm::dvec3& a, const glm::dvec3& b) {
    const double la = glm::length(a), lb = glm::length(b);
    if (!(la > 0.0) || !(lb > 0.0)) return 0.0;
    return std::acos(std::clamp(glm::dot(a, b) / (la * lb), -1.0, 1.0));
}

std::optional<Discontinuity> find_discontinuity(field::Evaluator& ev, const SurfacePoint& a0, const SurfacePoint& b0,
                                                double confirm_angle, double precision, int surface_steps,
                                                int max_steps) {
    SurfacePoint a = a0, b = b0;
    const double initial = glm::length(b.position - a.position);
    for (int i = 0; i < max_steps && glm::length(b.position - a.position) > precision; ++i) {
        const SurfacePoint m = correct_to_surface(ev, 0.5 * (a.position + b.position), surface_steps);
        (gradient_angle(m.gradient, a.gradient) < gradient_angle(m.gradient, b.gradient) ? a : b) = m;
        // Over a smooth part the bracket's angle shrinks with it; once below
        // the confirmation angle no discontinuity can be inside.
        if (gradient_angle(a.gradient, b.gradient) < confirm_angle) return std::nullopt;
    }
    // A bracket that did not shrink (the corrected midpoints jump between
    // parts of the surface) confirms nothing.
    if (glm::length(b.position - a.position) > std::max(precision, initial / 64.0)) return std::nullopt;
    if (gradient_angle(a.gradient, b.gradient) < confirm_angle) return std::nullopt;
    Discontinuity d;
    // Newton may not settle right on the discontinuity (each side's gradient
    // points elsewhere): then the nearer-converged end of the bracket, which
    // is within `precision` of it, stands for the point.
    const double iso = ev.field().iso();
    d.point = correct_to_surface(ev, 0.5 * (a.position + b.position), surface_steps);
    for (const SurfacePoint* end : {&a, &b})
        if (std::abs(end->value - iso) < std::abs(d.point.value - iso)) d.point = *end;
    if (std::abs(d.point.value - iso) > 1e-8) return std::nullopt;  // no point on the surface to stand for it
    d.left = a;
    d.right = b;
    return d;
}

}  // namespace smarticles::agents
