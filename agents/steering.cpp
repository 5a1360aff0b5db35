#include "agents/steering.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace smarticles::agents {

using blackboard::StrokeDirection;

namespace {

/// A point counts as on the surface within this of the iso value.
constexpr double kOnSurface = 1e-6;
/// k1 − k2 below this fraction of the larger |k|: an umbilic, where the
/// principal directions mean nothing.
constexpr double kUmbilic = 1e-3;

glm::dvec3 truncate(const glm::dvec3& v, double max) {
    const double l = glm::length(v);
    return l > max ? v * (max / l) : v;
}

/// The principal directions are undefined at an umbilic and on a flat part.
bool umbilic(const field::Curvature& k, double step) {
    const double scale = std::max(std::abs(k.k1), std::abs(k.k2));
    return !k.valid || scale * step < 1e-9 || k.k1 - k.k2 <= kUmbilic * scale;
}

/// d with the sign that keeps the heading (d·heading ≥ 0): principal and
/// contour directions are lines, not arrows.
glm::dvec3 oriented(const glm::dvec3& d, const glm::dvec3& heading) { return glm::dot(d, heading) < 0.0 ? -d : d; }

/// A principal direction at a point, oriented with the heading; the heading
/// kept where the direction is undefined.
glm::dvec3 principal_direction(const field::Curvature& k, StrokeDirection which, const glm::dvec3& heading,
                               double step) {
    if (umbilic(k, step)) return heading;
    return oriented(which == StrokeDirection::principal1 ? k.dir1 : k.dir2, heading);
}

/// The principal direction that continues a path's line of curvature: of
/// the two (perpendicular) principal directions, the one nearer the
/// heading. Where k1 and k2 trade places along a line (a surface of
/// revolution where meridian and parallel curvatures meet), the line of
/// curvature goes on; the numbering would turn the stroke by 90°.
glm::dvec3 continued_principal(const field::Curvature& k, const glm::dvec3& heading, double step) {
    if (umbilic(k, step)) return heading;
    const glm::dvec3& d = std::abs(glm::dot(k.dir1, heading)) >= std::abs(glm::dot(k.dir2, heading)) ? k.dir1 : k.dir2;
    return oriented(d, heading);
}

bool plane_path(StrokeDirection d) {
    return d == StrokeDirection::horizontal || d == StrokeDirection::vertical || d == StrokeDirection::diagonal;
}

bool seeks(StrokeDirection d) { return d == StrokeDirection::seek || d == StrokeDirection::between; }

/// The camera's right and up (unit, perpendicular to its forward axis).
void camera_axes(const field::Camera& cam, glm::dvec3& right, glm::dvec3& up) {
    const glm::dvec3 forward = unit_or_zero(cam.target - cam.eye);
    right = unit_or_zero(glm::cross(forward, cam.up));
    up = glm::cross(right, forward);
}

/// Newton onto the surface and the plane n·(x − o) = offset at once: each
/// step the least move αg + βn that satisfies both linearised constraints
/// (the plane's exactly).
SurfacePoint onto_surface_and_plane(field::Evaluator& ev, glm::dvec3 x, const glm::dvec3& o, const glm::dvec3& n,
                                    double offset, int steps) {
    const double iso = ev.field().iso();
    field::Sample s = ev.sample(x);
    for (int i = 0; i < steps; ++i) {
        const double r1 = iso - s.value, r2 = offset - glm::dot(n, x - o);
        if (std::abs(r1) < 1e-13 && std::abs(r2) < 1e-13) break;
        const double gg = glm::dot(s.gradient, s.gradient), gn = glm::dot(s.gradient, n);
        const double det = gg - gn * gn;
        if (!(det > 1e-12 * gg)) break;  // the plane touches the surface here
        x += ((r1 - gn * r2) / det) * s.gradient + ((gg * r2 - gn * r1) / det) * n;
        s = ev.sample(x);
    }
    return SurfacePoint::at(x, s);
}

}  // namespace

// ---------------------------------------------------------------- StrokeDensity

StrokeDensity::StrokeDensity(double cell) : cell_(cell) {
    if (!(cell > 0.0) || !std::isfinite(cell))
        throw std::invalid_argument("stroke density: the cell must be a positive number, got " + std::to_string(cell));
}

