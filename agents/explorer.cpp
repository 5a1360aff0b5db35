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
    sm.notice({a.position + t * (b.position - a.position), FeatureKind::curvature});
}

namespace {

// Path following on the horizontal plane through the start (§5.4.3), a
// given length each way.
class ExploreBehaviour final : public Behaviour {
public:
    ExploreBehaviour(const Explorer& explorer, double length)
        : e_(explorer), s_(explorer.settings()), length_(length), step_(0.5 * explorer.settings().step) {}

    std::optional<SurfacePoint> begin(Team& team, const glm::dvec3& start) override {
        field::Evaluator& ev = team.evaluator();
        const SurfacePoint s0 = correct_to_surface(ev, start, s_.surface_steps, 1e-12, &hessian_);
        if (std::abs(s0.value - ev.field().iso()) > 1e-6) return std::nullopt;  // not near the surface
        // An explorer samples where no path went: it crosses lines and its
        // own path freely, and stops where paths sampled before.
        Criteria& c = team[0].criteria;
        c.traced_radius = 0.0;
        c.loop_radius = 0.0;
        c.stop_in_sampled = true;
        team[0].start(s0);
        s0_ = p_ = s0;
        start_hessian_ = hessian_;
        return s0;
    }
    void turn(Team& team) override {
        team[0].jump(s0_);
        p_ = s0_;
        hessian_ = start_hessian_;
        prev_ = glm::dvec3(0.0);
        walked_ = 0.0;
        sign_ = -1.0;
    }
    Proposal propose(Team& team, std::size_t) override {
        Proposal prop;
        if (walked_ >= length_) {
            prop.ended = Termination::done;
            return prop;
        }
        field::Evaluator& ev = team.evaluator();
        const glm::dvec3 up(0.0, 1.0, 0.0);
        d_ = unit_or_zero(glm::cross(p_.gradient, up));  // contour of the horizontal plane
        if (glm::dot(d_, d_) == 0.0) {
            prop.ended = Termination::lost;
            return prop;
        }
        if (glm::dot(prev_, prev_) > 0.0 ? glm::dot(d_, prev_) < 0.0 : sign_ < 0.0) d_ = -d_;
        // A second-order prediction: the step along the tangent, and off it
        // along the normal by what the curvature there bends the surface,
        // h = −s² dᵀHd / (2|∇f|) (from f(p + s d + h n) = iso to second
        // order), so that the correction starts closer to the surface.
        const double g = glm::length(p_.gradient);
        const double bend = g > 0.0 ? -step_ * step_ * glm::dot(d_, hessian_ * d_) / (2.0 * g * g) : 0.0;
        glm::dvec3 x = p_.position + step_ * d_ + bend * p_.gradient;
        x.y = s0_.position.y;
        prop.point = prop.line_point = correct_to_surface(ev, x, s_.surface_steps, 1e-9, &next_hessian_);
        // A step must go somewhere: in a groove the correction can fall back
        // onto the crease point it started from, step after step, and the
        // walk would never lengthen.
        const double moved = glm::length(prop.point.position - p_.position);
        prop.converged = std::abs(prop.point.value - ev.field().iso()) < 1e-6 && moved < 3.0 * step_ &&
                         moved > 0.1 * step_;
        return prop;
    }
    void moved(Team& team, std::span<const Proposal> props) override {
        const SurfacePoint& q = props[0].point;
        Smarticle& sm = team[0];
        // Feature points along the path (§5.6). Where the normal at q is
        // what the curvature at both ends predicts, the surface bends
        // smoothly: no discontinuity is looked for (as the silhouette
        // tracer does).
        if (straddles(p_.gradient, q.gradient, s_.step_straddle_angle) &&
            !turns_smoothly(p_, hessian_, q, next_hessian_, 0.5 * s_.confirm_angle)) {
            if (auto c = locate_crease(team.evaluator(), p_, q, s_))
                sm.notice({c->point.position, FeatureKind::crease, crease_parts(c->left, c->right)});
        } else {
            const field::Camera& cam = e_.camera();
            const double a = glm::dot(unit_or_zero(p_.gradient), cam.view_vector(p_.position));
            const double b = glm::dot(unit_or_zero(q.gradient), cam.view_vector(q.position));
            if ((a < 0.0) != (b < 0.0))
                sm.notice({p_.position + (a / (a - b)) * (q.position - p_.position), FeatureKind::silhouette,
                           common_part(p_, q)});
        }
        e_.identify_curvature(sm);
        walked_ += glm::length(q.position - p_.position);
        prev_ = d_;
        p_ = q;
        hessian_ = next_hessian_;
    }

private:
    const Explorer e_;
    const TraceSettings& s_;
    double length_, step_;
    SurfacePoint s0_, p_;
    glm::dmat3 start_hessian_{0.0}, hessian_{0.0}, next_hessian_{0.0};  // the Hessians at s0_, p_ and the proposal
    glm::dvec3 prev_{0.0}, d_{0.0};
    double walked_ = 0.0;
    double sign_ = 1.0;
};

}  // namespace

std::unique_ptr<Behaviour> Explorer::behaviour(double length) const {
    return std::make_unique<ExploreBehaviour>(*this, length);
}

void Explorer::explore(Smarticle& sm, const glm::dvec3& start, double length) const {
    ExploreBehaviour b(*this, length);
    Team team({&sm});
    run_team(team, b, start);
}

}  // namespace smarticles::agents
