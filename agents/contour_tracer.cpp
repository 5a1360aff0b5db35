#include "agents/contour_tracer.hpp"

#include <algorithm>
#include <cmath>

namespace smarticles::agents {

double ContourTracer::scalar(field::Evaluator& ev, const SurfacePoint& p) const {
    if (set_ == ZeroSet::silhouette) return glm::dot(unit_or_zero(p.gradient), camera_.view_vector(p.position));
    // Made dimensionless by the step, so that one tolerance serves both.
    return ev.curvature(p.position).mean * s_.step;
}

bool ContourTracer::curved(field::Evaluator& ev, const SurfacePoint& p, const glm::dvec3& along,
                           double fraction) const {
    if (set_ != ZeroSet::mean_curvature || s_.flat_curvature <= 0.0) return true;
    const double e = fraction * s_.flat_curvature;
    // Half a step to either side, across the line on the surface.
    const glm::dvec3 across = unit_or_zero(glm::cross(along, p.gradient));
    if (glm::dot(across, across) == 0.0) return false;
    const double delta = 0.5 * s_.step;
    const double h1 = ev.curvature(correct_to_surface(ev, p.position + delta * across, s_.surface_steps).position).mean;
    const double h2 = ev.curvature(correct_to_surface(ev, p.position - delta * across, s_.surface_steps).position).mean;
    return (h1 < 0.0) != (h2 < 0.0) && std::min(std::abs(h1), std::abs(h2)) >= e;
}

ContourTracer::Contour ContourTracer::contour(field::Evaluator& ev, const glm::dvec3& x) const {
    Contour out;
    glm::dmat3& hessian = out.hessian;
    const field::Sample s = ev.sample(x, hessian);
    out.point = SurfacePoint::at(x, s);
    // h = ∇f·w, w = x − eye (or the viewing direction): zero where n·V is.
    const glm::dvec3 w = camera_.orthographic ? camera_.view_vector(x) : x - camera_.eye;
    out.h = glm::dot(s.gradient, w);
    out.h_gradient = hessian * w + (camera_.orthographic ? glm::dvec3(0.0) : s.gradient);
    return out;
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

std::optional<SurfacePoint> ContourTracer::snap_silhouette(field::Evaluator& ev, glm::dvec3 x, glm::dvec3* tangent,
                                                           double reach, glm::dmat3* hessian) const {
    const double iso = ev.field().iso();
    const glm::dvec3 start = x;
    for (int it = 0; it <= s_.corrector_steps + s_.surface_steps; ++it) {
        if (reach > 0.0 && glm::length(x - start) > reach) return std::nullopt;
        const Contour c = contour(ev, x);
        const glm::dvec3 &g1 = c.point.gradient, &g2 = c.h_gradient;
        const double r1 = c.point.value - iso;
        // The least step onto both linearised equations; none where the two
        // normals are parallel: the silhouette is not a regular curve here
        // (or the gradient vanishes).
        auto step = least_step(g1, -r1, g2, -c.h);
        if (!step) return std::nullopt;
        if (std::abs(r1) < 1e-12 && std::abs(scalar(ev, c.point)) < s_.zero_tolerance) {
            if (tangent) *tangent = unit_or_zero(glm::cross(g1, g2));
            if (hessian) *hessian = c.hessian;
            return c.point;
        }
        const double length = glm::length(*step);
        if (length > s_.step) *step *= s_.step / length;
        x += *step;
    }
    return std::nullopt;
}

std::optional<SurfacePoint> ContourTracer::snap(field::Evaluator& ev, const glm::dvec3& x, glm::dvec3 dir,
                                                glm::dvec3* tangent, double reach, glm::dmat3* hessian) const {
    if (set_ == ZeroSet::silhouette) return snap_silhouette(ev, x, tangent, reach, hessian);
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

namespace {

// One smarticle on the zero set: the predictor–corrector step is its
// proposal.
class ContourBehaviour final : public Behaviour {
public:
    ContourBehaviour(const ContourTracer& tracer, const TraceSettings& s) : t_(tracer), s_(s) {}

    std::optional<SurfacePoint> begin(Team& team, const glm::dvec3& seed) override {
        field::Evaluator& ev = team.evaluator();
        glm::dvec3 tangent(0.0);
        const auto s0 = t_.snap(ev, seed, glm::dvec3(0.0), &tangent, s_.seed_reach, &start_hessian_);
        if (!s0) return std::nullopt;
        if (!t_.curved(ev, *s0, t_.predictor(ev, *s0, glm::dvec3(0.0)), 1.0))
            return std::nullopt;  // H = 0 on a flat part, not a sign change
        team[0].start(*s0);
        first_ = true;
        at_arc_end_ = has_prev_ = false;
        first_try_ = 0;
        start_ = p_ = *s0;
        start_tangent_ = tangent_ = tangent;
        hessian_ = start_hessian_;
        d0_ = dir_ = direction(ev, glm::dvec3(0.0));
        return s0;
    }
    void turn(Team& team) override {
        first_ = true;
        at_arc_end_ = has_prev_ = false;
        first_try_ = 0;
        team[0].jump(start_);
        p_ = start_;
        tangent_ = start_tangent_;
        hessian_ = start_hessian_;
        dir_ = -d0_;
    }
    Proposal propose(Team& team, std::size_t) override {
        field::Evaluator& ev = team.evaluator();
        const glm::dvec3 d = direction(ev, dir_);
        d_ = d;
        Proposal prop;
        if (at_arc_end_) {  // the arc's farthest point, found last step
            at_arc_end_ = false;
            prop.point = prop.line_point = p_;
            prop.converged = prop.crease = true;
            return prop;
        }
        // The discontinuity a longer try met, located once: a shorter step
        // whose end resembles its far side crosses it too.
        std::optional<Discontinuity> met;
        bool came_back = false;  // a snap came back behind the last point
        // The step halves where the surface turns fast (smooth but with a
        // wide angle between the two gradients) or the correctors fail.
        // It starts at the length the last step was taken at where the
        // surface turned fast there (its curvature changes little from one
        // step to the next), and at twice that where it turned by less than
        // half the limit: a try that would turn too far is not made again
        // at every step (on a ball of radius 2.5 steps, every step's first).
        next_first_try_ = 0;
        for (int tries = first_try_; tries < 4; ++tries) {
            const double step = std::ldexp(s_.step, -tries);
            std::optional<SurfacePoint> q;
            if (glm::dot(d, d) > 0.0)
                q = t_.snap(ev, p_.position + step * d, d, &next_tangent_, 3.0 * step, &next_hessian_);
            // A corrector that jumped far (to another part of the surface) lost
            // the feature; a silhouette's Newton, from a prediction along the
            // exact tangent, moves less than the step unless it went to
            // another branch.
            const glm::dvec3 predicted = p_.position + step * d;
            prop.converged = q && glm::length(q->position - p_.position) <= 3.0 * step &&
                             (t_.set() != ZeroSet::silhouette || glm::length(q->position - predicted) <= step);
            // A silhouette's snap from a prediction beyond where it ends (a
            // crease cuts it, and past it the other part is the surface)
            // comes back to it close behind: a shorter step gets closer.
            if (prop.converged && t_.set() == ZeroSet::silhouette &&
                glm::dot(q->position - p_.position, d) < 0.1 * step) {
                prop.converged = false;
                came_back = true;
            }
            prop.crease = false;
            if (!prop.converged) continue;
            prop.point = *q;
            // A silhouette's snaps give the Hessian at both ends: where the
            // normal at q is what the curvature between them predicts, the
            // surface bends smoothly and no discontinuity is looked for.
            // A step onto another part (field::Sample::part) crossed where
            // the two meet, however shallow the crease.
            const bool other_part = q->part != p_.part;
            if (other_part || (straddles(p_.gradient, q->gradient, s_.step_straddle_angle) &&
                               !(t_.set() == ZeroSet::silhouette &&
                                 turns_smoothly(p_, hessian_, *q, next_hessian_, 0.5 * s_.confirm_angle)))) {
                // Where the path meets a discontinuity, if it is one, the
                // smarticle notices a crease point. It is located as the
                // crease team's first straddle is: bisection that closes in
                // with the two ends' tangent planes (25 evaluations a crease
                // met, against 58 by bisection alone, on a union of 150 balls).
                bool crossed = met && resembles(q->gradient, met->right.gradient, met->left.gradient);
                if (!crossed)
                    if (auto c = locate_crease(ev, p_, *q, s_)) {
                        if (tries == first_try_)
                            team[0].notice({c->point.position, FeatureKind::crease, crease_parts(c->left, c->right)});
                        met = c;
                        crossed = true;
                    }
                if (crossed || other_part) {
                    prop.crease = true;
                    continue;  // a shorter step may still reach closer to the crease
                }
            }
            if (const double turn = gradient_angle(p_.gradient, q->gradient); turn <= kMaxTurn) {
                next_first_try_ = turn <= 0.5 * kMaxTurn ? std::max(tries - 1, 0) : tries;
                break;
            }
        }
        // No try took a step along the silhouette: even the shortest met a
        // crease, came back behind the last point, or found no silhouette
        // (where a crease cuts it at a shallow angle, the snaps from beyond
        // it fail on the other part). The arc ends within the shortest try;
        // on a first step it may be shorter than any (a ball that shows
        // between two neighbours, its arc between their creases shorter
        // than a step). Bisecting between the last point and that try finds
        // the arc's farthest point on the last point's part: the path moves
        // there, and its next step ends it at the crease.
        if (t_.set() == ZeroSet::silhouette && (!prop.converged || prop.crease) && glm::dot(d, d) > 0.0)
            if (bool ends = false; auto far = arc_end(ev, d, std::ldexp(s_.step, -3), ends)) {
                prop.point = *far;
                prop.converged = true;
                prop.crease = false;
                came_back = false;
                at_arc_end_ = ends;
            }
        // Even the shortest step came back: the silhouette ends at the crease
        // just ahead.
        if (!prop.converged && came_back) {
            prop.point = p_;
            prop.converged = prop.crease = true;
        }
        if (prop.converged && !prop.crease && !t_.curved(ev, prop.point, d, s_.flat_hysteresis))
            prop.ended = Termination::feature_ended;  // the sign change fades into a flat part
        prop.line_point = prop.point;
        return prop;
    }
    void moved(Team&, std::span<const Proposal> props) override {
        first_ = false;
        first_try_ = next_first_try_;
        const SurfacePoint& q = props[0].point;
        has_prev_ = glm::dot(tangent_, tangent_) > 0.0;
        prev_position_ = p_.position;
        prev_tangent_ = tangent_;
        dir_ = t_.set() == ZeroSet::silhouette ? d_ : unit_or_zero(q.position - p_.position);
        p_ = q;
        tangent_ = next_tangent_;
        hessian_ = next_hessian_;
    }

private:
    // The farthest point of the silhouette along d, within `reach` of p_,
    // that is on p_'s part and smoothly reached: eight bisections of the
    // step's length (to 1/256 of `reach`); none where even the least fails.
    // `ends`: whether a try within the reach failed (the arc ends there).
    std::optional<SurfacePoint> arc_end(field::Evaluator& ev, const glm::dvec3& d, double reach, bool& ends) {
        double lo = 0.0, hi = reach;
        std::optional<SurfacePoint> best;
        // The path's bend (its curvature vector) from the last two points'
        // tangents: along a silhouette that a crease cuts at a shallow
        // angle, a prediction along the tangent alone passes so near the
        // crease that its snap lands on the other part short of the end.
        glm::dvec3 bend(0.0);
        if (const double l = glm::length(p_.position - prev_position_); has_prev_ && l > 0.0) {
            const glm::dvec3 from = glm::dot(prev_tangent_, d) < 0.0 ? -prev_tangent_ : prev_tangent_;
            bend = (d - from) / l;
        }
        glm::dvec3 tangent(0.0);
        glm::dmat3 hessian(0.0);
        for (int k = 0; k < 8; ++k) {
            const double mid = 0.5 * (lo + hi);
            const glm::dvec3 predicted = p_.position + mid * d + (0.5 * mid * mid) * bend;
            const auto q = t_.snap(ev, predicted, d, &tangent, 3.0 * mid, &hessian);
            const bool on_arc = q && q->part == p_.part && glm::length(q->position - predicted) <= mid &&
                                glm::dot(q->position - p_.position, d) >= 0.1 * mid &&
                                !straddles(p_.gradient, q->gradient, s_.step_straddle_angle);
            if (on_arc) {
                lo = mid;
                best = q;
                next_tangent_ = tangent;
                next_hessian_ = hessian;
            } else {
                hi = mid;
            }
        }
        ends = hi < reach;
        return best;
    }

    // Where the next step goes: a silhouette's exact tangent at p_ (from
    // its last snap), else the predictor's direction; oriented like `previous`.
    glm::dvec3 direction(field::Evaluator& ev, const glm::dvec3& previous) const {
        if (glm::dot(tangent_, tangent_) == 0.0) return t_.predictor(ev, p_, previous);
        return glm::dot(tangent_, previous) < 0.0 ? -tangent_ : tangent_;
    }

    const ContourTracer t_;
    const TraceSettings& s_;
    SurfacePoint start_, p_;
    bool first_ = true;  // no step taken yet in this direction
    bool at_arc_end_ = false;  // the last step went to its arc's farthest point
    bool has_prev_ = false;    // a step was taken with a tangent at its start: prev_*
    glm::dvec3 prev_position_{0.0}, prev_tangent_{0.0};
    /// The angle a step's normal may turn by before the step halves (rad).
    static constexpr double kMaxTurn = 0.25;
    int first_try_ = 0;       // the next step's first try is s_.step / 2^first_try_
    int next_first_try_ = 0;  // ... once the proposal is taken
    glm::dvec3 d0_{0.0}, dir_{0.0}, d_{0.0};
    glm::dvec3 start_tangent_{0.0}, tangent_{0.0}, next_tangent_{0.0};  // silhouettes' exact tangents
    glm::dmat3 start_hessian_{0.0}, hessian_{0.0}, next_hessian_{0.0};  // silhouettes' Hessians there
};

}  // namespace

std::unique_ptr<Behaviour> ContourTracer::behaviour() const { return std::make_unique<ContourBehaviour>(*this, s_); }

TraceOutcome ContourTracer::trace(Smarticle& sm, const glm::dvec3& seed) const {
    ContourBehaviour b(*this, s_);
    Team team({&sm});
    return run_team(team, b, seed);
}

}  // namespace smarticles::agents
