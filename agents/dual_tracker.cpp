#include "agents/dual_tracker.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace smarticles::agents {

namespace {
/// How far a side's gradient may turn in one step of the team.
constexpr double kMaxSideTurn = std::numbers::pi / 6.0;  // 30°
}  // namespace

// A straddle point of each part, κ from a point on the feature, in the part's
// own tangent plane and perpendicular to the feature (D = ∇f_l × ∇f_r), on
// the side away from the other part: the groove between two parts pulls a
// point moved any other way onto the crease itself.
DualTracker::Team DualTracker::place(field::Evaluator& ev, const glm::dvec3& at, const glm::dvec3& g_left,
                                     const glm::dvec3& g_right, double kappa) const {
    Team team;
    team.left = step_off(ev, at, g_left, g_right, kappa, s_.surface_steps);
    team.right = step_off(ev, at, g_right, g_left, kappa, s_.surface_steps);
    team.feature = correct_to_surface(ev, at, s_.surface_steps);
    return team;
}

std::optional<DualTracker::Team> DualTracker::first_straddle(field::Evaluator& ev, const glm::dvec3& seed,
                                                             std::mt19937_64& rng) const {
    const SurfacePoint c = correct_to_surface(ev, seed, s_.surface_steps);
    glm::dvec3 t1, t2;
    tangent_basis(c.gradient, t1, t2);
    const double phase = std::uniform_real_distribution<double>(0.0, std::numbers::pi / 8.0)(rng);
    // Probes on growing circles around the seed; the pair of probes whose
    // gradients differ most straddles the discontinuity.
    for (double radius : {straddle_distance(), 2.0 * straddle_distance(), 4.0 * straddle_distance()}) {
        constexpr int kProbes = 8;
        SurfacePoint probe[kProbes];
        field::Sample raw[kProbes];
        for (int k = 0; k < kProbes; ++k) {
            const double a = phase + 2.0 * std::numbers::pi * k / kProbes;
            const glm::dvec3 q = c.position + radius * (std::cos(a) * t1 + std::sin(a) * t2);
            raw[k] = ev.sample(q);
            probe[k] = correct_to_surface(ev, q, s_.surface_steps);
        }
        int bi = 0, bj = 0;
        double best = 0.0;
        auto settled = [&](const SurfacePoint& p) { return std::abs(p.value - ev.field().iso()) <= 1e-6; };
        for (int i = 0; i < kProbes; ++i)
            for (int j = i + 1; j < kProbes; ++j) {
                if (!settled(probe[i]) || !settled(probe[j])) continue;
                const double a = gradient_angle(probe[i].gradient, probe[j].gradient);
                if (a > best) { best = a; bi = i; bj = j; }
            }
        if (best > s_.confirm_angle)
            if (auto d = find_discontinuity(ev, probe[bi], probe[bj], s_.confirm_angle, s_.precision, s_.surface_steps))
                return Team{probe[bi], probe[bj], d->point};
        // In a groove the probes that cross the crease come back onto it,
        // not onto the other part; where they started, inside the other
        // part, its gradient shows.
        int other = -1;
        double widest = s_.confirm_angle;
        for (int k = 0; k < kProbes; ++k) {
            const double a = gradient_angle(raw[k].gradient, c.gradient);
            if (raw[k].value > ev.field().iso() && a > widest) { widest = a; other = k; }
        }
        if (other < 0) continue;
        const Team t = place(ev, c.position, c.gradient, raw[other].gradient, radius);
        if (auto d = find_discontinuity(ev, t.left, t.right, s_.confirm_angle, s_.precision, s_.surface_steps))
            return Team{t.left, t.right, d->point};
        spdlog::debug("dual tracker: no discontinuity between probes at radius {} (angle {})", radius, best);
    }
    spdlog::debug("dual tracker: no straddle around ({}, {}, {}), |f - iso| = {}", seed.x, seed.y, seed.z,
                  std::abs(c.value - ev.field().iso()));
    return std::nullopt;
}

