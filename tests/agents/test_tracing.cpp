// Surface correction, discontinuity search and the dual tracker in the
// groove between two nearly tangent spheres, whose crease is a small circle
// with the two parts' normals 160° apart: the case where plain Newton steps
// zigzag between the parts and plain bisection crawls.

#include "agents/dual_tracker.hpp"
#include "agents/surface_probe.hpp"
#include "tests/util/polyline.hpp"
#include "tests/util/sphere_geometry.hpp"
#include "tests/util/trace_settings.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

using namespace smarticles;
using agents::SurfacePoint;

namespace {

const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));
constexpr double kHalf = 0.447;  // the centres are at ±kHalf on x

/// The groove's crease: the circle x = 0, y² + z² = ρ².
const double kRho = std::sqrt(kIsoRadius * kIsoRadius - kHalf * kHalf);

field::Model groove() {
    test::TreeBuilder b;
    const auto a = b.point({-kHalf, 0, 0}, 1.0);
    const auto c = b.point({kHalf, 0, 0}, 1.0);
    b.op(field::NodeKind::union_, {a, c});
    field::Model m = b.model();
    m.camera.eye = {0.3, 0.4, 5.0};
    m.camera.target = {0, 0, 0};
    return m;
}

double circle_distance_of(const glm::dvec3& p, double rho) { return std::hypot(p.x, std::hypot(p.y, p.z) - rho); }
double circle_distance(const glm::dvec3& p) { return circle_distance_of(p, kRho); }


// Sphere A's side of the crease point (0, ρ, 0), `d` from it in A's tangent
// plane, and the point `d` past the crease in that plane (inside B).
struct Probes {
    glm::dvec3 on_a, past_crease;
};
Probes probes(double d) {
    const glm::dvec3 c(0.0, kRho, 0.0);
    const glm::dvec3 n_a = glm::normalize(c - glm::dvec3(-kHalf, 0, 0));
    const glm::dvec3 towards_b = glm::normalize(glm::cross(glm::dvec3(0, 0, -1), n_a));
    REQUIRE(towards_b.x > 0.0);
    return {c - d * towards_b, c + d * towards_b};
}

}  // namespace

TEST_CASE("the groove's normals are 160 degrees apart") {
    const glm::dvec3 c(0.0, kRho, 0.0);
    const glm::dvec3 n_a = glm::normalize(c - glm::dvec3(-kHalf, 0, 0)), n_b = glm::normalize(c - glm::dvec3(kHalf, 0, 0));
    CHECK(std::acos(glm::dot(n_a, n_b)) * 180.0 / std::numbers::pi == Approx(159.6).margin(0.1));
}

TEST_CASE("correct_to_surface settles in a concave crease") {
    const field::Model m = groove();
    const field::Field f(m);
    field::Evaluator ev(f, field::Restriction::full);
    for (const double d : {0.003, 0.01, 0.03}) {
        CAPTURE(d);
        // Newton steps from here zigzag between the spheres, closing in on
        // the crease by a few percent a step.
        const SurfacePoint p = agents::correct_to_surface(ev, probes(d).past_crease, 12);
        CHECK(std::abs(p.value - f.iso()) < 1e-10);
        // The nearest surface point is on the crease; the correction lands
        // on a wall next to it.
        CHECK(circle_distance(p.position) < 0.2 * d);
    }
    // On a smooth part it stays a Newton projection.
    const SurfacePoint q = agents::correct_to_surface(ev, glm::dvec3(-kHalf, 0.1, 0.5), 12);
    CHECK(std::abs(q.value - f.iso()) < 1e-12);
    CHECK(glm::length(q.position - glm::dvec3(-kHalf, 0, 0)) == Approx(kIsoRadius).margin(1e-9));
    const glm::dvec3 dir = glm::normalize(q.position - glm::dvec3(-kHalf, 0, 0));
    CHECK(glm::dot(dir, glm::normalize(glm::dvec3(0, 0.1, 0.5))) == Approx(1.0).margin(1e-6));
}

TEST_CASE("correct_to_surface from a sample taken gives the same point for one evaluation fewer") {
    // Random points about the groove (near its crease too) and about a
    // 40-ball union, three seeds: the overload that starts from the
    // point's sample returns the same point, value and gradient to the bit,
    // and counts one evaluation fewer than sampling there and correcting.
    const field::Field groove_field(groove());
    test::TreeBuilder tb;
    std::mt19937 place(7);
    std::uniform_real_distribution<double> c(-1.5, 1.5);
    std::vector<std::uint32_t> balls;
    for (int i = 0; i < 40; ++i) balls.push_back(tb.point({c(place), c(place), c(place)}, 1.0));
    tb.op(field::NodeKind::union_, balls);
    const field::Field cluster(tb.model());
    for (const field::Field* f : {&groove_field, &cluster})
        for (const unsigned seed : {1u, 2u, 3u}) {
            CAPTURE(seed);
            std::mt19937 rng(seed);
            const field::Box box = f->bounds();
            std::uniform_real_distribution<double> u(0.0, 1.0);
            field::Evaluator ev(*f, field::Restriction::region);
            for (int k = 0; k < 200; ++k) {
                const glm::dvec3 p = box.lo + glm::dvec3(u(rng), u(rng), u(rng)) * box.extent();
                const std::uint64_t e0 = ev.evaluations();
                const field::Sample at = ev.sample(p);
                const SurfacePoint a = agents::correct_to_surface(ev, p, at, 12);
                const std::uint64_t with_sample = ev.evaluations() - e0;
                const std::uint64_t e1 = ev.evaluations();
                const SurfacePoint b = agents::correct_to_surface(ev, p, 12);
                const std::uint64_t alone = ev.evaluations() - e1;
                CHECK(a.position == b.position);
                CHECK(a.value == b.value);
                CHECK(a.gradient == b.gradient);
                CHECK(a.part == b.part);
                CHECK(with_sample == alone);  // the sample taken, plus the rest: as many as the plain call
            }
        }
}

