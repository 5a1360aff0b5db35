#include "agents/explorer.hpp"

#include <cmath>

namespace smarticles::agents {

// The mean curvature changes sign between the last two samples of the
// history (both taken on the surface, neither on a flat part): the zero is
// interpolated linearly between them.
void Explorer::identify_curvature(Smarticle& sm) const {
    const auto& h = sm.history();
    if (h.size() < 2) return;
    const blackboard::SamplePoint &a = h[h.size() - 2], &b = h.back();
    const double e = s_.flat_curvature;
    auto flat = [e](const blackboard::SamplePoint& s) {
        return std::abs(s.mean_curvature) < e && std::abs(s.gaussian_curvature) < e * e;
    };
    if ((a.mean_curvature < 0.0) == (b.mean_curvature < 0.0) || flat(a) || flat(b)) return;
    if (straddles(a.gradient, b.gradient, s_.step_straddle_angle)) return;  // across a crease, not a zero of H
    const double t = a.mean_curvature / (a.mean_curvature - b.mean_curvature);
    sm.identify({a.position + t * (b.position - a.position), FeatureKind::curvature});
}

void Explorer::explore(Smarticle& sm, const glm::dvec3& start, double length) const {
    field::Evaluator& ev = sm.evaluator();
    const glm::dvec3 up(0.0, 1.0, 0.0);
    const SurfacePoint s0 = correct_to_surface(ev, start, s_.surface_steps);
    if (std::abs(s0.value - ev.field().iso()) > 1e-6) return;  // not near the surface
    sm.start(s0);
    const double step = 0.5 * s_.step;
    for (const double sign : {1.0, -1.0}) {
        if (sign < 0.0) sm.jump(s0);
        SurfacePoint p = s0;
        glm::dvec3 prev(0.0);
        for (double walked = 0.0; walked < length;) {
            glm::dvec3 d = unit_or_zero(glm::cross(p.gradient, up));  // contour of the horizontal plane
            if (glm::dot(d, d) == 0.0) break;
            if (glm::dot(prev, prev) > 0.0 ? glm::dot(d, prev) < 0.0 : sign < 0.0) d = -d;
            glm::dvec3 x = p.position + step * d;
            x.y = s0.position.y;
            SurfacePoint q = correct_to_surface(ev, x, s_.surface_steps);
            Proposal prop;
            prop.point = q;
            prop.converged = std::abs(q.value - ev.field().iso()) < 1e-6 && glm::length(q.position - p.position) < 3.0 * step;
            const Situation sit = sm.sense(prop);
            const auto [action, why] = sm.decide(sit, prop);
            if (action != Action::move) break;
            // identify feature point along the path (§5.6).
            if (straddles(p.gradient, q.gradient, s_.step_straddle_angle)) {
                if (auto c = find_discontinuity(ev, p, q, s_.confirm_angle, s_.precision, s_.surface_steps))
                    sm.identify({c->point.position, FeatureKind::crease});
            } else {
                const double a = glm::dot(unit_or_zero(p.gradient), camera_.view_vector(p.position));
                const double b = glm::dot(unit_or_zero(q.gradient), camera_.view_vector(q.position));
                if ((a < 0.0) != (b < 0.0))
                    sm.identify({p.position + (a / (a - b)) * (q.position - p.position), FeatureKind::silhouette});
            }
            sm.move(q);
            identify_curvature(sm);
            walked += glm::length(q.position - p.position);
            prev = d;
            p = q;
        }
    }
    sm.stop();
}

}  // namespace smarticles::agents