void DualTracker::identify_silhouette(Smarticle& sm, const SurfacePoint& a, const SurfacePoint& b) const {
    const double sa = glm::dot(unit_or_zero(a.gradient), camera_.view_vector(a.position));
    const double sb = glm::dot(unit_or_zero(b.gradient), camera_.view_vector(b.position));
    if ((sa < 0.0) != (sb < 0.0) && !straddles(a.gradient, b.gradient, s_.step_straddle_angle)) {
        const double t = sa / (sa - sb);
        sm.identify({a.position + t * (b.position - a.position), FeatureKind::silhouette});
    }
}

Termination DualTracker::walk(Smarticle& left, Smarticle& right, Team team, glm::dvec3 dir,
                              std::vector<SurfacePoint>& out) const {
    field::Evaluator& ev = left.evaluator();
    // Near a junction the straddle points meet the third surface before the
    // feature does: the team closes in (κ and the step shrink together) and
    // goes on, down to a sixteenth of its size, before it gives up.
    double scale = 1.0;
    auto surface = [&](const glm::dvec3& p) { return correct_to_surface(ev, p, s_.surface_steps); };
    while (true) {
        const double kappa = scale * straddle_distance();
        // Eq 5.14, normalised and oriented like the previous step.
        glm::dvec3 d = unit_or_zero(glm::cross(team.left.gradient, team.right.gradient));
        if (glm::dot(d, dir) < 0.0) d = -d;
        Proposal prop;
        prop.converged = false;
        Team next = team;
        // The step halves where the feature turns fast (the straddle points
        // would leave it on the outside of the bend) or is lost.
        for (double step = scale * s_.step, tries = 0; tries < 5 && !prop.converged && glm::dot(d, d) > 0.0;
             step *= 0.5, ++tries) {
            next = team;
            const SurfacePoint from_left = next.left, from_right = next.right;
            next.left = surface(from_left.position + step * d);
            next.right = surface(from_right.position + step * d);
            // Crossing correction: a side that crossed the feature (its
            // gradient now resembles the other side's) goes back across it
            // along the line between the straddle points.
            const glm::dvec3 across = from_left.position - from_right.position;
            auto crossed = [](const SurfacePoint& moved, const SurfacePoint& own, const SurfacePoint& other) {
                return gradient_angle(moved.gradient, other.gradient) < gradient_angle(moved.gradient, own.gradient);
            };
            for (int k = 0; k < 2 && crossed(next.left, from_left, from_right); ++k)
                next.left = surface(next.left.position + across);
            for (int k = 0; k < 2 && crossed(next.right, from_right, from_left); ++k)
                next.right = surface(next.right.position - across);
            // Racetrack correction: right into the plane through left ⟂ D.
            next.right = surface(next.right.position - glm::dot(next.right.position - next.left.position, d) * d);
            auto f = find_discontinuity(ev, next.left, next.right, s_.confirm_angle, s_.precision, s_.surface_steps);
            if (!f) {
                // The sides fell onto one part (a groove): place them again
                // around the predicted feature point.
                next = place(ev, team.feature.position + step * d, team.left.gradient, team.right.gradient, kappa);
                f = find_discontinuity(ev, next.left, next.right, s_.confirm_angle, s_.precision, s_.surface_steps);
            }
            if (!f) continue;
            next.feature = f->point;
            // Straddle corrector W (eq 5.15), then back to the surface (eq 5.16).
            const Team before = next;
            for (SurfacePoint* side : {&next.left, &next.right}) {
                const glm::dvec3 to_f = next.feature.position - side->position;
                const double l = glm::length(to_f);
                if (l > 0.0) *side = surface(side->position + (to_f / l) * (l - kappa));
            }
            if (!straddles(next.left.gradient, next.right.gradient, s_.confirm_angle)) {
                next = place(ev, next.feature.position, before.left.gradient, before.right.gradient, kappa);
                next.feature = f->point;
            }
            // The same two parts still meet there: where a third part comes
            // close, a side may land on it and the team would follow the
            // crease it shares with that part.
            const bool same_parts = gradient_angle(f->left.gradient, team.left.gradient) <= kMaxSideTurn &&
                                    gradient_angle(f->right.gradient, team.right.gradient) <= kMaxSideTurn;
            prop.converged = same_parts && glm::length(next.feature.position - team.feature.position) <= 3.0 * step;
            prop.point = next.feature;
        }
        if (!prop.converged) {
            if (scale <= 1.0 / 16.0) return Termination::feature_ended;
            scale *= 0.25;
            for (SurfacePoint* side : {&team.left, &team.right}) {
                const glm::dvec3 to_side = side->position - team.feature.position;
                const double l = glm::length(to_side);
                if (l > 0.0) *side = surface(team.feature.position + (scale * straddle_distance() / l) * to_side);
            }
            continue;
        }
        // The left smarticle decides for the team; the right one follows
        // (communicate: it knows where its mate is).
        const Situation sit = left.sense(prop);
        const auto [action, why] = left.decide(sit, prop);
        if (why == Termination::looped) out.push_back(next.feature);  // the last point before the start
        if (action != Action::move) return why;
        left.move(next.left);
        right.move(next.right);
        identify_silhouette(left, team.left, next.left);
        identify_silhouette(right, team.right, next.right);
        out.push_back(next.feature);
        dir = d;
        team = next;
    }
}