TEST_CASE("find_discontinuity locates a deep groove's crease") {
    const field::Model m = groove();
    const field::Field f(m);
    field::Evaluator ev(f, field::Restriction::full);
    const double d = 0.03;
    const SurfacePoint a = agents::correct_to_surface(ev, probes(d).on_a, 12);
    const glm::dvec3 mirrored(-a.position.x, a.position.y, a.position.z);  // B's side, by symmetry
    const SurfacePoint b = agents::correct_to_surface(ev, mirrored + glm::dvec3(0, 0, 0.004), 12);
    REQUIRE(agents::gradient_angle(a.gradient, b.gradient) > 2.5);
    const auto disc = agents::find_discontinuity(ev, a, b, 0.0524, 1e-7, 12);
    REQUIRE(disc);
    CHECK(std::abs(disc->point.value - f.iso()) <= 1e-8);
    CHECK(circle_distance(disc->point.position) < 1e-6);
    CHECK(glm::length(disc->left.position - disc->right.position) <= 1e-6);

    // Over a smooth part there is none, however strongly it bends.
    const SurfacePoint p = agents::correct_to_surface(ev, glm::dvec3(-kHalf, 0.0, 0.6), 12);
    const SurfacePoint q = agents::correct_to_surface(ev, glm::dvec3(-kHalf - 0.45, 0.0, 0.45), 12);
    REQUIRE(agents::gradient_angle(p.gradient, q.gradient) > 0.5);
    CHECK_FALSE(agents::find_discontinuity(ev, p, q, 0.0524, 1e-7, 12));
}

TEST_CASE("find_discontinuity's plane estimate finds the crease bisection finds, in fewer evaluations") {
    // Edges a voxel long across the crease of two balls (the groove with
    // normals 160° apart, a 90° one and a shallow one), at random places
    // and slants, ends corrected to the surface as the polygon's vertices
    // are: with and without the plane estimate, every edge has a crease,
    // as close to the circle.
    for (const double half : {kHalf, 0.33, 0.15}) {
        test::TreeBuilder b;
        b.op(field::NodeKind::union_, {b.point({-half, 0, 0}, 1.0), b.point({half, 0, 0}, 1.0)});
        const field::Model m = b.model();
        const field::Field f(m);
        const double rho = std::sqrt(kIsoRadius * kIsoRadius - half * half);
        for (const unsigned seed : {1u, 2u, 3u}) {
            CAPTURE(half, seed);
            std::mt19937 rng(seed);
            std::uniform_real_distribution<double> u(0.0, 1.0);
            field::Evaluator ev(f, field::Restriction::full);
            std::uint64_t with_planes = 0, bisection = 0;
            int found = 0;
            double worst_fast = 0.0, worst_slow = 0.0;
            for (int k = 0; k < 40; ++k) {
                const double angle = 2.0 * std::numbers::pi * u(rng), length = 0.05 + 0.15 * u(rng);
                const double along = (u(rng) - 0.5) * length;  // the edge's slant along the crease
                const double split = 0.2 + 0.6 * u(rng);       // where along the edge it crosses
                const glm::dvec3 radial(0.0, std::cos(angle), std::sin(angle));
                const glm::dvec3 tangent(0.0, -std::sin(angle), std::cos(angle));
                const glm::dvec3 c = rho * radial;
                auto end = [&](double s, double t) {
                    const glm::dvec3 n = glm::normalize(c - glm::dvec3(s * half, 0, 0));
                    glm::dvec3 away = glm::normalize(glm::cross(glm::cross(n, radial), n));
                    if (glm::dot(away, glm::dvec3(s, 0, 0)) < 0.0) away = -away;
                    return agents::correct_to_surface(ev, c + t * length * away + s * t * along * tangent, 12);
                };
                const SurfacePoint left = end(-1.0, split), right = end(1.0, 1.0 - split);
                const double precision = 1e-3 * glm::length(right.position - left.position);
                const std::uint64_t e0 = ev.evaluations();
                const auto fast = agents::find_discontinuity(ev, left, right, 0.0524, precision, 8, 24, true);
                const std::uint64_t e1 = ev.evaluations();
                const auto slow = agents::find_discontinuity(ev, left, right, 0.0524, precision, 8, 24, false);
                with_planes += e1 - e0;
                bisection += ev.evaluations() - e1;
                CAPTURE(k, angle, length, along, split, precision);
                REQUIRE(bool(fast) == bool(slow));
                if (!fast) continue;
                ++found;
                CHECK(std::abs(fast->point.value - f.iso()) <= 1e-8);
                worst_fast = std::max(worst_fast, circle_distance_of(fast->point.position, rho) / precision);
                worst_slow = std::max(worst_slow, circle_distance_of(slow->point.position, rho) / precision);
            }
            CAPTURE(with_planes, bisection);
            CAPTURE(worst_fast, worst_slow);
            CHECK(found == 40);
            // In the groove both miss by up to 2.6 times the precision (the
            // bracket's ends are corrected loosely, the last point fully);
            // elsewhere the plane estimate's points are the closer.
            // Measured: 0.38 to 0.41 of bisection's evaluations in the
            // deep and the 90° grooves, 0.65 on the shallow crease.
            CHECK(worst_fast <= std::max(1.0, 1.2 * worst_slow));
            CHECK(worst_fast <= 3.0);
            CHECK(with_planes < 0.75 * bisection);
        }
    }
}

