// Primitives against closed-form surfaces: a point gives a sphere of radius
// R·sqrt(1 − iso^(1/3)), a line a capsule, a circle a torus.

#include "field/evaluator.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace smarticles;
using smarticles::test::TreeBuilder;

namespace {

// Distance along a ray from `origin` where the field crosses iso, by
// bisection between an inside point (origin) and an outside one.
double crossing(field::Evaluator& ev, glm::dvec3 origin, glm::dvec3 dir, double far) {
    const double iso = ev.field().iso();
    double lo = 0.0, hi = far;
    REQUIRE(ev.value(origin) > iso);
    REQUIRE(ev.value(origin + far * dir) < iso);
    for (int i = 0; i < 80; ++i) {
        const double mid = 0.5 * (lo + hi);
        (ev.value(origin + mid * dir) > iso ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

glm::dvec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<double> n;
    return glm::normalize(glm::dvec3{n(rng), n(rng), n(rng)});
}

double iso_distance(double radius, double iso) { return radius * std::sqrt(1.0 - std::cbrt(iso)); }

}  // namespace

TEST_CASE("Evaluator::value point primitive is a sphere") {
    const double R = GENERATE(0.5, 1.0, 3.0);
    TreeBuilder b;
    const glm::dvec3 c(0.3, -1.0, 2.0);
    b.point(c, R);
    const field::Model m = b.model(0.5);
    const field::Field f(m);
    field::Evaluator ev(f);
    CHECK(ev.value(c) == Approx(1.0));
    std::mt19937 rng(7);
    for (int i = 0; i < 50; ++i) {
        const double r = crossing(ev, c, random_unit(rng), R);
        CAPTURE(R, i);
        CHECK(r == Approx(0.4542 * R).margin(1e-4 * R));
        CHECK(r == Approx(iso_distance(R, 0.5)).epsilon(1e-10));
    }
}

TEST_CASE("Evaluator::value line primitive is a capsule") {
    TreeBuilder b;
    const glm::dvec3 a(-1, 0, 0), e(2, 1, 0);
    const double R = 1.2;
    b.line(a, e, R);
    const field::Field f(b.model());
    field::Evaluator ev(f);
    const double r = iso_distance(R, 0.5);
    const glm::dvec3 axis = glm::normalize(e - a);
    const glm::dvec3 perp = glm::normalize(glm::cross(axis, glm::dvec3(0, 0, 1)));
    SECTION("cylinder part: radius r perpendicular to the segment") {
        for (double t : {0.1, 0.5, 0.9}) {
            const glm::dvec3 o = a + t * (e - a);
            CHECK(crossing(ev, o, perp, R) == Approx(r).epsilon(1e-10));
            CHECK(crossing(ev, o, glm::dvec3(0, 0, 1), R) == Approx(r).epsilon(1e-10));
        }
    }
    SECTION("caps: hemispheres of radius r at the end points") {
        CHECK(crossing(ev, e, axis, R) == Approx(r).epsilon(1e-10));
        CHECK(crossing(ev, a, -axis, R) == Approx(r).epsilon(1e-10));
        const glm::dvec3 d = glm::normalize(axis + perp);
        CHECK(crossing(ev, e, d, R) == Approx(r).epsilon(1e-10));
    }
}

TEST_CASE("Evaluator::value circle primitive is a torus") {
    TreeBuilder b;
    const glm::dvec3 c(0.5, 0.5, -0.5), n = glm::normalize(glm::dvec3(1, 2, 3));
    const double ring = 2.0, R = 1.0;
    b.circle(c, n, ring, R);
    const field::Field f(b.model());
    field::Evaluator ev(f);
    const double tube = iso_distance(R, 0.5);
    const glm::dvec3 t = glm::normalize(glm::cross(n, glm::dvec3(1, 0, 0)));
    const glm::dvec3 on_ring = c + ring * t;
    // Around the tube: every direction in the plane of (t, n) through the ring point.
    for (double ang = 0.0; ang < 6.28; ang += 0.4) {
        const glm::dvec3 d = std::cos(ang) * t + std::sin(ang) * n;
        CAPTURE(ang);
        CHECK(crossing(ev, on_ring, d, R) == Approx(tube).epsilon(1e-10));
    }
    // The hole: the centre is outside, the surface crosses the plane at ring ± tube.
    CHECK(ev.value(c) == 0.0);
    CHECK(crossing(ev, on_ring, -t, ring - 0.1) == Approx(tube).epsilon(1e-10));
}

TEST_CASE("Evaluator::value disc and rect primitives are rounded slabs") {
    const double R = 1.0, r = iso_distance(R, 0.5);
    SECTION("disc: thickness r over the face, radius disc_radius + r at the rim") {
        TreeBuilder b;
        b.disc({0, 0, 0}, {0, 0, 1}, 2.0, R);
        const field::Field f(b.model());
        field::Evaluator ev(f);
        CHECK(crossing(ev, {0.7, 0.3, 0}, {0, 0, 1}, R) == Approx(r).epsilon(1e-10));
        CHECK(crossing(ev, {1.9, 0, 0}, {0, 0, -1}, R) == Approx(r).epsilon(1e-10));
        CHECK(crossing(ev, {0, 0, 0}, {0, 1, 0}, 2.0 + R) == Approx(2.0 + r).epsilon(1e-10));
    }
    SECTION("rect: parallelogram with skewed half-edges") {
        TreeBuilder b;
        const glm::dvec3 u(2, 0, 0), v(0.5, 1, 0);
        b.rect({0, 0, 0}, u, v, R);
        const field::Field f(b.model());
        field::Evaluator ev(f);
        CHECK(crossing(ev, {0.2, 0.2, 0}, {0, 0, 1}, R) == Approx(r).epsilon(1e-10));
        // Beyond the edge c + u + t v (t in [-1, 1]), along its outward normal in the plane.
        const glm::dvec3 edge_mid = u;
        const glm::dvec3 out = glm::normalize(glm::dvec3(v.y, -v.x, 0));
        CHECK(crossing(ev, edge_mid, out, R) == Approx(r).epsilon(1e-10));
        // Beyond the corner u + v, diagonally.
        CHECK(crossing(ev, u + v, glm::normalize(glm::dvec3(1, 1, 1)), R) == Approx(r).epsilon(1e-10));
    }
}
