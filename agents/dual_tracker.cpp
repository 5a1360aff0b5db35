#include "agents/dual_tracker.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <numbers>

namespace smarticles::agents {

namespace {
/// How far a side's gradient may turn in one step of the team.
constexpr double kMaxSideTurn = std::numbers::pi / 6.0;  // 30°
/// |f − iso| at which a side's surface correction stops.
constexpr double kSideTolerance = 1e-9;
}  // namespace

// A straddle point of each part, κ from a point on the feature, in the part's
// own tangent plane and perpendicular to the feature (D = ∇f_l × ∇f_r), on
// the side where the part is the surface (away from the other part in a
// groove, towards it at an edge): a point moved any other way is pulled onto
// the crease itself.
DualTracker::Sides DualTracker::place(field::Evaluator& ev, const glm::dvec3& at, const glm::dvec3& g_left,
                                     const glm::dvec3& g_right, double kappa, Junction junction) const {
    Sides team;
    team.left = step_off(ev, at, g_left, g_right, kappa, s_.surface_steps, junction);
    team.right = step_off(ev, at, g_right, g_left, kappa, s_.surface_steps, junction);
    team.junction = junction;
    return team;
}

std::optional<DualTracker::Sides> DualTracker::first_straddle(field::Evaluator& ev, const glm::dvec3& seed,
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
            probe[k] = correct_to_surface(ev, q, raw[k], s_.surface_steps);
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
            if (auto d = locate_or_bisect(ev, probe[bi], probe[bj], Junction::groove))
                return Sides{probe[bi], probe[bj], d->point,
                             junction_at(ev, d->point.position, d->left.gradient, d->right.gradient,
                                         0.1 * straddle_distance())};
        // The probes that cross the crease come back onto it, not onto the
        // other part (in a groove from inside the other part, at an edge
        // from outside it); where they started, the other part's gradient
        // shows.
        // Inside the other part first (a groove), then outside it (an edge).
        int other = -1;
        Junction j = Junction::groove;
        for (const Junction kind : {Junction::groove, Junction::edge}) {
            double widest = s_.confirm_angle;
            for (int k = 0; k < kProbes; ++k) {
                const double a = gradient_angle(raw[k].gradient, c.gradient);
                if ((raw[k].value > ev.field().iso()) == (kind == Junction::groove) && a > widest) {
                    widest = a;
                    other = k;
                }
            }
            j = kind;
            if (other >= 0) break;
        }
        if (other < 0) continue;
        const Sides t = place(ev, c.position, c.gradient, raw[other].gradient, radius, j);
        if (auto d = locate_or_bisect(ev, t.left, t.right, j))
            return Sides{t.left, t.right, d->point, j};
        spdlog::debug("dual tracker: no discontinuity between probes at radius {} (angle {})", radius, best);
    }
    spdlog::debug("dual tracker: no straddle around ({}, {}, {}), |f - iso| = {}", seed.x, seed.y, seed.z,
                  std::abs(c.value - ev.field().iso()));
    return std::nullopt;
}

namespace {

// How fast a part's gradient turns between two of its samples, relative to
// its length: the curvature of its level sets there, near enough.
double curvature_between(const SurfacePoint& p, const SurfacePoint& q) {
    const double apart = glm::length(q.position - p.position);
    const double g = glm::length(q.gradient);
    if (!(apart > 0.0) || !(g > 0.0)) return 0.0;
    return glm::length(q.gradient - p.gradient) / (apart * g);
}

}  // namespace