TEST_CASE("the dual tracker's Newton locates a crease point as bisection does, in a fraction of the evaluations") {
    // Two grooves: the deep one (normals 160° apart) and a wide one (balls
    // further in: the normals 90° apart), sides at 0.3 to 1.5 times the
    // distance the tracker's sides keep from the crease circle x = 0,
    // y² + z² = ρ².
    for (const double half : {kHalf, 0.33}) {
        test::TreeBuilder b;
        b.op(field::NodeKind::union_, {b.point({-half, 0, 0}, 1.0), b.point({half, 0, 0}, 1.0)});
        field::Model m = b.model();
        const field::Field f(m);
        const double rho = std::sqrt(kIsoRadius * kIsoRadius - half * half);
        blackboard::Blackboard board(f.bounds(), {64, 20});
        agents::TraceSettings ts = test::trace_settings(f, board);
        const agents::DualTracker tracker(m.camera, ts);
        for (const double d : {0.3 * tracker.straddle_distance(), 0.7 * tracker.straddle_distance(),
                               1.5 * tracker.straddle_distance()}) {
            for (const double angle : {0.3, 2.0, 4.4}) {
                CAPTURE(half, d, angle);
                field::Evaluator ev(f, field::Restriction::full);
                const glm::dvec3 c(0.0, rho * std::cos(angle), rho * std::sin(angle));
                const glm::dvec3 radial = glm::normalize(glm::dvec3(0.0, c.y, c.z));
                // Each ball's tangent direction away from the other at c.
                auto side = [&](double s) {
                    const glm::dvec3 n = glm::normalize(c - glm::dvec3(s * half, 0, 0));
                    glm::dvec3 t = glm::normalize(glm::cross(glm::cross(n, radial), n));
                    if (glm::dot(t, glm::dvec3(s, 0, 0)) < 0.0) t = -t;
                    return agents::correct_to_surface(ev, c + d * t, 12);
                };
                const SurfacePoint left = side(-1.0), right = side(1.0);
                REQUIRE(left.gradient.x < 0.0);  // on the left ball: its field grows towards its centre
                REQUIRE(right.gradient.x > 0.0);
                const std::uint64_t e0 = ev.evaluations();
                const auto fast = tracker.locate(ev, left, right, agents::Junction::groove);
                const std::uint64_t newton = ev.evaluations() - e0;
                const auto slow = agents::find_discontinuity(ev, left, right, ts.confirm_angle, ts.precision, ts.surface_steps);
                const std::uint64_t bisection = ev.evaluations() - e0 - newton;
                REQUIRE(fast);
                REQUIRE(slow);
                CAPTURE(newton, bisection);
                CHECK(circle_distance_of(fast->point.position, rho) < 1e-7);
                CHECK(std::abs(fast->point.value - f.iso()) < 1e-8);
                // At least as close to the circle as bisection's point.
                CHECK(circle_distance_of(fast->point.position, rho) <= circle_distance_of(slow->point.position, rho) + 1e-9);
                CHECK(agents::gradient_angle(fast->left.gradient, fast->right.gradient) > ts.confirm_angle);
                CHECK(2 * newton < bisection);
                // Two samples an iteration, taken as they fall (a part's
                // linearisation holds off the surface too), at twice the
                // error the last planes leave, and no iteration once four
                // times that error is within the tolerance: 5–7 measured,
                // the point within 2e-10 of the circle (7–13 with samples
                // at twice the last step, which lags an iteration behind;
                // 15–31 with each sample corrected to the surface).
                CHECK(newton <= 7);
            }
        }
    }
}

TEST_CASE("the dual tracker closes the small crease circle of a deep groove") {
    const field::Model m = groove();
    const field::Field f(m);
    field::Evaluator ev(f, field::Restriction::full);
    blackboard::Blackboard board(f.bounds(), {64, 20});
    agents::TracedIndex traced(1.0);
    const agents::TraceSettings ts = test::trace_settings(f, board);
    REQUIRE(2.0 * std::numbers::pi * kRho < 12.0 * ts.step);  // a circle of a dozen steps
    const agents::DualTracker tracker(m.camera, ts);
    for (const double angle : {0.0, 1.0, 2.5, 4.0}) {
        CAPTURE(angle);
        const glm::dvec3 seed(0.004, kRho * std::cos(angle) + 0.003, kRho * std::sin(angle));
        agents::Smarticle left(1, board, traced, ev), right(2, board, traced, ev);
        left.criteria = right.criteria = ts.criteria;
        left.kind = right.kind = blackboard::FeatureKind::crease;
        std::mt19937_64 rng(7);
        const agents::TraceOutcome o = tracker.trace(left, right, seed, rng);
        CHECK(o.closed);
        REQUIRE(o.points.size() >= 6);
        double worst = 0.0;
        for (const SurfacePoint& p : o.points) worst = std::max(worst, circle_distance(p.position));
        CHECK(worst < 1e-6);
        // The closed polyline covers the whole circle.
        double gap = 0.0;
        for (int k = 0; k < 360; ++k) {
            const double t = 2.0 * std::numbers::pi * k / 360.0;
            gap = std::max(gap, test::polyline_distance(o.points, o.closed, {0.0, kRho * std::cos(t), kRho * std::sin(t)}));
        }
        CHECK(gap < 0.1 * kRho);
    }
}

