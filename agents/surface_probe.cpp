#include "agents/surface_probe.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace smarticles::agents {

namespace {

constexpr double kZigzagCosine = 0.7071067811865476;  // cos 45°
/// How much longer than the bracket the path through a groove's bottom may
/// be (a wedge of 3° between the walls gives 1 / sin 1.5° ≈ 38).
constexpr double kMaxDetour = 40.0;

// Newton for the crease line where two parts meet, f_a = f_b = iso, from p:
// each part is linearised where it was last sampled (point and gradient),
// and the point moves by the least step onto both planes,
//   p ← p + α∇f_a + β∇f_b   with   ∇f_k·(p − p_k) = iso − f(p_k).
// A new sample replaces the part whose gradient it resembles. It converges
// quadratically onto the crease; it stops when the step is below `length`.
// Returns the last sample, or nothing for parallel planes.
std::optional<SurfacePoint> crease_newton(field::Evaluator& ev, glm::dvec3 p, SurfacePoint a, SurfacePoint b,
                                          int steps, double length) {
    const double iso = ev.field().iso();
    std::optional<SurfacePoint> last;
    for (int i = 0; i < steps; ++i) {
        const auto step = least_step(a.gradient, iso - a.value - glm::dot(a.gradient, p - a.position), b.gradient,
                                     iso - b.value - glm::dot(b.gradient, p - b.position));
        if (!step) break;
        p += *step;
        const field::Sample s = ev.sample(p);
        last = SurfacePoint::at(p, s);
        if (glm::length(*step) <= length) break;
        (resembles(s.gradient, a.gradient, b.gradient) ? a : b) = *last;
    }
    return last;
}

/// Steps below this, relative to the field's size, end crease Newton.
double crease_length(const field::Evaluator& ev) { return 1e-12 * ev.field().bounds().diagonal(); }

}  // namespace

namespace {

SurfacePoint correct_from(field::Evaluator& ev, glm::dvec3 p, field::Sample s, int steps, double tolerance,
                          glm::dmat3* hessian) {
    const double iso = ev.field().iso();
    auto sample = [&](const glm::dvec3& x) { return hessian ? ev.sample(x, *hessian) : ev.sample(x); };
    for (int i = 0; i < steps && std::abs(s.value - iso) >= tolerance; ++i) {
        const double g2 = glm::dot(s.gradient, s.gradient);
        if (!(g2 > 0.0)) break;
        const SurfacePoint before = SurfacePoint::at(p, s);
        p -= ((s.value - iso) / g2) * s.gradient;
        s = sample(p);
        // In a concave crease (the groove where two blended parts meet)
        // Newton zigzags from one part into the other and closes in on the
        // crease only slowly: the gradient turns away and the residual
        // stays. The point on the surface there is on the crease.
        if (gradient_cosine(before.gradient, s.gradient) < kZigzagCosine &&
            std::abs(s.value - iso) > 0.5 * std::abs(before.value - iso)) {
            const auto c = crease_newton(ev, p, before, SurfacePoint::at(p, s), steps - i, crease_length(ev));
            if (c && std::abs(c->value - iso) < std::abs(s.value - iso)) {
                if (hessian) *hessian = glm::dmat3(0.0);
                return *c;
            }
            break;
        }
    }
    return SurfacePoint::at(p, s);
}

}  // namespace

SurfacePoint correct_to_surface(field::Evaluator& ev, glm::dvec3 p, int steps, double tolerance, glm::dmat3* hessian) {
    const field::Sample s = hessian ? ev.sample(p, *hessian) : ev.sample(p);
    return correct_from(ev, p, s, steps, tolerance, hessian);
}