TraceOutcome DualTracker::trace(Smarticle& left, Smarticle& right, const glm::dvec3& seed,
                                std::mt19937_64& rng) const {
    TraceOutcome out;
    field::Evaluator& ev = left.evaluator();
    const auto team = first_straddle(ev, seed, rng);
    if (!team) {
        out.forward = out.backward = Termination::lost;
        return out;
    }
    left.start(team->left);
    right.start(team->right);
    left.mate = &right;
    right.mate = &left;
    const glm::dvec3 d0 = unit_or_zero(glm::cross(team->left.gradient, team->right.gradient));
    std::vector<SurfacePoint> fwd, bwd;
    out.forward = walk(left, right, *team, d0, fwd);
    if (out.forward == Termination::looped) {
        out.closed = true;
    } else {
        left.jump(team->left);
        right.jump(team->right);
        out.backward = walk(left, right, *team, -d0, bwd);
    }
    left.stop();
    right.stop();
    // Where the crease ended (a junction, most often), the creases that
    // meet it there are feature points for other teams.
    if (out.forward == Termination::feature_ended)
        identify_branches(left, fwd.empty() ? team->feature : fwd.back());
    if (out.backward == Termination::feature_ended)
        identify_branches(left, bwd.empty() ? team->feature : bwd.back());
    out.points.assign(bwd.rbegin(), bwd.rend());
    out.points.push_back(team->feature);
    out.points.insert(out.points.end(), fwd.begin(), fwd.end());
    return out;
}

void DualTracker::identify_branches(Smarticle& sm, const SurfacePoint& end) const {
    field::Evaluator& ev = sm.evaluator();
    glm::dvec3 t1, t2;
    tangent_basis(end.gradient, t1, t2);
    constexpr int kProbes = 16;
    SurfacePoint ring[kProbes];
    for (int k = 0; k < kProbes; ++k) {
        const double a = 2.0 * std::numbers::pi * k / kProbes;
        ring[k] = correct_to_surface(ev, end.position + s_.step * (std::cos(a) * t1 + std::sin(a) * t2), s_.surface_steps);
    }
    const double iso = ev.field().iso();
    for (int k = 0; k < kProbes; ++k) {
        const SurfacePoint &a = ring[k], &b = ring[(k + 1) % kProbes];
        if (std::abs(a.value - iso) > 1e-6 || std::abs(b.value - iso) > 1e-6) continue;
        if (!straddles(a.gradient, b.gradient, s_.crease_angle)) continue;
        if (const auto d = find_discontinuity(ev, a, b, s_.confirm_angle, s_.precision, s_.surface_steps))
            sm.identify({d->point.position, FeatureKind::crease});
    }
}

}  // namespace smarticles::agents