std::optional<Discontinuity> DualTracker::locate(field::Evaluator& ev, const SurfacePoint& left,
                                                const SurfacePoint& right, Junction junction, bool* smooth) const {
    if (smooth) *smooth = false;
    constexpr int kIterations = 8;
    const double iso = ev.field().iso();
    const double bracket = glm::length(right.position - left.position);
    if (!(bracket > 0.0)) return std::nullopt;
    const glm::dvec3 mid = 0.5 * (left.position + right.position);
    SurfacePoint a = left, b = right, a_before = left, b_before = right;
    glm::dvec3 x = mid;
    double moved = bracket;
    bool both = true;  // the last samples were one of each part
    bool settled = false;
    for (int it = 0; it < kIterations; ++it) {
        const glm::dvec3 &ga = a.gradient, &gb = b.gradient;
        const auto step = least_step(ga, iso - a.value - glm::dot(ga, x - a.position), gb,
                                     iso - b.value - glm::dot(gb, x - b.position));
        if (!step) return std::nullopt;  // the parts' planes parallel: no crease to find
        x += *step;
        moved = glm::length(*step);
        // Left the bracket (in a deep groove the crease is further from the
        // sides' chord than they are from each other, but not further than
        // the sides keep from it): another crease, or none.
        if (glm::length(x - mid) > std::max(bracket, 2.0 * straddle_distance())) return std::nullopt;
        // The error the planes' own linearisation leaves at x: a plane
        // sampled d away is off by ½ k d², k the part's curvature measured
        // between its last two samples, and the crease by that over the sine
        // of the angle the planes meet at.
        double error = moved;
        if (it > 0 && both) {
            const double d = std::max(glm::length(x - a.position), glm::length(x - b.position));
            const double k = std::max(curvature_between(a_before, a), curvature_between(b_before, b));
            const double sine = std::max(std::sin(gradient_angle(ga, gb)), 0.05);
            error = std::min(error, 0.5 * k * d * d / sine);
        }
        // Settled: the step, or four times the error left, within a tenth
        // of the precision.
        settled = moved <= 0.1 * s_.precision || 4.0 * error <= 0.1 * s_.precision;
        if (settled) break;
        // Fresh samples of both parts as far beside x as x may still be
        // from the crease, so that each part's plane is its own there: twice
        // that error (twice the step just taken, at first). With the step
        // alone, the samples lag one iteration behind the error and Newton
        // converges at order √2.
        const double h = std::max(std::min(2.0 * error, 0.25 * bracket), s_.precision);
        a_before = a;
        b_before = b;
        // Not corrected to the surface (0 steps): the linearisation of a
        // part's own field is what the next iteration needs.
        SurfacePoint na = step_off(ev, x, ga, gb, h, 0, junction);
        SurfacePoint nb = step_off(ev, x, gb, ga, h, 0, junction);
        // Off the surface the other part may be the larger beside the
        // crease: a sample is the part's it is on (part_of), whichever side
        // it was taken on. A part with no fresh sample keeps its last
        // plane; one that is neither part's (near a corner a third part
        // takes over a little further on) ends the search.
        auto part_of = [&](const SurfacePoint& n) { return agents::part_of(n, left, right, kMaxSideTurn); };
        int pa = part_of(na), pb = part_of(nb);
        // Both on one part: the other part's sample again, further out on
        // its side (past where the first part still dominates).
        for (double far = 4.0 * h; pa == pb && pa >= 0 && far <= 16.0 * h; far *= 4.0) {
            if (pa == 1) pa = part_of(na = step_off(ev, x, ga, gb, far, 0, junction));
            else pb = part_of(nb = step_off(ev, x, gb, ga, far, 0, junction));
        }
        if (pa < 0 || pb < 0) return std::nullopt;
        both = pa != pb;
        if (pa == 0) a = na;
        else if (pb == 0) a = nb;
        if (pb == 1) b = nb;
        else if (pa == 1) b = na;
    }
    // Converged on planes of both parts from samples beside x (not on one
    // part's plane and another's from further back).
    if (!settled || !both) return std::nullopt;
    if (gradient_angle(a.gradient, b.gradient) < s_.confirm_angle) {  // smooth after all
        if (smooth) *smooth = true;
        return std::nullopt;
    }
    field::Sample at = ev.sample(x);
    // The planes' meeting point is off the surface by their linearisation
    // error (samples up to 16 h out on a tight part): a Newton step or two
    // along the gradient puts it on, moving it far less than the precision.
    for (int k = 0; k < 2 && std::abs(at.value - iso) > 1e-8; ++k) {
        const double g2 = glm::dot(at.gradient, at.gradient);
        const glm::dvec3 onto = (iso - at.value) / g2 * at.gradient;
        if (!(g2 > 0.0) || glm::length(onto) > 0.1 * s_.precision) return std::nullopt;
        x += onto;
        at = ev.sample(x);
    }
    if (std::abs(at.value - iso) > 1e-8) return std::nullopt;
    return Discontinuity{SurfacePoint::at(x, at), a, b};
}

std::optional<Discontinuity> DualTracker::locate_or_bisect(field::Evaluator& ev, const SurfacePoint& left,
                                                          const SurfacePoint& right, Junction junction) const {
    if (straddles(left.gradient, right.gradient, s_.confirm_angle)) {
        bool smooth = false;
        if (auto f = locate(ev, left, right, junction, &smooth)) return f;
        if (smooth) return std::nullopt;
    }
    return locate_crease(ev, left, right, s_);
}