SurfacePoint correct_to_surface(field::Evaluator& ev, const glm::dvec3& p, const field::Sample& at_p, int steps,
                                double tolerance) {
    return correct_from(ev, p, at_p, steps, tolerance, nullptr);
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

Junction junction_at(field::Evaluator& ev, const glm::dvec3& p, const glm::dvec3& ga, const glm::dvec3& gb,
                     double distance) {
    // In a's tangent plane, away from b's interior: a groove's part a goes
    // on there (the field's gradient is a's), an edge's part b takes over.
    glm::dvec3 t = unit_or_zero(glm::cross(glm::cross(ga, gb), ga));
    if (glm::dot(t, gb) > 0.0) t = -t;
    return resembles(ev.sample(p + distance * t).gradient, gb, ga) ? Junction::edge : Junction::groove;
}

SurfacePoint step_off(field::Evaluator& ev, const glm::dvec3& at, const glm::dvec3& own, const glm::dvec3& other,
                      double distance, int steps, Junction junction) {
    glm::dvec3 t = unit_or_zero(glm::cross(glm::cross(own, other), own));
    // The other part's gradient points into it: a groove's part is the
    // surface away from it, an edge's towards it. On the wrong side the
    // corrected point lands back on the crease.
    if ((glm::dot(t, other) > 0.0) == (junction == Junction::groove)) t = -t;
    return correct_to_surface(ev, at + distance * t, steps);
}

std::optional<TripleJunction> triple_junction(field::Evaluator& ev, const SurfacePoint (&parts)[3], Junction junction,
                                            double reach, double beside, double precision, double max_turn) {
    constexpr int kIterations = 8;
    const double iso = ev.field().iso();
    SurfacePoint s[3] = {parts[0], parts[1], parts[2]};
    const glm::dvec3 start = (parts[0].position + parts[1].position + parts[2].position) / 3.0;
    glm::dvec3 x = start;
    double moved = reach;
    for (int it = 0; it < kIterations; ++it) {
        // The three tangent planes g_k·(y − p_k) = iso − f_k meet at y.
        const glm::dmat3 rows = glm::transpose(glm::dmat3(s[0].gradient, s[1].gradient, s[2].gradient));
        const double scale = glm::length(s[0].gradient) * glm::length(s[1].gradient) * glm::length(s[2].gradient);
        if (!(std::abs(glm::determinant(rows)) > 1e-6 * scale)) return std::nullopt;
        glm::dvec3 r;
        for (int k = 0; k < 3; ++k) r[k] = iso - s[k].value + glm::dot(s[k].gradient, s[k].position);
        const glm::dvec3 y = glm::inverse(rows) * r;
        moved = glm::length(y - x);
        x = y;
        if (glm::length(x - start) > reach) return std::nullopt;
        if (moved <= 0.1 * precision) break;
        // The first samples as far out as the first step was long (nearer,
        // where the estimate is still off the junction, a sample lands on
        // another part); then a quarter of the last step: the planes' error
        // there (the parts' curvature times h²) shrinks fast enough for
        // Newton to settle in a few iterations (at the whole step it crept
        // on, a factor of two or three an iteration).
        // Where the estimate is still too far off for that (a blend's tight
        // parts: a sample a quarter step out lands on another part), the
        // iteration samples again at the whole step.
        const double whole = std::max(std::min(moved, beside), precision);
        SurfacePoint fresh[3];
        auto sample_parts = [&](double h) {
            for (int k = 0; k < 3; ++k) {
                const glm::dvec3 n = unit_or_zero(s[k].gradient);
                auto in_plane = [&](const glm::dvec3& g) { return unit_or_zero(g - glm::dot(g, n) * n); };
                // The other parts' gradients point into them.
                glm::dvec3 t = in_plane(s[(k + 1) % 3].gradient) + in_plane(s[(k + 2) % 3].gradient);
                if (junction == Junction::groove) t = -t;
                // Not corrected to the surface: the part's linearisation
                // where it is sampled is what the next estimate needs.
                const glm::dvec3 q = x + h * unit_or_zero(t);
                fresh[k] = SurfacePoint::at(q, ev.sample(q));
                if (gradient_angle(fresh[k].gradient, parts[k].gradient) > max_turn) return false;
            }
            return true;
        };
        const double quarter = std::max(std::min(0.25 * moved, beside), precision);
        if (!(it > 0 && sample_parts(quarter)) && !sample_parts(whole)) return std::nullopt;
        for (int k = 0; k < 3; ++k) s[k] = fresh[k];
    }
    if (moved > 0.1 * precision) return std::nullopt;
    const field::Sample at = ev.sample(x);
    if (std::abs(at.value - iso) > 1e-8) return std::nullopt;
    return TripleJunction{SurfacePoint::at(x, at), {s[0], s[1], s[2]}};
}

bool turns_smoothly(const SurfacePoint& p, const glm::dmat3& hp, const SurfacePoint& q, const glm::dmat3& hq,
                    double tolerance) {
    const glm::dvec3 chord = q.position - p.position;
    const double gp = glm::length(p.gradient), gq = glm::length(q.gradient);
    if (!(gp > 0.0 && gq > 0.0)) return false;
    const glm::dvec3 np = p.gradient / gp, nq = q.gradient / gq;
    auto turn = [&](const glm::dvec3& n, const glm::dmat3& h, double g) {
        const glm::dvec3 v = h * chord;
        return (v - glm::dot(v, n) * n) / g;
    };
    const glm::dvec3 predicted = np + 0.5 * (turn(np, hp, gp) + turn(nq, hq, gq));
    return gradient_cosine(predicted, nq) > std::cos(tolerance);
}

double bend_mismatch(const SurfacePoint& p, const glm::dmat3& hp, const SurfacePoint& q, const glm::dmat3& hq) {
    const glm::dvec3 chord = q.position - p.position;
    const double gp = glm::length(p.gradient), gq = glm::length(q.gradient);
    if (!(gp > 0.0 && gq > 0.0)) return std::numbers::pi;
    const glm::dvec3 np = p.gradient / gp, nq = q.gradient / gq;
    const glm::dvec3 axis = glm::cross(np, nq);
    const double angle = std::atan2(glm::length(axis), glm::dot(np, nq));
    // The normal's rotation rate along the chord's tangent at one end.
    auto rate = [&](const glm::dvec3& n, const glm::dmat3& h, double g) {
        const glm::dvec3 t = unit_or_zero(chord - glm::dot(chord, n) * n);
        const glm::dvec3 v = h * t;
        return glm::cross(n, (v - glm::dot(v, n) * n) / g);
    };
    const double half = 0.5 * angle;
    const double arc = glm::length(chord) * (half > 1e-6 ? half / std::sin(half) : 1.0);
    const glm::dvec3 predicted = 0.5 * arc * (rate(np, hp, gp) + rate(nq, hq, gq));
    const glm::dvec3 rotation = angle > 0.0 ? (angle / glm::length(axis)) * axis : glm::dvec3(0.0);
    return glm::length(rotation - predicted);
}

namespace {

/// The bracket, relative to the first, below which its ends' tangent
/// planes estimate the discontinuity better than the midpoint does.
constexpr double kPlanesBracket = 0.5;

// One round of the plane estimate: the two ends' tangent planes meet in a
// line near the discontinuity, and the point of that line nearest the
// bracket's midpoint estimates it, to the square of the bracket times the
// curvature. Two probes a twentieth of the bracket either side of it,
// corrected to the surface, replace the ends whose parts they are on when
// nearer the estimate (in a groove the estimate is at its bottom, deeper
// than the bracket is wide, and the walls' probes are farther apart than
// the bracket's ends but nearer the crease), so both parts are sampled
// next to the discontinuity and the bracket shrinks about tenfold a round
// where bisection halves it. False when the planes meet nowhere near or
// the bracket did not shrink by half: bisection goes on from there.
bool plane_round(field::Evaluator& ev, SurfacePoint& a, SurfacePoint& b, double precision, int surface_steps,
                 double tolerance) {
    constexpr double kProbe = 0.05;
    const double iso = ev.field().iso();
    const double before = glm::length(b.position - a.position);
    const glm::dvec3 mid = 0.5 * (a.position + b.position);
    const auto st = least_step(a.gradient, iso - a.value - glm::dot(a.gradient, mid - a.position), b.gradient,
                               iso - b.value - glm::dot(b.gradient, mid - b.position));
    if (!st) return false;
    const glm::dvec3 c = mid + *st;
    if (glm::length(c - a.position) + glm::length(c - b.position) > kMaxDetour * before) return false;
    const double offset = std::max(kProbe * before, 0.25 * precision);
    const SurfacePoint ends[2] = {a, b};
    for (const SurfacePoint& end : ends) {
        const glm::dvec3 towards = end.position - c;
        const double l = glm::length(towards);
        const glm::dvec3 x = l > 2.0 * offset ? c + (offset / l) * towards : 0.5 * (c + end.position);
        const SurfacePoint m = correct_to_surface(ev, x, surface_steps, tolerance);
        const bool on_a = resembles(m.gradient, ends[0].gradient, ends[1].gradient);
        SurfacePoint& side = on_a ? a : b;
        if (glm::length(m.position - c) < glm::length(side.position - c)) side = m;
    }
    return glm::length(b.position - a.position) <= 0.5 * before;
}

}  // namespace

std::optional<Discontinuity> find_discontinuity(field::Evaluator& ev, const SurfacePoint& a0, const SurfacePoint& b0,
                                                double confirm_angle, double precision, int surface_steps,
                                                int max_steps, bool planes) {
    SurfacePoint a = a0, b = b0;
    const double initial = glm::length(b.position - a.position);
    const double confirm_cosine = std::cos(confirm_angle);
    bool crawling = false;
    double arm = kPlanesBracket * initial;
    for (int i = 0; i < max_steps && glm::length(b.position - a.position) > precision; ++i) {
        const double before = glm::length(b.position - a.position);
        if (planes && before <= arm) {
            const double tolerance = std::max(1e-12, 1e-3 * before * glm::length(a.gradient));
            if (!plane_round(ev, a, b, precision, surface_steps, tolerance)) arm = kPlanesBracket * before;
            if (gradient_cosine(a.gradient, b.gradient) > confirm_cosine) return std::nullopt;
            continue;
        }
        glm::dvec3 mid = 0.5 * (a.position + b.position);
        // In a groove the chord's midpoint, corrected, lands next to an end
        // and the bracket shrinks by a few percent a step: there the
        // midpoint is taken along the path from a down to where the two
        // parts' tangent planes meet and up again to b (each plane fitted
        // where its end is, so the estimate improves as the bracket shrinks).
        if (crawling)
            if (const auto x = crease_newton(ev, mid, a, b, surface_steps, crease_length(ev))) {
                const double la = glm::length(x->position - a.position), lb = glm::length(b.position - x->position);
                if (la + lb <= kMaxDetour * before && la > 0.0 && lb > 0.0) {
                    const double half = 0.5 * (la + lb);
                    mid = half <= la ? a.position + (half / la) * (x->position - a.position)
                                     : x->position + ((half - la) / lb) * (b.position - x->position);
                }
            }
        // Which part the midpoint is on is all a step needs: it is corrected
        // to within a thousandth of the bracket (the point found at the end
        // is corrected fully).
        const double tolerance = std::max(1e-12, 1e-3 * before * glm::length(a.gradient));
        const SurfacePoint m = correct_to_surface(ev, mid, surface_steps, tolerance);
        (resembles(m.gradient, a.gradient, b.gradient) ? a : b) = m;
        // Over a smooth part the bracket's angle shrinks with it; once below
        // the confirmation angle no discontinuity can be inside.
        if (gradient_cosine(a.gradient, b.gradient) > confirm_cosine) return std::nullopt;
        crawling = glm::length(b.position - a.position) > 0.75 * before;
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
