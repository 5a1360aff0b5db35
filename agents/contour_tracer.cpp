#include "agents/contour_tracer.hpp"

#include <algorithm>
#include <cmath>

namespace smarticles::agents {

double ContourTracer::scalar(field::Evaluator& ev, const SurfacePoint& p) const {
    if (set_ == ZeroSet::silhouette) return glm::dot(unit_or_zero(p.gradient), camera_.view_vector(p.position));
    // Made dimensionless by the step, so that one tolerance serves both.
    return ev.curvature(p.position).mean * s_.step;
}

glm::dvec3 ContourTracer::predictor(field::Evaluator& ev, const SurfacePoint& p, const glm::dvec3& previous) const {
    glm::dvec3 d;
    if (set_ == ZeroSet::silhouette) {
        d = unit_or_zero(glm::cross(p.gradient, camera_.view_vector(p.position)));  // eq 2.21
    } else if (glm::dot(previous, previous) > 0.0) {
        const glm::dvec3 n = unit_or_zero(p.gradient);
        d = unit_or_zero(previous - glm::dot(previous, n) * n);
    } else {
        // Along the zero set: perpendicular to H's tangential gradient.
        glm::dvec3 t1, t2;
        tangent_basis(p.gradient, t1, t2);
        const double eta = 0.1 * s_.step;
        const double h0 = scalar(ev, p);
        const double h1 = scalar(ev, correct_to_surface(ev, p.position + eta * t1, s_.surface_steps));
        const double h2 = scalar(ev, correct_to_surface(ev, p.position + eta * t2, s_.surface_steps));
        d = unit_or_zero(glm::cross(p.gradient, (h1 - h0) * t1 + (h2 - h0) * t2));
    }
    if (glm::dot(d, previous) < 0.0) d = -d;
    return d;
}

std::optional<SurfacePoint> ContourTracer::snap(field::Evaluator& ev, const glm::dvec3& x, glm::dvec3 dir) const {
    SurfacePoint q = correct_to_surface(ev, x, s_.surface_steps);
    if (glm::dot(dir, dir) == 0.0) dir = predictor(ev, q, glm::dvec3(0.0));
    double s = scalar(ev, q);
    for (int it = 0; it < s_.corrector_steps && std::abs(s) >= s_.zero_tolerance; ++it) {
        // Eq 2.24's direction U × ∇f, its length from a secant on the scalar.
        const glm::dvec3 w = unit_or_zero(glm::cross(dir, q.gradient));
        if (glm::dot(w, w) == 0.0) return std::nullopt;
        const double eta = 0.05 * s_.step;
        const SurfacePoint probe = correct_to_surface(ev, q.position + eta * w, s_.surface_steps);
        const double ds = (scalar(ev, probe) - s) / eta;
        // A zero set worth tracing is crossed, not grazed: over a flat part
        // (H = 0 up to rounding) the scalar hardly changes across a step.
        const double min_change = set_ == ZeroSet::silhouette ? 1e-9 : 1e-3;
        if (!(std::abs(ds) * s_.step > min_change)) return std::nullopt;
        const double t = std::clamp(-s / ds, -s_.step, s_.step);
        q = correct_to_surface(ev, q.position + t * w, s_.surface_steps);
        s = scalar(ev, q);
        if (set_ == ZeroSet::silhouette) dir = predictor(ev, q, dir);
    }
    const double iso = ev.field().iso();
    if (std::abs(s) > 100.0 * s_.zero_tolerance || std::abs(q.value - iso) > 1e-9) return std::nullopt;
    return q;
}

Termination ContourTracer::walk(Smarticle& sm, const SurfacePoint& start, glm::dvec3 dir,
                                std::vector<SurfacePoint>& out) const {
    field::Evaluator& ev = sm.evaluator();
    SurfacePoint p = start;
    while (true) {
        const glm::dvec3 d = predictor(ev, p, dir);
        Proposal prop;
        // The step halves where the surface turns fast (smooth but with a
        // wide angle between the two gradients) or the correctors fail.
        for (double step = s_.step, tries = 0; tries < 4; step *= 0.5, ++tries) {
            std::optional<SurfacePoint> q;
            if (glm::dot(d, d) > 0.0) q = snap(ev, p.position + step * d, d);
            // A corrector that jumped far (to another part of the surface) lost the feature.
            prop.converged = q && glm::length(q->position - p.position) <= 3.0 * step;
            prop.crease = false;
            if (!prop.converged) continue;
            prop.point = *q;
            if (straddles(p.gradient, q->gradient, s_.step_straddle_angle)) {
                // identify feature point: where the path met a discontinuity, if it is one.
                if (auto c = find_discontinuity(ev, p, *q, s_.confirm_angle, s_.precision, s_.surface_steps)) {
                    if (tries == 0) sm.identify({c->point.position, FeatureKind::crease});
                    prop.crease = true;
                    continue;  // a shorter step may still reach closer to the crease
                }
            }
            if (gradient_angle(p.gradient, q->gradient) <= 0.25) break;
        }
        const Situation sit = sm.sense(prop);
        const auto [action, why] = sm.decide(sit, prop);
        if (why == Termination::looped) out.push_back(prop.point);  // the last point before the start
        if (action != Action::move) return why;
        sm.move(prop.point);
        out.push_back(prop.point);
        dir = set_ == ZeroSet::silhouette ? d : unit_or_zero(prop.point.position - p.position);
        p = prop.point;
    }
}

TraceOutcome ContourTracer::trace(Smarticle& sm, const glm::dvec3& seed) const {
    TraceOutcome out;
    field::Evaluator& ev = sm.evaluator();
    const auto s0 = snap(ev, seed, glm::dvec3(0.0));
    if (!s0) {
        out.forward = out.backward = Termination::lost;
        return out;
    }
    sm.start(*s0);
    const glm::dvec3 d0 = predictor(ev, *s0, glm::dvec3(0.0));
    std::vector<SurfacePoint> fwd, bwd;
    out.forward = walk(sm, *s0, d0, fwd);
    if (out.forward == Termination::looped) {
        out.closed = true;
    } else {
        sm.jump(*s0);
        out.backward = walk(sm, *s0, -d0, bwd);
    }
    sm.stop();
    out.points.assign(bwd.rbegin(), bwd.rend());
    out.points.push_back(*s0);
    out.points.insert(out.points.end(), fwd.begin(), fwd.end());
    return out;
}

}  // namespace smarticles::agents
