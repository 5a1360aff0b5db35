// The silhouette tracer against a torus's contour generator, computed
// directly from the torus's parametrisation: seen from above and to the
// side, the generator's inner branch (on the saddle-shaped inside of the
// ring) turns along the viewing direction at two points, the cusps of the
// drawn outline. There eq 2.21's predictor (perpendicular to the view) is
// perpendicular to the line; the tracer steps along the exact tangent
// ∇f × ∇h of the line f = iso, h = ∇f·(x − eye) = 0 and corrects with
// Newton's method on both equations, one closed-form Hessian per iteration.

#include "agents/contour_tracer.hpp"
#include "tests/util/polyline.hpp"
#include "tests/util/sphere_geometry.hpp"
#include "tests/util/trace_settings.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

using namespace smarticles;
using agents::SurfacePoint;

namespace {

constexpr double kRing = 1.0;
const double kTube = std::sqrt(1.0 - std::cbrt(0.5)) * 0.9;  // the iso-surface of a circle primitive of radius 0.9
const glm::dvec3 kEye(0.0, 3.0, 2.0);

glm::dvec3 torus(double u, double v) {
    return {(kRing + kTube * std::cos(v)) * std::cos(u), (kRing + kTube * std::cos(v)) * std::sin(u), kTube * std::sin(v)};
}
glm::dvec3 torus_normal(double u, double v) {
    return {std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v)};
}
double facing(double u, double v) { return glm::dot(torus_normal(u, v), torus(u, v) - kEye); }

/// The contour generator's inner branch (cos v < 0): on each of `n`
/// meridians, the root of n·(p − eye) found by scanning v and bisecting.
std::vector<glm::dvec3> inner_branch(int n) {
    std::vector<glm::dvec3> out;
    constexpr int kScan = 720;
    for (int i = 0; i < n; ++i) {
        const double u = 2.0 * std::numbers::pi * i / n;
        for (int k = 0; k < kScan; ++k) {
            double a = 2.0 * std::numbers::pi * k / kScan, b = 2.0 * std::numbers::pi * (k + 1) / kScan;
            if ((facing(u, a) < 0.0) == (facing(u, b) < 0.0)) continue;
            for (int it = 0; it < 60; ++it) {
                const double m = 0.5 * (a + b);
                ((facing(u, a) < 0.0) == (facing(u, m) < 0.0) ? a : b) = m;
            }
            if (std::cos(a) < 0.0) out.push_back(torus(u, 0.5 * (a + b)));
        }
    }
    return out;
}


}  // namespace

// A silhouette tracer at `step` on the model and a smarticle to run it,
// with the loop criteria of that step and no traced lines.
struct SilhouetteRun {
    SilhouetteRun(const field::Field& f, const field::Model& m, double step)
        : board(f.bounds(), {64, 20}), ts(settings(f, board, step)),
          tracer(agents::ZeroSet::silhouette, m.camera, ts), ev(f, field::Restriction::full), traced(1.0),
          sm(1, board, traced, ev) {
        sm.criteria = ts.criteria;
        sm.kind = blackboard::FeatureKind::silhouette;
    }
    static agents::TraceSettings settings(const field::Field& f, const blackboard::Blackboard& board, double step) {
        agents::TraceSettings ts = test::trace_settings(f, board);
        ts.step = step;
        ts.criteria.loop_radius = 1.5 * step;
        ts.criteria.min_loop_length = 4.0 * step;
        ts.criteria.traced_radius = 0.0;
        return ts;
    }
    agents::TraceOutcome trace(const glm::dvec3& seed) { return tracer.trace(sm, seed); }

    blackboard::Blackboard board;
    agents::TraceSettings ts;
    agents::ContourTracer tracer;
    field::Evaluator ev;
    agents::TracedIndex traced;
    agents::Smarticle sm;
};