TEST_CASE("the dual tracker follows an edge of a box from three slabs to its corners") {
    // The intersection of three rect slabs: a cube of half-edge h, whose
    // edges are convex creases. The probes around a seed that cross an edge
    // start outside the surface, on the other face's side.
    const double r = 0.4, h = r * kIsoRadius;
    test::TreeBuilder b;
    b.op(field::NodeKind::intersection, {b.rect({0, 0, 0}, {0, 1, 0}, {0, 0, 1}, r),
                                         b.rect({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, r),
                                         b.rect({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, r)});
    field::Model m = b.model();
    m.camera.eye = {2.0, 1.6, 3.0};
    m.camera.target = {0, 0, 0};
    const field::Field f(m);
    field::Evaluator ev(f, field::Restriction::full);
    blackboard::Blackboard board(f.bounds(), {64, 16});
    agents::TracedIndex traced(1.0);
    const agents::TraceSettings ts = test::trace_settings(f, board);
    const agents::DualTracker tracker(m.camera, ts);
    // Edges along x, y and z, each seeded a little off the edge.
    struct Edge {
        int axis;
        glm::dvec3 at;  // a point of the edge
    };
    for (const Edge& e : {Edge{0, {0.05, h, h}}, Edge{1, {-h, -0.1, h}}, Edge{2, {h, -h, 0.07}}}) {
        CAPTURE(e.axis, e.at.x, e.at.y, e.at.z);
        auto off_edge = [&](const glm::dvec3& p) {
            glm::dvec3 d = p - e.at;
            d[e.axis] = 0.0;
            return glm::length(d);
        };
        glm::dvec3 seed = e.at;
        seed[(e.axis + 1) % 3] *= 0.99;
        std::mt19937_64 rng(3);
        const auto sides = tracker.first_straddle(ev, seed, rng);
        REQUIRE(sides);
        CHECK(off_edge(sides->feature.position) < 1e-6);
        CHECK(agents::gradient_angle(sides->left.gradient, sides->right.gradient) ==
              Approx(std::numbers::pi / 2).margin(1e-6));

        agents::Smarticle left(1, board, traced, ev), right(2, board, traced, ev);
        left.criteria = right.criteria = ts.criteria;
        left.kind = right.kind = blackboard::FeatureKind::crease;
        const agents::TraceOutcome o = tracker.trace(left, right, seed, rng);
        REQUIRE(o.points.size() >= 2);
        CHECK(o.forward == agents::Termination::feature_ended);
        CHECK(o.backward == agents::Termination::feature_ended);
        double worst = 0.0, lo = h, hi = -h;
        for (const SurfacePoint& p : o.points) {
            worst = std::max(worst, off_edge(p.position));
            CHECK(std::abs(p.value - 0.5) < 1e-9);
            lo = std::min(lo, p.position[e.axis]);
            hi = std::max(hi, p.position[e.axis]);
        }
        CAPTURE(o.points.size(), worst, lo, hi);
        CHECK(worst < 1e-6);
        // From corner to corner, less a step at each end.
        CHECK(lo < -h + ts.step);
        CHECK(hi > h - ts.step);
        CHECK(lo >= -h - 1e-6);
        CHECK(hi <= h + 1e-6);
    }
}

namespace {

/// Three balls of support radius 1 (surface radius kIsoRadius) on a
/// triangle of circumradius 0.6 of that radius, in the plane z = 0: two
/// triple points (0, 0, ±h) where the three surfaces meet.
struct Triple {
    std::vector<glm::dvec3> centres;
    double h;
};
Triple triple(int balls) {
    Triple t;
    const double q = 0.6 * kIsoRadius;
    for (int k = 0; k < balls; ++k) {
        const double a = 0.3 + 2.0 * std::numbers::pi * k / 3.0;
        t.centres.push_back({q * std::cos(a), q * std::sin(a), 0.0});
    }
    t.h = std::sqrt(kIsoRadius * kIsoRadius - q * q);
    return t;
}

field::Model union_of(const std::vector<glm::dvec3>& centres) {
    test::TreeBuilder b;
    std::vector<std::uint32_t> kids;
    for (const glm::dvec3& c : centres) kids.push_back(b.point(c, 1.0));
    b.op(field::NodeKind::union_, kids);
    field::Model m = b.model();
    m.camera.eye = {0.3, 0.4, 5.0};
    m.camera.target = {0, 0, 0};
    return m;
}

/// Distance from p to the circle where the balls at a and b meet.
double crease_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 m = 0.5 * (a + b), u = glm::normalize(b - a);
    const double rho = std::sqrt(kIsoRadius * kIsoRadius - 0.25 * glm::dot(b - a, b - a));
    const glm::dvec3 w = p - m;
    const double along = glm::dot(w, u);
    return std::hypot(along, glm::length(w - along * u) - rho);
}

/// The three balls' union with what a team on it needs.
/// A team of two on the crease nearest `seed`, traced with `tracker`.
agents::TraceOutcome trace_crease(const agents::DualTracker& tracker, const agents::TraceSettings& ts,
                                  blackboard::Blackboard& board, const agents::TracedIndex& traced,
                                  field::Evaluator& ev, const glm::dvec3& seed, std::uint64_t rng_seed) {
    agents::Smarticle left(1, board, traced, ev), right(2, board, traced, ev);
    left.criteria = right.criteria = ts.criteria;
    left.kind = right.kind = blackboard::FeatureKind::crease;
    std::mt19937_64 rng(rng_seed);
    return tracker.trace(left, right, seed, rng);
}

struct ThreeBalls {
    Triple t = triple(3);
    field::Model m = union_of(t.centres);
    field::Field f{m};
    blackboard::Blackboard board{f.bounds(), {64, 20}};
    agents::TracedIndex traced{1.0};
    agents::TraceSettings ts = test::trace_settings(f, board);
    agents::DualTracker tracker{m.camera, ts};
};

}  // namespace

TEST_CASE("triple_junction finds where three balls meet, and the creases that leave it") {
    ThreeBalls scene;
    auto& [t, m, f, board, traced, ts, tracker] = scene;
    for (const double z : {t.h, -t.h}) {
        for (const double d : {0.3 * ts.step, ts.step}) {
            CAPTURE(z, d);
            field::Evaluator ev(f, field::Restriction::full);
            const glm::dvec3 junction(0.0, 0.0, z);
            // Each ball's sample d from the junction, away from the others.
            SurfacePoint parts[3];
            for (int k = 0; k < 3; ++k) {
                const glm::dvec3 out = glm::normalize(glm::dvec3(t.centres[k].x, t.centres[k].y, 0.0));
                parts[k] = agents::correct_to_surface(ev, junction + d * out, 12);
                REQUIRE(agents::gradient_angle(parts[k].gradient, t.centres[k] - parts[k].position) < 1e-6);
            }
            const std::uint64_t e0 = ev.evaluations();
            const auto j = agents::triple_junction(ev, parts, agents::Junction::groove, 2.0 * ts.step,
                                                   tracker.straddle_distance(), ts.precision, std::numbers::pi / 6.0);
            const std::uint64_t evals = ev.evaluations() - e0;
            REQUIRE(j);
            CAPTURE(evals);
            CHECK(glm::length(j->point.position - junction) < 1e-9);
            CHECK(std::abs(j->point.value - f.iso()) < 1e-8);
            // Measured 13 and 16 (uncorrected samples, one evaluation
            // each; 31 and 34 with each corrected to the surface).
            CHECK(evals <= 20);
            for (int k = 0; k < 3; ++k)
                CHECK(agents::gradient_angle(j->parts[k].gradient, t.centres[k] - j->parts[k].position) < 1e-6);

            // The creases ball 2 shares with balls 0 and 1 leave the junction
            // on the arcs outside the remaining ball: a point on each tangent
            // a step out, off the curved crease by far less than the probes
            // of a team that starts there reach (a step).
            agents::Smarticle sm(1, board, traced, ev);
            tracker.notice_branches(sm, j->point, j->parts, agents::Junction::groove);
            REQUIRE(sm.noticed_points().size() == 2);
            for (int k = 0; k < 2; ++k) {
                const glm::dvec3 p = sm.noticed_points()[k].position;
                CAPTURE(k, p.x, p.y, p.z);
                CHECK(sm.noticed_points()[k].kind == blackboard::FeatureKind::crease);
                CHECK(crease_distance(p, t.centres[k], t.centres[2]) < 0.1 * ts.step);
                CHECK(glm::length(p - t.centres[1 - k]) > kIsoRadius);
                CHECK(glm::length(p - junction) == Approx(ts.step).epsilon(0.01));
            }
        }
    }
    SECTION("two balls are not three") {
        // Two samples either side of the crease of balls 0 and 1, and a
        // third on ball 0 a quarter of the crease circle further on.
        const Triple two = triple(2);
        const field::Model m2 = union_of(two.centres);
        const field::Field f2(m2);
        field::Evaluator ev(f2, field::Restriction::full);
        const glm::dvec3 a = two.centres[0], b = two.centres[1];
        const glm::dvec3 u = glm::normalize(b - a), mid = 0.5 * (a + b);
        const double rho = std::sqrt(kIsoRadius * kIsoRadius - 0.25 * glm::dot(b - a, b - a));
        const glm::dvec3 v1(0.0, 0.0, 1.0), v2 = glm::cross(u, v1);
        const glm::dvec3 x = mid + rho * v1, y = mid + rho * v2;
        const SurfacePoint parts[3] = {agents::correct_to_surface(ev, x - 0.5 * ts.step * u, 12),
                                       agents::correct_to_surface(ev, x + 0.5 * ts.step * u, 12),
                                       agents::correct_to_surface(ev, y - 0.5 * ts.step * u, 12)};
        CHECK_FALSE(agents::triple_junction(ev, parts, agents::Junction::groove, 2.0 * ts.step,
                                            tracker.straddle_distance(), ts.precision, std::numbers::pi / 6.0));
    }
}

TEST_CASE("triple_junction settles where three balls of different sizes meet at random angles") {
    // Three balls through one point, their normals there at random (40° to
    // 140° apart, far from coplanar), radii 0.8 to 1.2: samples of each
    // ball at 0.3 to 1.5 steps from the junction, away from the other two,
    // as a team's sides and the third part it met are. Newton's method on
    // the three tangent planes finds the junction from nearly all of them,
    // exactly.
    ThreeBalls scene;
    const auto& ts = scene.ts;
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(-1.0, 1.0), radius(0.8, 1.2), dist(0.3, 1.5);
        int found = 0, tried = 0;
        std::uint64_t evals = 0;
        while (tried < 20) {
            glm::dvec3 n[3];
            for (glm::dvec3& v : n) {
                do v = {u(rng), u(rng), u(rng)};
                while (glm::length(v) > 1.0 || glm::length(v) < 0.2);
                v = glm::normalize(v);
            }
            bool spread = std::abs(glm::dot(n[0], glm::cross(n[1], n[2]))) > 0.3;
            for (int a = 0; a < 3; ++a) {
                const double c = glm::dot(n[a], n[(a + 1) % 3]);
                spread = spread && c < std::cos(40.0 * std::numbers::pi / 180.0) && c > std::cos(140.0 * std::numbers::pi / 180.0);
            }
            if (!spread) continue;
            // The balls' centres inside, along the outward normals at the
            // junction (the origin).
            test::TreeBuilder b;
            std::vector<std::uint32_t> kids;
            glm::dvec3 centre[3];
            for (int k = 0; k < 3; ++k) {
                const double r = radius(rng);
                centre[k] = -kIsoRadius * r * n[k];
                kids.push_back(b.point(centre[k], r));
            }
            b.op(field::NodeKind::union_, kids);
            const field::Model m = b.model();
            const field::Field f(m);
            field::Evaluator ev(f, field::Restriction::full);
            SurfacePoint parts[3];
            bool own = true;
            for (int k = 0; k < 3; ++k) {
                auto in_plane = [&](const glm::dvec3& g) { return agents::unit_or_zero(g - glm::dot(g, n[k]) * n[k]); };
                // The others' outward normals point out of them: away from
                // both, against their sum.
                const glm::dvec3 away = -agents::unit_or_zero(in_plane(-n[(k + 1) % 3]) + in_plane(-n[(k + 2) % 3]));
                parts[k] = agents::correct_to_surface(ev, dist(rng) * ts.step * away, 12);
                own = own && agents::gradient_angle(parts[k].gradient, centre[k] - parts[k].position) < 1e-6;
            }
            if (!own) continue;  // a sample on another ball: not the configuration wanted
            ++tried;
            const std::uint64_t e0 = ev.evaluations();
            const auto j =
                agents::triple_junction(ev, parts, agents::Junction::groove, 2.0 * ts.step,
                                        scene.tracker.straddle_distance(), ts.precision, std::numbers::pi / 6.0);
            evals += ev.evaluations() - e0;
            if (!j) continue;
            ++found;
            CHECK(glm::length(j->point.position) < 1e-9);
            CHECK(std::abs(j->point.value - f.iso()) < 1e-8);
        }
        CAPTURE(found, evals);
        // Measured: 18 or 19 of 20 (the others' first samples land on
        // another ball), 36 evaluations a call; with every sample as far
        // out as the last step was long, the same junctions in 41 to 42 (it
        // creeps on), with a quarter of it from the first iteration 13 to 16
        // of 20. Since the samples are not corrected to the surface: the
        // same 18 or 19 of 20, in 15 evaluations a call (36 corrected).
        CHECK(found >= 17);
        CHECK(evals <= 20u * static_cast<unsigned>(tried));
    }
}