void DualTracker::identify_silhouette(Smarticle& sm, const SurfacePoint& a, const SurfacePoint& b,
                                      const SurfacePoint& other) const {
    const double sa = glm::dot(unit_or_zero(a.gradient), camera_.view_vector(a.position));
    const double sb = glm::dot(unit_or_zero(b.gradient), camera_.view_vector(b.position));
    if ((sa < 0.0) == (sb < 0.0) || a.part != b.part) return;
    const bool one_surface = a.part != other.part || !straddles(a.gradient, b.gradient, s_.step_straddle_angle);
    if (one_surface) {
        const double t = sa / (sa - sb);
        sm.notice({a.position + t * (b.position - a.position), FeatureKind::silhouette, common_part(a, b)});
    }
}

namespace {

// The team of two either side of the discontinuity. Each member proposes
// its own step along D (eq 5.14) from the step's start; settle() applies
// the corrections that need both (crossing, racetrack, the feature point
// between them, W), or shortens the step, or closes in.
class DualBehaviour final : public Behaviour {
public:
    DualBehaviour(const DualTracker& tracker, std::uint64_t seed)
        : t_(tracker), s_(tracker.settings()), rng_(seed) {}

    std::optional<SurfacePoint> begin(Team& team, const glm::dvec3& seed) override {
        const auto sides = t_.first_straddle(team.evaluator(), seed, rng_);
        if (!sides) return std::nullopt;
        // The left smarticle decides for the team; the right one follows
        // (it knows where its mate is) and has no criteria of its own.
        team[1].criteria = Criteria{};
        team[1].criteria.max_steps = std::numeric_limits<std::size_t>::max();
        team[0].start(sides->left);
        team[1].start(sides->right);
        start_ = *sides;
        d0_ = unit_or_zero(glm::cross(sides->left.gradient, sides->right.gradient));
        reset(d0_);
        return on_both(sides->feature, sides->left, sides->right);
    }
    void turn(Team& team) override {
        team[0].jump(start_.left);
        team[1].jump(start_.right);
        reset(-d0_);
    }
    Proposal propose(Team& team, std::size_t member) override {
        if (member == 0) {
            d_ = unit_or_zero(glm::cross(sides_.left.gradient, sides_.right.gradient));
            if (glm::dot(d_, dir_) < 0.0) d_ = -d_;
        }
        const double step = scale_ * s_.step * std::ldexp(1.0, -tries_);
        const SurfacePoint& from = member == 0 ? sides_.left : sides_.right;
        Proposal p;
        if (junction_) {  // the path ends: nowhere to go
            p.point = from;
            return p;
        }
        p.point = surface(team, from.position + step * d_);
        return p;
    }
    Settled settle(Team& team, std::span<Proposal> props) override {
        field::Evaluator& ev = team.evaluator();
        if (junction_) {
            // The last step reached the junction: the crease ends there.
            props[0].ended = Termination::feature_ended;
            return Settled::lost;
        }
        const double kappa = scale_ * t_.straddle_distance();
        const double step = scale_ * s_.step * std::ldexp(1.0, -tries_);
        bool converged = false;
        DualTracker::Sides next = sides_;
        // A side that landed on a third part (part_of): the crease ends
        // ahead, where the three parts meet.
        std::optional<SurfacePoint> third;
        auto on_third = [&](const SurfacePoint& moved) {
            return part_of(moved, sides_.left, sides_.right, kMaxSideTurn) < 0;
        };
        if (glm::dot(d_, d_) > 0.0) {
            next.left = props[0].point;
            next.right = props[1].point;
            t_.cross_back(ev, sides_.left, sides_.right, next.left, next.right);
            // Racetrack correction: right into the plane through left ⟂ D
            // (a sample there: its plane is what the crease search needs).
            next.right =
                sampled(team, next.right.position - glm::dot(next.right.position - next.left.position, d_) * d_);
            if (on_third(next.left)) third = next.left;
            else if (on_third(next.right)) third = next.right;
            // Sides that still straddle the crease, each on its own part,
            // locate it between them (sides on one part would only locate
            // the intersection of two of its tangent planes, or bisect
            // nothing).
            std::optional<Discontinuity> f;
            const bool own_parts = part_of(next.left, sides_.left, sides_.right, std::numbers::pi) == 0 &&
                                   part_of(next.right, sides_.left, sides_.right, std::numbers::pi) == 1;
            if (!third && own_parts && straddles(next.left.gradient, next.right.gradient, s_.confirm_angle))
                f = t_.locate_or_bisect(ev, next.left, next.right, sides_.junction);
            if (!f && !third) {
                // The sides fell onto one part (a groove): place them again
                // around the predicted feature point.
                next = t_.place(ev, sides_.feature.position + step * d_, sides_.left.gradient, sides_.right.gradient, kappa,
                                sides_.junction);
                f = t_.locate_or_bisect(ev, next.left, next.right, sides_.junction);
            }
            if (f) {
                next.feature = f->point;
                // Straddle corrector W (eq 5.15). The sides go back onto the
                // surface (eq 5.16) with the next step's proposals from them,
                // each corrected anyway, not here too: a side's sample where W
                // put it gives the gradients the step needs (the feature's
                // direction, the straddle, the parts). Off the surface there
                // by 5 % of κ on average (at most about κ, where W moved a side
                // several κ) on a union of 150 balls, the heart and the locomotive.
                const DualTracker::Sides before = next;
                for (SurfacePoint* side : {&next.left, &next.right}) {
                    const glm::dvec3 to_f = next.feature.position - side->position;
                    const double l = glm::length(to_f);
                    if (l > 0.0) *side = sampled(team, side->position + (to_f / l) * (l - kappa));
                }
                if (!straddles(next.left.gradient, next.right.gradient, s_.confirm_angle)) {
                    next = t_.place(ev, next.feature.position, before.left.gradient, before.right.gradient, kappa,
                                    sides_.junction);
                    next.feature = f->point;
                }
                // The same two parts still meet there: where a third part
                // comes close, a side may land on it and the team would
                // follow the crease it shares with that part.
                if (on_third(f->left)) third = f->left;
                else if (on_third(f->right)) third = f->right;
                const bool same_parts = on_part(f->left, sides_.left, sides_.right, kMaxSideTurn) &&
                                        on_part(f->right, sides_.right, sides_.left, kMaxSideTurn);
                // ... and the feature point went forward (at a corner, the
                // crease found between the sides may be the one behind).
                const glm::dvec3 advance = next.feature.position - sides_.feature.position;
                converged = same_parts && glm::length(advance) <= 3.0 * step && glm::dot(advance, d_) > 0.25 * step;
            }
        }
        if (converged) {
            props[0].point = next.left;
            props[1].point = next.right;
            props[0].line_point = props[1].line_point = on_both(next.feature, next.left, next.right);
            next_ = next;
            return Settled::ok;
        }
        // A side met a third part: the crease ends where the three meet, if
        // that is within reach ahead; else the team closes in as below.
        if (third && end_at_junction(ev, *third, props)) return Settled::ok;
        // The step halves where the feature turns fast (the straddle points
        // would leave it on the outside of the bend) or is lost; only twice
        // where a side met a third part and no junction lies ahead (a
        // shorter step would put it there again where the third part runs
        // beside the crease closer than κ).
        if (++tries_ < (third ? 3 : 5) && glm::dot(d_, d_) > 0.0) return Settled::retry;
        // Near a junction the straddle points meet the third surface before
        // the feature does: the team closes in (κ and the step shrink
        // together) and goes on, down to a sixteenth of its size, before it
        // gives up.
        tries_ = 0;
        if (scale_ <= 1.0 / 16.0) {
            props[0].ended = Termination::feature_ended;
            return Settled::lost;
        }
        scale_ *= 0.25;
        for (SurfacePoint* side : {&sides_.left, &sides_.right}) {
            const glm::dvec3 to_side = side->position - sides_.feature.position;
            const double l = glm::length(to_side);
            if (l > 0.0) *side = surface(team, sides_.feature.position + (scale_ * t_.straddle_distance() / l) * to_side);
        }
        return Settled::retry;
    }
    void moved(Team& team, std::span<const Proposal>) override {
        t_.identify_silhouette(team[0], sides_.left, next_.left, sides_.right);
        t_.identify_silhouette(team[1], sides_.right, next_.right, sides_.left);
        dir_ = d_;
        sides_ = next_;
        tries_ = 0;
        end_ = next_.feature;
    }
    void finish(Team& team, Termination why) override {
        // Where the crease ended (a junction, most often), the creases that
        // meet it there are feature points for other teams.
        if (why == Termination::feature_ended) {
            if (junction_) t_.notice_branches(team[0], end_, junction_->parts, sides_.junction);
            else t_.identify_branches(team[0], end_);
        }
    }

private:
    // Where a side met a third part: the junction of the three within reach
    // ahead (triple_junction) is the crease's last point, and the members
    // move beside it; the next settle() ends the path. The creases the third
    // part shares with the two are noticed in finish().
    bool end_at_junction(field::Evaluator& ev, const SurfacePoint& third, std::span<Proposal> props) {
        const SurfacePoint parts[3] = {sides_.left, sides_.right, third};
        const double reach = 2.0 * scale_ * s_.step;
        const auto j = triple_junction(ev, parts, sides_.junction, reach, scale_ * t_.straddle_distance(), s_.precision,
                                       kMaxSideTurn);
        if (!j) return false;
        const glm::dvec3 ahead = j->point.position - sides_.feature.position;
        if (glm::dot(ahead, d_) <= 0.0 || glm::length(ahead) > reach) return false;
        // The members move beside the junction (silhouettes that cross
        // either side on the way are noticed in moved()).
        props[0].point = j->parts[0];
        props[1].point = j->parts[1];
        props[0].line_point = props[1].line_point = on_both(j->point, j->parts[0], j->parts[1]);
        next_ = {j->parts[0], j->parts[1], j->point, sides_.junction};
        junction_ = Junction3{{j->parts[0], j->parts[1], j->parts[2]}};
        return true;
    }