TEST_CASE("the silhouette tracer follows a torus's contour generator through its cusps") {
    test::TreeBuilder b;
    b.circle({0, 0, 0}, {0, 0, 1}, kRing, 0.9);
    field::Model m = b.model();
    m.camera.eye = kEye;
    m.camera.target = {0, 0, 0};
    const field::Field f(m);
    const std::vector<glm::dvec3> truth = inner_branch(400);
    REQUIRE(truth.size() == 400);  // one root on each meridian's inner half
    // The branch turns along the viewing direction somewhere: a cusp.
    double least = 1.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        const glm::dvec3 t = glm::normalize(truth[(i + 1) % truth.size()] - truth[(i + truth.size() - 1) % truth.size()]);
        least = std::min(least, 1.0 - std::abs(glm::dot(t, m.camera.view_vector(truth[i]))));
    }
    REQUIRE(least < 1e-3);

    blackboard::Blackboard board(f.bounds(), {64, 20});
    agents::TraceSettings ts = test::trace_settings(f, board);
    ts.zero_tolerance = 1e-7;
    ts.criteria.traced_radius = 0.0;
    const agents::ContourTracer tracer(agents::ZeroSet::silhouette, m.camera, ts);
    const double eps = 0.005 * f.bounds().diagonal();
    for (const std::size_t start : {std::size_t{30}, std::size_t{170}, std::size_t{333}}) {
        CAPTURE(start);
        field::Evaluator ev(f, field::Restriction::full);
        agents::TracedIndex traced(1.0);
        agents::Smarticle sm(1, board, traced, ev);
        sm.criteria = ts.criteria;
        sm.kind = blackboard::FeatureKind::silhouette;
        const glm::dvec3 seed = truth[start] + glm::dvec3(0.01, -0.01, 0.005);
        const agents::TraceOutcome o = tracer.trace(sm, seed);
        CHECK(o.closed);
        REQUIRE(o.points.size() > 10);
        double off_surface = 0.0, facing_error = 0.0;
        for (const SurfacePoint& p : o.points) {
            off_surface = std::max(off_surface, std::abs(p.value - f.iso()));
            facing_error = std::max(facing_error,
                                    std::abs(glm::dot(glm::normalize(p.gradient), m.camera.view_vector(p.position))));
        }
        CHECK(off_surface <= 1e-9);
        CHECK(facing_error <= 1e-6);
        std::size_t covered = 0;
        for (const glm::dvec3& t : truth) covered += test::polyline_distance(o.points, o.closed, t) <= eps;
        const double coverage = static_cast<double>(covered) / static_cast<double>(truth.size());
        // One closed-form Hessian per Newton iteration: a handful of
        // evaluations per point (eq 2.24's secant corrector took 5 per
        // iteration and 20 to 60 per point). Steps across the tube's tight
        // bend straddle 7.5°; the Hessians at both ends show the bend is
        // smooth, so no crease is looked for: 4.90–4.94 per point measured,
        // 6.3–6.4 when every straddling step bisects for one.
        const double per_point = static_cast<double>(ev.evaluations()) / static_cast<double>(o.points.size());
        CAPTURE(coverage, o.points.size(), per_point, agents::to_string(o.forward), agents::to_string(o.backward));
        CHECK(coverage >= 0.99);
        CHECK(per_point <= 5.5);
    }
}

namespace {

const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));

}  // namespace