TEST_CASE("the dual tracker ends a crease of three balls on both triple points, at a bounded cost") {
    // The crease of balls 0 and 1 runs from one triple point to the other.
    // The team ends it on each: its sides meet ball 2 within a step of the
    // junction, which Newton's method for the three surfaces then finds; a
    // side on a third part (or both on one part) runs no search for the
    // crease between them first.
    ThreeBalls scene;
    auto& [t, m, f, board, traced, ts, tracker] = scene;
    const glm::dvec3 a = t.centres[0], b = t.centres[1];
    const glm::dvec3 mid = 0.5 * (a + b), u = glm::normalize(b - a);
    const double rho = std::sqrt(kIsoRadius * kIsoRadius - 0.25 * glm::dot(b - a, b - a));
    // The crease circle's arc outside ball 2: away from it in the plane z = 0.
    const glm::dvec3 out = glm::normalize(mid - glm::dot(mid, u) * u);
    std::uint64_t evals = 0;
    std::size_t points = 0;
    for (const double tilt : {-0.6, 0.0, 0.5}) {
        CAPTURE(tilt);
        field::Evaluator ev(f, field::Restriction::full);
        const glm::dvec3 seed = mid + rho * (std::cos(tilt) * out + std::sin(tilt) * glm::dvec3(0, 0, 1)) + 0.002 * u;
        const agents::TraceOutcome o = trace_crease(tracker, ts, board, traced, ev, seed, 11);
        REQUIRE(o.points.size() >= 4);
        CHECK(o.forward == agents::Termination::feature_ended);
        CHECK(o.backward == agents::Termination::feature_ended);
        for (const SurfacePoint* end : {&o.points.front(), &o.points.back()})
            CHECK(std::min(glm::length(end->position - glm::dvec3(0, 0, t.h)),
                           glm::length(end->position - glm::dvec3(0, 0, -t.h))) < 1e-9);
        for (const SurfacePoint& p : o.points) CHECK(crease_distance(p.position, a, b) < 1e-6);
        evals += ev.evaluations();
        points += o.points.size();
    }
    const double per_point = static_cast<double>(evals) / static_cast<double>(points);
    CAPTURE(evals, points, per_point);
    CHECK(per_point <= 60.0);
}