std::size_t StrokeDensity::KeyHash::operator()(const Key& k) const {
    std::uint64_t h = static_cast<std::uint64_t>(k.i) * 73856093ull ^ static_cast<std::uint64_t>(k.j) * 19349663ull ^
                      static_cast<std::uint64_t>(k.k) * 83492791ull;
    h ^= h >> 29;
    return static_cast<std::size_t>(h * 0xbf58476d1ce4e5b9ull);
}

StrokeDensity::Key StrokeDensity::key(const glm::dvec3& p) const {
    const glm::dvec3 c = glm::floor(p / cell_);
    return {static_cast<std::int64_t>(c.x), static_cast<std::int64_t>(c.y), static_cast<std::int64_t>(c.z)};
}

void StrokeDensity::add(const glm::dvec3& p) {
    cells_[key(p)].push_back(p);
    ++size_;
}

std::size_t StrokeDensity::count_near(const glm::dvec3& p, double radius) const {
    if (!(radius >= 0.0) || cells_.empty()) return 0;
    std::size_t n = 0;
    auto count = [&](const std::vector<glm::dvec3>& points) {
        for (const glm::dvec3& q : points)
            if (glm::length(q - p) <= radius) ++n;
    };
    const Key lo = key(p - radius), hi = key(p + radius);
    const double cells = static_cast<double>(hi.i - lo.i + 1) * static_cast<double>(hi.j - lo.j + 1) *
                         static_cast<double>(hi.k - lo.k + 1);
    // A ball wider than the occupied cells: every point, not every cell.
    if (cells > static_cast<double>(cells_.size())) {
        for (const auto& [k, points] : cells_) count(points);
        return n;
    }
    for (std::int64_t k = lo.k; k <= hi.k; ++k)
        for (std::int64_t j = lo.j; j <= hi.j; ++j)
            for (std::int64_t i = lo.i; i <= hi.i; ++i)
                if (auto it = cells_.find({i, j, k}); it != cells_.end()) count(it->second);
    return n;
}

// ---------------------------------------------------------------- helpers

double normal_curvature(const field::Curvature& c, const glm::dvec3& direction) {
    if (!c.valid) return 0.0;
    const double a = glm::dot(direction, c.dir1), b = glm::dot(direction, c.dir2);
    const double l = a * a + b * b;
    if (!(l > 0.0)) return c.k1;
    return (c.k1 * a * a + c.k2 * b * b) / l;
}

std::vector<SurfacePoint> centroid_stroke(field::Evaluator& ev, const glm::dvec3& centre, StrokeDirection principal,
                                          double length, int points, int surface_steps) {
    if (principal != StrokeDirection::principal1 && principal != StrokeDirection::principal2)
        throw std::invalid_argument("centroid stroke: expected the direction principal1 or principal2, got " +
                                    std::string(blackboard::to_string(principal)));
    if (!(length > 0.0) || !std::isfinite(length))
        throw std::invalid_argument("centroid stroke: the length must be a positive number, got " +
                                    std::to_string(length));
    if (points < 2) throw std::invalid_argument("centroid stroke: needs at least 2 points, got " + std::to_string(points));
    const double iso = ev.field().iso();
    const SurfacePoint c0 = correct_to_surface(ev, centre, surface_steps);
    if (!(std::abs(c0.value - iso) <= kOnSurface)) return {};
    const field::Curvature k0 = ev.curvature(c0.position);
    if (!k0.valid) return {};
    const glm::dvec3 dir0 = principal == StrokeDirection::principal1 ? k0.dir1 : k0.dir2;
    const double l = length / (1.0 + length * std::abs(normal_curvature(k0, dir0)));
    const double h = l / (points - 1);
    // Arc offsets −l/2 + i·h from the centre, walked from the centre out
    // along the direction field (one curvature evaluation a point).
    std::vector<SurfacePoint> out(static_cast<std::size_t>(points));
    auto walk = [&](int first, int last, int by, const glm::dvec3& heading0) {
        SurfacePoint p = c0;
        field::Curvature k = k0;
        glm::dvec3 heading = heading0;
        double at = 0.0;
        for (int i = first; i != last; i += by) {
            const double offset = -0.5 * l + i * h, want = std::abs(offset - at);
            const glm::dvec3 n = unit_or_zero(p.gradient);
            const glm::dvec3 d = principal_direction(k, principal, unit_or_zero(heading - glm::dot(heading, n) * n), h);
            SurfacePoint q = correct_to_surface(ev, p.position + want * d, surface_steps);
            // The correction shortens a curved step: once more, lengthened
            // so that the polyline's points are `want` apart.
            if (const double got = glm::length(q.position - p.position); got > 0.0 && std::abs(got - want) > 1e-4 * want)
                q = correct_to_surface(ev, p.position + (want * want / got) * d, surface_steps);
            if (!(std::abs(q.value - iso) <= kOnSurface)) return false;
            heading = unit_or_zero(q.position - p.position);
            out[static_cast<std::size_t>(i)] = p = q;
            at = offset;
            if (i + by != last) k = ev.curvature(p.position);
        }
        return true;
    };
    // An odd count has the centre in the middle; the rest walk out from it.
    const int half = points / 2;
    if (points % 2 == 1) out[static_cast<std::size_t>(half)] = c0;
    if (!walk(points % 2 == 1 ? half + 1 : half, points, 1, dir0) || !walk(half - 1, -1, -1, -dir0)) return {};
    return out;
}