TEST_CASE("a silhouette ends where a crease cuts it, close to where the two meet") {
    // Two balls in a union; ball a's silhouette runs from one point where
    // it meets the crease circle round to the other. Traced from its far
    // side, both ends are on the crease: within an eighth of a step of the
    // closed-form junctions (the shortest step the tracer tries), and every
    // point is on ball a's silhouette. Balls 0.6 apart make a crease of 83°;
    // 0.05 apart, a shallow one (6.3°: a step across it turns the normal by
    // less than a step may turn on one ball, and only the part changing
    // tells it was crossed); 0.8 apart, seen from far at a long step (a
    // pair of a 40-ball union at the default settings), a deep groove where
    // the snap from a prediction past the crease comes back close behind
    // the last point, again and again, and the line crept to a stop short
    // of the crease.
    struct Case {
        glm::dvec3 a, b, eye;
        double step;
    };
    const std::vector<Case> cases = {
        {{-0.3, 0, 0}, {0.3, 0, 0}, {0.3, 0.4, 5.0}, 0.05},
        {{-0.3, 0, 0}, {0.3, 0, 0}, {0.3, 0.4, 5.0}, 0.134},
        {{-0.025, 0, 0}, {0.025, 0, 0}, {0.3, 0.4, 5.0}, 0.05},
        {{0.4539566533990857, 1.0883200811504001, 0.6259400986796045},
         {1.0023528218974456, 0.5576634967361267, 0.38655611534751794},
         {0.4, 0.7, 10.839903786706788},
         0.134},
    };
    for (const Case& c : cases) {
        CAPTURE(c.a, c.b, c.step);
        test::TreeBuilder tb;
        tb.op(field::NodeKind::union_, {tb.point(c.a, 1.0), tb.point(c.b, 1.0)});
        field::Model m = tb.model();
        m.camera.eye = c.eye;
        m.camera.target = 0.5 * (c.a + c.b);
        const field::Field f(m);
        // Where ball a's silhouette meets the crease circle.
        const std::vector<glm::dvec3> junctions = test::silhouette_crossings(
            *test::intersection({c.a, kIsoRadius}, {c.b, kIsoRadius}), c.a, m.camera.eye);
        REQUIRE(junctions.size() == 2);
        SilhouetteRun run(f, m, c.step);
        // The seed: beside ball a's silhouette, on its side away from b.
        const glm::dvec3 view = glm::normalize(m.camera.eye - c.a);
        const glm::dvec3 from_b = glm::normalize(c.a - c.b);
        const glm::dvec3 away = glm::normalize(from_b - glm::dot(from_b, view) * view);
        const agents::TraceOutcome o = run.trace(c.a + kIsoRadius * away + 0.01 * glm::cross(away, view));
        REQUIRE(o.points.size() > 5);
        CAPTURE(agents::to_string(o.forward), agents::to_string(o.backward));
        double off_ball = 0.0;
        for (const SurfacePoint& p : o.points) off_ball = std::max(off_ball, std::abs(glm::length(p.position - c.a) - kIsoRadius));
        CHECK(off_ball < 1e-6);
        for (const SurfacePoint* end : {&o.points.front(), &o.points.back()}) {
            const double to_junction = std::min(glm::length(end->position - junctions[0]), glm::length(end->position - junctions[1]));
            CAPTURE(to_junction);
            CHECK(to_junction <= 0.15 * c.step);
        }
    }
}

TEST_CASE("a silhouette arc shorter than the shortest step is traced from end to end") {
    // Ball a between two neighbours b and c that cover its silhouette but
    // for a short arc around +x, its ends on the creases a–b and a–c, far
    // shorter than the eighth of a step the tracer tries last. The
    // neighbours' centres lie on a's silhouette circle (seen along z from
    // far), lifted towards the eye so that their own silhouettes pass
    // elsewhere. From a seed on the arc, the first step of each way bisects
    // down to the arc's end: a line of three points, each on a's
    // silhouette and outside b and c, its ends within twice 1/256 of that
    // eighth of a step of the closed-form junctions. Three arcs, three steps.
    const double ra = kIsoRadius, theta = std::numbers::pi / 3.0, lift = 0.15;
    for (const double chord : {0.003, 0.006, 0.01})
        for (const double step : {0.1, 0.134, 0.2}) {
            CAPTURE(chord, step);
            const double phi0 = std::asin(0.5 * chord / ra);  // the arc spans −φ0..φ0
            const double half = 2.0 * ra * std::sin(0.5 * (theta - phi0));
            const double rb = std::sqrt(half * half + lift * lift);
            const glm::dvec3 a(0.0), b(ra * std::cos(theta), ra * std::sin(theta), lift),
                c(ra * std::cos(theta), -ra * std::sin(theta), lift);
            test::TreeBuilder tb;
            tb.op(field::NodeKind::union_,
                  {tb.point(a, 1.0), tb.point(b, rb / kIsoRadius), tb.point(c, rb / kIsoRadius)});
            field::Model m = tb.model();
            m.camera.eye = {0.0, 0.0, 200.0};  // far: a's silhouette lies 1e-3 off z = 0
            m.camera.target = a;
            const field::Field f(m);
            const glm::dvec3 tip(ra, 0.0, 0.0);
            std::vector<glm::dvec3> junctions;
            for (const glm::dvec3& j : test::union_silhouette_crease_junctions({{a, ra}, {b, rb}, {c, rb}}, m.camera.eye))
                if (glm::length(j - tip) < 0.05) junctions.push_back(j);
            REQUIRE(junctions.size() == 2);
            const double arc = glm::length(junctions[0] - junctions[1]);
            REQUIRE(arc > 0.5 * chord);
            REQUIRE(arc < 2.0 * chord);
            REQUIRE(arc < 0.125 * step);
            SilhouetteRun run(f, m, step);
            const agents::TraceOutcome o = run.trace(tip);
            CAPTURE(agents::to_string(o.forward), agents::to_string(o.backward), o.points.size());
            REQUIRE(o.points.size() == 3);
            for (const SurfacePoint& p : o.points) {
                CHECK(std::abs(glm::length(p.position - a) - ra) < 1e-6);
                CHECK(glm::length(p.position - b) > rb);
                CHECK(glm::length(p.position - c) > rb);
            }
            const double tolerance = 2.0 * 0.125 * step / 256.0;
            auto to_junction = [&](const glm::dvec3& p) {
                return std::min(glm::length(p - junctions[0]), glm::length(p - junctions[1]));
            };
            const double d0 = to_junction(o.points.front().position), d1 = to_junction(o.points.back().position);
            CAPTURE(d0, d1, arc);
            CHECK(d0 <= tolerance);
            CHECK(d1 <= tolerance);
            CHECK(glm::length(o.points.front().position - o.points.back().position) >= arc - 2.0 * tolerance);
        }
}