TEST_CASE("the dual tracker ends a crease where a third ball meets it at a shallow angle") {
    // Balls a and b meet on the circle x = 0 (normals 53° apart); ball c,
    // 0.12 from b, cuts the circle's arc y > 0.06 away, its normal 15° from
    // b's where the three meet at (0, 0.06, ±z). A side of the team that
    // steps onto c must not be taken for b's (by the angle alone it would
    // be, and the team would go on along the crease of a and c): the
    // crease ends on both triple points.
    const glm::dvec3 a(-0.2, 0.0, 0.0), b(0.2, 0.0, 0.0), c(0.2, 0.12, 0.0);
    const field::Model m = union_of({a, b, c});
    const field::Field f(m);
    blackboard::Blackboard board(f.bounds(), {64, 20});
    agents::TracedIndex traced(1.0);
    const agents::TraceSettings ts = test::trace_settings(f, board);
    const agents::DualTracker tracker(m.camera, ts);
    const double rho = std::sqrt(kIsoRadius * kIsoRadius - 0.04);
    const double z = std::sqrt(rho * rho - 0.06 * 0.06);
    REQUIRE(std::abs(glm::length(glm::dvec3(0, 0.06, z) - c) - kIsoRadius) < 1e-12);
    for (const double phase : {0.0, 0.4, -0.5}) {
        CAPTURE(phase);
        field::Evaluator ev(f, field::Restriction::full);
        const glm::dvec3 seed = rho * glm::dvec3(0.0, -std::cos(phase), std::sin(phase)) + glm::dvec3(0.002, 0, 0);
        const agents::TraceOutcome o = trace_crease(tracker, ts, board, traced, ev, seed, 5);
        REQUIRE(o.points.size() >= 4);
        CHECK(o.forward == agents::Termination::feature_ended);
        CHECK(o.backward == agents::Termination::feature_ended);
        for (const SurfacePoint* end : {&o.points.front(), &o.points.back()})
            CHECK(std::min(glm::length(end->position - glm::dvec3(0, 0.06, z)),
                           glm::length(end->position - glm::dvec3(0, 0.06, -z))) < 1e-6);
        double off = 0.0;
        for (const SurfacePoint& p : o.points) off = std::max(off, crease_distance(p.position, a, b));
        CHECK(off < 1e-6);
    }
}