    void reset(const glm::dvec3& dir) {
        sides_ = start_;
        dir_ = dir;
        scale_ = 1.0;
        tries_ = 0;
        end_ = start_.feature;
        junction_.reset();
    }
    // The sides only lend their planes and gradients to the search for the
    // crease point, which locate() puts on the surface to 1e-8 itself: a
    // side settles at kSideTolerance, a Newton step short of 1e-12.
    SurfacePoint surface(Team& team, const glm::dvec3& p) const {
        return correct_to_surface(team.evaluator(), p, s_.surface_steps, kSideTolerance);
    }
    // A side moved a little off the surface (racetrack, W): the field's
    // sample where it is, one evaluation; a correction would take three or
    // four, and the next proposal from it is corrected anyway.
    static SurfacePoint sampled(Team& team, const glm::dvec3& p) {
        return SurfacePoint::at(p, team.evaluator().sample(p));
    }
    // A point of the crease line: on both sides' parts.
    static SurfacePoint on_both(SurfacePoint p, const SurfacePoint& left, const SurfacePoint& right) {
        p.part = left.part;
        p.other_part = right.part;
        return p;
    }

    const DualTracker t_;
    const TraceSettings& s_;
    std::mt19937_64 rng_;
    DualTracker::Sides start_, sides_, next_;
    SurfacePoint end_;
    glm::dvec3 d0_{0.0}, dir_{0.0}, d_{0.0};
    double scale_ = 1.0;
    int tries_ = 0;
    /// The three parts' samples beside the junction where the crease ended.
    struct Junction3 {
        SurfacePoint parts[3];
    };
    std::optional<Junction3> junction_;
};

}  // namespace