TEST_CASE("a silhouette that a crease cuts at a shallow angle is traced up to the crease") {
    // Ball a's silhouette dips into ball b for 0.064 and comes out again,
    // then enters ball c 0.16 further on: the arc between the creases a–b
    // and a–c, shorter than a step. Near either crease every try of a step
    // past it fails to snap (on c's side, c's surface has no silhouette
    // near) or lands on the other ball: the path bisects to the arc's
    // farthest point within the shortest try, predicting along the path's
    // bend, and its next step ends it there. From a seed in the middle of
    // the arc, both ends lie within 1e-3 of a unit of the closed-form
    // junctions, at steps from 0.1 to 0.3 (measured: at most 1.3e-4;
    // without the bisection up to 0.042 short, and with a prediction along
    // the tangent alone up to 0.012: its snaps near the crease land on b).
    const double r = kIsoRadius;
    const glm::dvec3 a(0.956538, 0.941195, 2.050014), b(1.584533, 0.289784, 2.099525), c(1.457635, 1.178972, 1.892759);
    test::TreeBuilder tb;
    tb.op(field::NodeKind::union_, {tb.point(a, 1.0), tb.point(b, 1.0), tb.point(c, 1.0)});
    field::Model m = tb.model();
    m.camera.eye = {0.4, 0.7, 4.0 * 0.5 * std::cbrt(150.0) + 4.0};
    m.camera.target = a;
    const field::Field f(m);
    // The arc's ends: a's silhouette crossing the creases a–b and a–c
    // outside the third ball.
    std::vector<glm::dvec3> junctions;
    const std::vector<test::Sphere> balls{{a, r}, {b, r}, {c, r}};
    const glm::dvec3 near_arc(1.335, 0.705, 2.079);
    for (const glm::dvec3& j : test::union_silhouette_crease_junctions(balls, m.camera.eye))
        if (glm::length(j - near_arc) < 0.1 && std::abs(glm::dot(j - a, m.camera.eye - j)) < 1e-9) junctions.push_back(j);
    REQUIRE(junctions.size() == 2);
    CAPTURE(junctions[0], junctions[1], glm::length(junctions[0] - junctions[1]));
    for (const double step : {0.1, 0.134, 0.18, 0.2, 0.25, 0.3}) {
        CAPTURE(step);
        SilhouetteRun run(f, m, step);
        const agents::TraceOutcome o = run.trace(near_arc);
        CAPTURE(agents::to_string(o.forward), agents::to_string(o.backward), o.points.size());
        REQUIRE(o.points.size() >= 2);
        auto to_junction = [&](const glm::dvec3& p) {
            return std::min(glm::length(p - junctions[0]), glm::length(p - junctions[1]));
        };
        const double d0 = to_junction(o.points.front().position), d1 = to_junction(o.points.back().position);
        CAPTURE(d0, d1);
        CHECK(d0 <= 1e-3);
        CHECK(d1 <= 1e-3);
        for (const SurfacePoint& p : o.points) {
            CHECK(std::abs(glm::length(p.position - a) - r) < 1e-6);
            CHECK(glm::length(p.position - b) > r - 1e-9);
            CHECK(glm::length(p.position - c) > r - 1e-9);
        }
    }
}