std::vector<std::pair<glm::dvec3, glm::dvec3>> between_pairs(const std::vector<glm::dvec3>& a,
                                                             const std::vector<glm::dvec3>& b, std::size_t count) {
    std::vector<std::pair<glm::dvec3, glm::dvec3>> out;
    if (a.empty() || b.empty() || count == 0) return out;
    // The point at a fraction of a polyline's arc length.
    auto at = [](const std::vector<glm::dvec3>& line, const std::vector<double>& arc, double t) {
        const double s = t * arc.back();
        const auto it = std::lower_bound(arc.begin(), arc.end(), s);
        if (it == arc.begin()) return line.front();
        if (it == arc.end()) return line.back();
        const std::size_t i = static_cast<std::size_t>(it - arc.begin());
        const double seg = arc[i] - arc[i - 1];
        return seg > 0.0 ? line[i - 1] + ((s - arc[i - 1]) / seg) * (line[i] - line[i - 1]) : line[i];
    };
    auto lengths = [](const std::vector<glm::dvec3>& line) {
        std::vector<double> arc(line.size(), 0.0);
        for (std::size_t i = 1; i < line.size(); ++i) arc[i] = arc[i - 1] + glm::length(line[i] - line[i - 1]);
        return arc;
    };
    const std::vector<double> la = lengths(a), lb = lengths(b);
    for (std::size_t i = 0; i < count; ++i) {
        const double t = count == 1 ? 0.5 : static_cast<double>(i) / static_cast<double>(count - 1);
        out.emplace_back(at(a, la, t), at(b, lb, t));
    }
    return out;
}