TEST_CASE("a crease team notices where each ball's silhouette leaves a small crease circle") {
    // Balls at (±0.42, 0, 0) meet on a circle of radius 0.16 at x = 0; at a
    // step of a quarter of the ball's radius the normal on either side turns
    // by 15° a step, more than a step may turn across one surface. Told
    // apart by their parts, each side's samples are on one ball, and each
    // ball's silhouette crossing is noticed near where it leaves the crease
    // (closed form: on the circle, (p − c) · (eye − p) = 0).
    const glm::dvec3 a(-0.42, 0.0, 0.0), b(0.42, 0.0, 0.0);
    const field::Model m = union_of({a, b});
    const field::Field f(m);
    blackboard::Blackboard board(f.bounds(), {64, 20});
    agents::TracedIndex traced(1.0);
    agents::TraceSettings ts = test::trace_settings(f, board);
    ts.step = kIsoRadius / 4.0;
    ts.criteria.loop_radius = 1.5 * ts.step;
    ts.criteria.min_loop_length = 4.0 * ts.step;
    const agents::DualTracker tracker(m.camera, ts);
    const test::Circle crease = *test::intersection({a, kIsoRadius}, {b, kIsoRadius});
    std::vector<glm::dvec3> crossings = test::silhouette_crossings(crease, a, m.camera.eye);
    for (const glm::dvec3& x : test::silhouette_crossings(crease, b, m.camera.eye)) crossings.push_back(x);
    REQUIRE(crossings.size() == 4);
    field::Evaluator ev(f, field::Restriction::full);
    const agents::TraceOutcome o = trace_crease(tracker, ts, board, traced, ev, crease.at(0.3) + glm::dvec3(0.002, 0, 0), 3);
    REQUIRE(o.closed);
    std::vector<glm::dvec3> noticed;
    for (std::uint32_t sh = 0; sh < board.shard_count(); ++sh)
        board.read_shard(sh, [&](const blackboard::Voxel& v) {
            for (const auto& [key, fp] : v.inbox.points)
                if (fp.kind == blackboard::FeatureKind::silhouette) noticed.push_back(fp.position);
        });
    for (const glm::dvec3& x : crossings) {
        double nearest = 1e9;
        for (const glm::dvec3& p : noticed) nearest = std::min(nearest, glm::length(p - x));
        CAPTURE(x, nearest, noticed.size());
        CHECK(nearest < 0.5 * ts.step);
    }
}

// Two balls of support radius 1, centres (±half, 0, 0), in a union; at()
// samples a point of its surface with the Hessian there.
struct TwoBalls {
    explicit TwoBalls(double half) : ca(-half, 0, 0), cb(half, 0, 0), m(model(half)), f(m) {}
    static field::Model model(double half) {
        test::TreeBuilder b;
        b.op(field::NodeKind::union_, {b.point({-half, 0, 0}, 1.0), b.point({half, 0, 0}, 1.0)});
        return b.model();
    }
    SurfacePoint at(const glm::dvec3& x, glm::dmat3& h) {
        const field::Sample s = ev.sample(x, h);
        REQUIRE(std::abs(s.value - f.iso()) < 1e-9);
        return SurfacePoint{x, s.value, s.gradient};
    }
    glm::dvec3 ca, cb;
    field::Model m;
    field::Field f;
    field::Evaluator ev{f, field::Restriction::full};
};

TEST_CASE("turns_smoothly tells a smooth bend from a crease between two surface points") {
    // Two balls' union, their centres 2·half apart: each ball's own surface
    // bends smoothly (the normals of two points an angle apart on a great
    // circle are that angle apart, as the curvature predicts), and the
    // normals either side of the crease are its dihedral angle apart more.
    const double tolerance = 0.5 * 0.0524;  // what the silhouette tracer asks
    for (const double half : {0.447, 0.1, 0.02}) {
        CAPTURE(half);
        TwoBalls balls(half);
        const glm::dvec3 &ca = balls.ca, &cb = balls.cb;
        // On ball A's far side (x < −half), arcs of 3°–25° in random planes.
        std::mt19937 rng(static_cast<unsigned>(half * 1000));
        std::normal_distribution<double> g(0.0, 1.0);
        std::uniform_real_distribution<double> angle(3.0, 25.0);
        int smooth = 0;
        for (int i = 0; i < 50; ++i) {
            const glm::dvec3 u = glm::normalize(glm::dvec3(-3.0 - std::abs(g(rng)), g(rng), g(rng)));
            glm::dvec3 t = glm::normalize(glm::cross(u, glm::dvec3(g(rng), g(rng), g(rng))));
            const double a = angle(rng) * std::numbers::pi / 180.0;
            const glm::dvec3 v = std::cos(a) * u + std::sin(a) * t;
            glm::dmat3 hp, hq;
            const SurfacePoint p = balls.at(ca + kIsoRadius * u, hp), q = balls.at(ca + kIsoRadius * v, hq);
            smooth += agents::turns_smoothly(p, hp, q, hq, tolerance);
        }
        CHECK(smooth == 50);
        // Across the crease circle x = 0, ρ² = r² − half²: each side a
        // small angle from it, on either ball.
        const double rho = std::sqrt(kIsoRadius * kIsoRadius - half * half);
        const double dihedral = 2.0 * std::asin(half / kIsoRadius);
        CAPTURE(dihedral);
        int crease = 0;
        for (const double s : {0.01, 0.03, 0.1}) {
            const glm::dvec3 c(0.0, rho, 0.0);
            const glm::dvec3 ua = glm::normalize(c - ca), ub = glm::normalize(c - cb);
            const glm::dvec3 off(0, 0, 1);
            glm::dmat3 hp, hq;
            const SurfacePoint p = balls.at(ca + kIsoRadius * glm::normalize(ua - s * glm::dvec3(1, 0, 0) + 0.1 * s * off), hp);
            const SurfacePoint q = balls.at(cb + kIsoRadius * glm::normalize(ub + s * glm::dvec3(1, 0, 0)), hq);
            crease += !agents::turns_smoothly(p, hp, q, hq, tolerance);
        }
        CHECK(crease == 3);
    }
}