std::unique_ptr<Behaviour> DualTracker::behaviour(std::uint64_t seed) const {
    return std::make_unique<DualBehaviour>(*this, seed);
}

TraceOutcome DualTracker::trace(Smarticle& left, Smarticle& right, const glm::dvec3& seed,
                                std::mt19937_64& rng) const {
    DualBehaviour b(*this, rng());
    Team team({&left, &right});
    return run_team(team, b, seed);
}

void DualTracker::cross_back(field::Evaluator& ev, const SurfacePoint& from_left, const SurfacePoint& from_right,
                             SurfacePoint& left, SurfacePoint& right) const {
    const glm::dvec3 across = from_left.position - from_right.position;
    auto crossed = [](const SurfacePoint& moved, const SurfacePoint& own, const SurfacePoint& other) {
        return part_of(moved, own, other, std::numbers::pi) == 1;
    };
    for (int k = 0; k < 2 && crossed(left, from_left, from_right); ++k)
        left = correct_to_surface(ev, left.position + across, s_.surface_steps);
    for (int k = 0; k < 2 && crossed(right, from_right, from_left); ++k)
        right = correct_to_surface(ev, right.position - across, s_.surface_steps);
}

void DualTracker::notice_branches(Smarticle& sm, const SurfacePoint& junction, const SurfacePoint (&parts)[3],
                                  Junction kind) const {
    // The crease of parts k and 2 leaves the junction along g_k × g_2, on
    // the side where the remaining part o is not the surface: outside it in
    // a groove (∇f_o·dir < 0), inside it at an edge.
    for (int k = 0; k < 2; ++k) {
        glm::dvec3 dir = unit_or_zero(glm::cross(parts[k].gradient, parts[2].gradient));
        const bool into_other = glm::dot(dir, parts[1 - k].gradient) > 0.0;
        if (into_other == (kind == Junction::groove)) dir = -dir;
        if (glm::dot(dir, dir) > 0.0)
            sm.notice({junction.position + s_.step * dir, FeatureKind::crease, crease_parts(parts[k], parts[2])});
    }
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
        if (const auto d = locate_crease(ev, a, b, s_))
            sm.notice({d->point.position, FeatureKind::crease, crease_parts(d->left, d->right)});
    }
}

}  // namespace smarticles::agents