std::uint64_t member_seed(std::uint64_t task_seed, std::size_t member) {
    // splitmix64 of the pair: nearby seeds and members give unrelated streams.
    std::uint64_t z = task_seed + 0x9e3779b97f4a7c15ull * (static_cast<std::uint64_t>(member) + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

SteeringSettings steering_settings(const BehaviourContext& context) {
    if (context.steering) return *context.steering;
    SteeringSettings s;
    s.step = context.settings.step;
    return s;
}

// ---------------------------------------------------------------- Steerer

Steerer::Steerer(const field::Camera& camera, const TraceSettings& trace, const SteeringSettings& settings,
                 std::uint64_t seed)
    : camera_(camera), trace_(trace), s_(settings), rng_(seed) {
    if (s_.direction == StrokeDirection::centroid)
        throw std::invalid_argument("steering: centroid strokes are made at a point (centroid_stroke), not along a path");
    if (!(s_.step > 0.0) || !std::isfinite(s_.step))
        throw std::invalid_argument("steering: the step must be a positive number, got " + std::to_string(s_.step));
    tau_ = s_.tolerance > 0.0 ? s_.tolerance : 0.25 * s_.step;
}

bool Steerer::needs_curvature() const {
    return s_.direction == StrokeDirection::principal1 || s_.direction == StrokeDirection::principal2 ||
           s_.stop_at_curvature_sign;
}

glm::dvec3 Steerer::tangent(const glm::dvec3& x) const {
    const glm::dvec3 n = unit_or_zero(cur_.p.gradient);
    return x - glm::dot(x, n) * n;
}

const field::Curvature& Steerer::curvature_here(field::Evaluator& ev) {
    if (!cur_.k) cur_.k = ev.curvature(cur_.p.position);
    return *cur_.k;
}

glm::dvec3 Steerer::truncated_random() {
    // Uniform in the ball of radius wander·step: never longer than that, so
    // that each step turns the heading by a bounded amount (§5.4.1).
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    glm::dvec3 r;
    do {
        r = {u(rng_), u(rng_), u(rng_)};
    } while (glm::dot(r, r) > 1.0);
    return (s_.wander * s_.step) * r;
}

bool Steerer::begin(field::Evaluator& ev, const glm::dvec3& at) {
    const double iso = ev.field().iso();
    p0_ = correct_to_surface(ev, at, trace_.surface_steps);
    if (!(std::abs(p0_.value - iso) <= kOnSurface) || glm::dot(p0_.gradient, p0_.gradient) == 0.0) return false;
    const double dr = s_.density_radius > 0.0 ? s_.density_radius : s_.step;
    if (s_.density && s_.density_limit > 0 && s_.density->count_near(p0_.position, dr) >= s_.density_limit)
        return false;
    if (plane_path(s_.direction)) {
        // §5.4.3: the plane through the start holding the view vector and
        // the camera's right, up or their diagonal; n = V × s (eq 5.8).
        glm::dvec3 right, up;
        camera_axes(camera_, right, up);
        plane_s_ = s_.direction == StrokeDirection::horizontal ? right
                   : s_.direction == StrokeDirection::vertical ? up
                                                               : unit_or_zero(right + up);
        plane_n_ = unit_or_zero(glm::cross(camera_.view_vector(p0_.position), plane_s_));
        if (glm::dot(plane_n_, plane_n_) == 0.0) return false;
    }
    if (seeks(s_.direction)) {
        target_ = correct_to_surface(ev, s_.target, trace_.surface_steps);
        if (!(std::abs(target_.value - iso) <= kOnSurface)) return false;
    }
    cur_ = {p0_, glm::dvec3(0.0), std::nullopt, 0.0, false};
    k0_ = needs_curvature() ? std::optional(curvature_here(ev)) : std::nullopt;
    h0_ = initial_heading(ev);
    if (glm::dot(h0_, h0_) == 0.0) return false;
    cur_.v = s_.step * h0_;
    steps_ = 0;
    pending_ = next_pending_ = Termination::none;
    return true;
}

void Steerer::reverse() {
    cur_ = {p0_, -s_.step * h0_, k0_, 0.0, false};
    steps_ = 0;
    pending_ = next_pending_ = Termination::none;
}

glm::dvec3 Steerer::initial_heading(field::Evaluator& ev) {
    glm::dvec3 t1, t2;
    tangent_basis(cur_.p.gradient, t1, t2);
    const glm::dvec3 n = -unit_or_zero(cur_.p.gradient);
    switch (s_.direction) {
    case StrokeDirection::principal1:
    case StrokeDirection::principal2: return principal_direction(curvature_here(ev), s_.direction, t1, s_.step);
    case StrokeDirection::contour: {
        const glm::dvec3 d = unit_or_zero(glm::cross(n, camera_.view_vector(cur_.p.position)));
        return glm::dot(d, d) > 0.0 ? d : t1;
    }
    case StrokeDirection::horizontal:
    case StrokeDirection::vertical:
    case StrokeDirection::diagonal:
        // Along the plane, forward being the plane's own direction s.
        return oriented(unit_or_zero(glm::cross(plane_n_, cur_.p.gradient)), plane_s_);
    case StrokeDirection::wander: {
        const double a = std::uniform_real_distribution<double>(0.0, 2.0 * std::numbers::pi)(rng_);
        return std::cos(a) * t1 + std::sin(a) * t2;
    }
    case StrokeDirection::seek:
    case StrokeDirection::between: {
        const glm::dvec3 d = unit_or_zero(tangent(target_.position - cur_.p.position));
        return glm::dot(d, d) > 0.0 ? d : t1;
    }
    case StrokeDirection::centroid: break;
    }
    return glm::dvec3(0.0);
}

glm::dvec3 Steerer::desired(field::Evaluator& ev) {
    glm::dvec3 heading = unit_or_zero(tangent(cur_.v));
    if (glm::dot(heading, heading) == 0.0) heading = unit_or_zero(tangent(h0_));
    auto or_heading = [&](const glm::dvec3& d) { return glm::dot(d, d) > 0.0 ? oriented(d, heading) : heading; };
    switch (s_.direction) {
    case StrokeDirection::principal1:
    case StrokeDirection::principal2: return continued_principal(curvature_here(ev), heading, s_.step);
    case StrokeDirection::contour:
        return or_heading(unit_or_zero(
            glm::cross(-unit_or_zero(cur_.p.gradient), camera_.view_vector(cur_.p.position))));
    case StrokeDirection::horizontal:
    case StrokeDirection::vertical:
    case StrokeDirection::diagonal: return or_heading(unit_or_zero(glm::cross(plane_n_, cur_.p.gradient)));
    case StrokeDirection::wander: return heading;
    case StrokeDirection::seek:
    case StrokeDirection::between: {
        const glm::dvec3 d = unit_or_zero(tangent(target_.position - cur_.p.position));
        return glm::dot(d, d) > 0.0 ? d : heading;
    }
    case StrokeDirection::centroid: break;
    }
    return heading;
}

glm::dvec3 Steerer::steer(field::Evaluator& ev) {
    // s = d − v (eq 5.7) with |d| = v_max; v_{i+1} = v_i + s_i (eq 5.5),
    // kept in the tangent plane and within v_max.
    const glm::dvec3 d = s_.step * desired(ev);
    glm::dvec3 s = d - cur_.v;
    if (s_.direction == StrokeDirection::wander) s += truncated_random();
    return truncate(tangent(cur_.v + s), s_.step);
}

std::optional<SurfacePoint> Steerer::land(field::Evaluator& ev, const glm::dvec3& from, const glm::dvec3& v) const {
    const double iso = ev.field().iso();
    glm::dvec3 x = from + v;  // eq 5.6
    SurfacePoint q;
    if (hold_plane_ && glm::dot(plane_n_, plane_n_) > 0.0) {
        // Eq 5.9: c = ((n·u) − τ)n, u = x − p0, brings a point further than
        // τ from the plane (on either side) back to τ; the surface
        // correction may move it off again, so then both at once.
        const double e = glm::dot(plane_n_, x - p0_.position);
        if (std::abs(e) > tau_) x -= (e - std::copysign(tau_, e)) * plane_n_;
        q = correct_to_surface(ev, x, trace_.surface_steps);
        const double e2 = glm::dot(plane_n_, q.position - p0_.position);
        if (std::abs(e2) > tau_)
            q = onto_surface_and_plane(ev, q.position, p0_.position, plane_n_, std::copysign(tau_, e2),
                                       trace_.surface_steps);
    } else {
        q = correct_to_surface(ev, x, trace_.surface_steps);
    }
    if (!(std::abs(q.value - iso) <= kOnSurface) || glm::dot(q.gradient, q.gradient) == 0.0) return std::nullopt;
    // A correction that jumped to another part of the surface is no step.
    if (glm::length(q.position - from) > 3.0 * s_.step) return std::nullopt;
    return q;
}

Termination Steerer::outside(field::Evaluator& ev, const SurfacePoint& from, const SurfacePoint& q, double travelled,
                             std::optional<field::Curvature>& kq, CreaseCheck crease) const {
    if (s_.density && s_.density_limit > 0) {
        const double r = s_.density_radius > 0.0 ? s_.density_radius : s_.step;
        if (s_.density->count_near(q.position, r) >= s_.density_limit) return Termination::hit_traced;
    }
    if (s_.stop_at_crease && crease != CreaseCheck::off && straddles(from.gradient, q.gradient, s_.crease_angle)) {
        // Over a smooth, strongly curved part the gradients turn too; a
        // crease is where the bisection keeps the angle (§5.6.2).
        if (crease == CreaseCheck::angle ||
            find_discontinuity(ev, from, q, trace_.confirm_angle, trace_.precision, trace_.surface_steps))
            return Termination::hit_crease;
    }
    if (s_.max_normal_angle > 0.0 && gradient_angle(p0_.gradient, q.gradient) > s_.max_normal_angle)
        return Termination::feature_ended;
    if (s_.stop_at_curvature_sign && k0_) {
        if (!kq) kq = ev.curvature(q.position);
        const double e = trace_.flat_curvature;
        auto changed = [](double a, double b, double flat) {
            return std::abs(a) >= flat && std::abs(b) >= flat && (a < 0.0) != (b < 0.0);
        };
        if (changed(k0_->mean, kq->mean, e) || changed(k0_->gaussian, kq->gaussian, e * e))
            return Termination::feature_ended;
    }
    if (s_.max_length > 0.0 && travelled > s_.max_length) return Termination::done;
    return Termination::none;
}

Termination Steerer::ended() const {
    if (pending_ != Termination::none) return pending_;
    if (cur_.arrived) return Termination::done;
    if (steps_ >= s_.max_steps) return Termination::max_steps;
    return Termination::none;
}

Proposal Steerer::step(field::Evaluator& ev, const glm::dvec3& v0) {
    Proposal prop;
    const SurfacePoint& p = cur_.p;
    glm::dvec3 v = v0;
    std::optional<SurfacePoint> q;
    bool arrives = false;
    // Seek (§5.4.5): within a step of the target, the step lands on it.
    if (seeks(s_.direction) && glm::length(target_.position - p.position) <= s_.step) {
        v = target_.position - p.position;
        q = target_;
        arrives = true;
    } else {
        q = land(ev, p.position, v);
    }
    if (!q) {
        prop.ended = Termination::lost;
        return prop;
    }
    std::optional<field::Curvature> kq;
    const Termination why =
        outside(ev, p, *q, cur_.travelled + glm::length(q->position - p.position), kq, CreaseCheck::confirm);
    next_pending_ = Termination::none;
    if (why == Termination::none) {
        next_ = {*q, v, kq, cur_.travelled + glm::length(q->position - p.position), arrives};
    } else {
        // §5.4.4: the step leaves the region; binary subdivision of it lands
        // the path's last point near the boundary (Fig 5.6), and the path
        // ends there. The step outside is not part of it.
        double lo = 0.0, hi = 1.0;
        std::optional<SurfacePoint> best;
        std::optional<field::Curvature> kbest;
        const CreaseCheck crease = why == Termination::hit_crease ? CreaseCheck::angle : CreaseCheck::off;
        for (int i = 0; i < s_.subdivisions; ++i) {
            const double mid = 0.5 * (lo + hi);
            std::optional<field::Curvature> kc;
            const std::optional<SurfacePoint> c = land(ev, p.position, mid * v);
            if (c && outside(ev, p, *c, cur_.travelled + glm::length(c->position - p.position), kc, crease) ==
                         Termination::none) {
                lo = mid;
                best = c;
                kbest = kc;
            } else {
                hi = mid;
            }
        }
        if (!best) {
            prop.ended = why;
            return prop;
        }
        next_ = {*best, lo * v, kbest, cur_.travelled + glm::length(best->position - p.position), false};
        next_pending_ = why;
    }
    prop.point = prop.line_point = next_.p;
    return prop;
}

void Steerer::accept() {
    cur_ = next_;
    pending_ = next_pending_;
    ++steps_;
}

// ---------------------------------------------------------------- the stroke behaviour

namespace {

// One smarticle steered along a path (§5.4), both ways from its seed
// unless it seeks a target.
class StrokeBehaviour final : public Behaviour {
public:
    StrokeBehaviour(const field::Camera& camera, const TraceSettings& trace, const SteeringSettings& settings,
                    std::uint64_t seed)
        : steerer_(camera, trace, settings, member_seed(seed, 0)),
          both_(settings.both_ways && !seeks(settings.direction)) {}

    std::optional<SurfacePoint> begin(Team& team, const glm::dvec3& seed) override {
        if (!steerer_.begin(team.evaluator(), seed)) return std::nullopt;
        // A stroke crosses outlines, other tasks' stretches and itself freely.
        Criteria& c = team[0].criteria;
        c.traced_radius = 0.0;
        c.loop_radius = 0.0;
        c.stop_in_sampled = false;
        c.rivals = nullptr;
        team[0].start(steerer_.start());
        return steerer_.start();
    }
    [[nodiscard]] bool both_ways() const override { return both_; }
    void turn(Team& team) override {
        team[0].jump(steerer_.start());
        steerer_.reverse();
    }
    Proposal propose(Team& team, std::size_t) override {
        if (const Termination why = steerer_.ended(); why != Termination::none) {
            Proposal prop;
            prop.ended = why;
            return prop;
        }
        field::Evaluator& ev = team.evaluator();
        return steerer_.step(ev, steerer_.steer(ev));
    }
    void moved(Team&, std::span<const Proposal>) override { steerer_.accept(); }

private:
    Steerer steerer_;
    bool both_;
};

}  // namespace

std::unique_ptr<Behaviour> Steering::behaviour(std::uint64_t seed) const {
    return std::make_unique<StrokeBehaviour>(camera_, trace_, s_, seed);
}

}  // namespace smarticles::agents