TEST_CASE("bends_smoothly tells a smooth bend from a crease over a wide turn") {
    // What polygon processing asks of a mesh edge whose normals turn by 30°
    // or more: on one ball of a two-ball union, arcs of 30°–100° in random
    // planes bend smoothly; across the crease circle, with each end 10°–40°
    // of its ball away from it, they do not (the dihedral angle, 5° to 160°
    // here, is the extra turn). The trapezoid of turns_smoothly, fine for a
    // tracer's steps, misses most of these smooth bends.
    const double tolerance = 0.5 * 0.0524;  // half the polygon processor's confirmation angle
    const double deg = std::numbers::pi / 180.0;
    for (const double half : {0.447, 0.1, 0.02}) {
        CAPTURE(half);
        TwoBalls balls(half);
        const glm::dvec3 &ca = balls.ca, &cb = balls.cb;
        std::mt19937 rng(static_cast<unsigned>(half * 1000) + 7u);
        std::normal_distribution<double> g(0.0, 1.0);
        std::uniform_real_distribution<double> wide(30.0, 100.0), aside(10.0, 40.0);
        int arcs = 0, smooth = 0, trapezoid = 0;
        while (arcs < 50) {
            // Along a random great circle of A, all of it on A's own surface
            // (outside B).
            const glm::dvec3 u = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
            const glm::dvec3 t = glm::normalize(glm::cross(u, glm::dvec3(g(rng), g(rng), g(rng))));
            const double a = wide(rng) * deg;
            auto arc = [&](double s) { return ca + kIsoRadius * (std::cos(s * a) * u + std::sin(s * a) * t); };
            bool outside = true;
            for (int k = 0; k <= 16; ++k) outside = outside && glm::length(arc(k / 16.0) - cb) > kIsoRadius;
            if (!outside) continue;
            ++arcs;
            glm::dmat3 hp, hq;
            const SurfacePoint p = balls.at(arc(0.0), hp), q = balls.at(arc(1.0), hq);
            smooth += agents::bends_smoothly(p, hp, q, hq, tolerance);
            trapezoid += agents::turns_smoothly(p, hp, q, hq, tolerance);
        }
        CAPTURE(trapezoid);
        CHECK(smooth == 50);
        CHECK(trapezoid < 25);
        // Across the crease: a point of the crease circle, each end an arc
        // of its own ball away from it, in a random direction off the
        // circle's tangent plane side.
        const double rho = std::sqrt(kIsoRadius * kIsoRadius - half * half);
        int crease = 0;
        for (int i = 0; i < 50; ++i) {
            const double phi = 2.0 * std::numbers::pi * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
            const glm::dvec3 c(0.0, rho * std::cos(phi), rho * std::sin(phi));
            auto away = [&](const glm::dvec3& centre, double side) {
                // Rotate c − centre about the centre, towards −x for A and +x
                // for B, by 10°–40°, tilted up to 45° along the circle.
                const glm::dvec3 r = glm::normalize(c - centre);
                const glm::dvec3 along = glm::normalize(glm::cross(glm::dvec3(1, 0, 0), r));
                glm::dvec3 dir = glm::normalize(glm::dvec3(side, 0, 0) - glm::dot(glm::dvec3(side, 0, 0), r) * r);
                dir = glm::normalize(dir + std::uniform_real_distribution<double>(-1.0, 1.0)(rng) * along);
                const double a = aside(rng) * deg;
                return centre + kIsoRadius * (std::cos(a) * r + std::sin(a) * dir);
            };
            glm::dmat3 hp, hq;
            const SurfacePoint p = balls.at(away(ca, -1.0), hp), q = balls.at(away(cb, 1.0), hq);
            crease += !agents::bends_smoothly(p, hp, q, hq, tolerance);
        }
        CHECK(crease == 50);
    }
    // Around a capsule's cylinder, arcs of 30°–100° of its circles.
    test::TreeBuilder b;
    b.line({0, 0, -2}, {0, 0, 2}, 1.0);
    const field::Model m = b.model();
    const field::Field f(m);
    field::Evaluator ev(f, field::Restriction::full);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> phi(0.0, 2.0 * std::numbers::pi), wide(30.0, 100.0), z(-1.0, 1.0);
    int smooth = 0;
    for (int i = 0; i < 50; ++i) {
        const double a = phi(rng), d = wide(rng) * deg, h = z(rng);
        glm::dmat3 hp, hq;
        const glm::dvec3 x(kIsoRadius * std::cos(a), kIsoRadius * std::sin(a), h);
        const glm::dvec3 y(kIsoRadius * std::cos(a + d), kIsoRadius * std::sin(a + d), h);
        const field::Sample sp = ev.sample(x, hp), sq = ev.sample(y, hq);
        REQUIRE(std::abs(sp.value - f.iso()) < 1e-9);
        smooth += agents::bends_smoothly({x, sp.value, sp.gradient}, hp, {y, sq.value, sq.gradient}, hq, tolerance);
    }
    CHECK(smooth == 50);
}
