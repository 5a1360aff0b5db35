// Curvature of closed-form surfaces: spheres (|H| = 1/r, K = 1/r²) and a
// torus at its outer and inner equators.

#include "field/evaluator.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace smarticles;
using test::TreeBuilder;

namespace {
double iso_distance(double radius, double iso) { return radius * std::sqrt(1.0 - std::cbrt(iso)); }
}  // namespace

TEST_CASE("Evaluator::curvature of a sphere") {
    const double R = GENERATE(0.7, 2.0);
    TreeBuilder b;
    const glm::dvec3 c(0.2, 0.1, -0.3);
    b.point(c, R);
    const field::Field f(b.model());
    field::Evaluator ev(f);
    const double r = iso_distance(R, 0.5);
    std::mt19937 rng(11);
    std::normal_distribution<double> n;
    for (int i = 0; i < 40; ++i) {
        const glm::dvec3 d = glm::normalize(glm::dvec3{n(rng), n(rng), n(rng)});
        const field::Curvature k = ev.curvature(c + r * d);
        CAPTURE(R, i, k.mean, k.gaussian, k.k1, k.k2);
        REQUIRE(k.valid);
        CHECK(k.mean == Approx(1.0 / r).epsilon(1e-5));
        CHECK(k.gaussian == Approx(1.0 / (r * r)).epsilon(1e-5));
        CHECK(k.k1 == Approx(1.0 / r).epsilon(1e-5));
        CHECK(k.k2 == Approx(1.0 / r).epsilon(1e-5));
        // Principal directions are tangent and orthonormal.
        CHECK(std::abs(glm::dot(k.dir1, d)) < 1e-6);
        CHECK(std::abs(glm::dot(k.dir2, d)) < 1e-6);
        CHECK(std::abs(glm::dot(k.dir1, k.dir2)) < 1e-9);
    }
}

TEST_CASE("Evaluator::curvature of a torus at its equators") {
    // Ring a in the xy-plane, tube radius b: outer equator k = 1/b (around
    // the tube, direction z) and 1/(a+b) (along the ring); inner equator
    // 1/b and −1/(a−b), a saddle.
    const double a = 2.0, R = 1.0, b = iso_distance(R, 0.5);
    TreeBuilder t;
    t.circle({0, 0, 0}, {0, 0, 1}, a, R);
    const field::Field f(t.model());
    field::Evaluator ev(f);
    for (double phi : {0.0, 0.7, 2.1, 4.0}) {
        const glm::dvec3 radial(std::cos(phi), std::sin(phi), 0.0);
        const glm::dvec3 along(-std::sin(phi), std::cos(phi), 0.0);
        CAPTURE(phi);
        SECTION("outer equator") {
            const field::Curvature k = ev.curvature((a + b) * radial);
            REQUIRE(k.valid);
            CHECK(k.k1 == Approx(1.0 / b).epsilon(1e-5));
            CHECK(k.k2 == Approx(1.0 / (a + b)).epsilon(1e-5));
            CHECK(k.mean == Approx(0.5 * (1.0 / b + 1.0 / (a + b))).epsilon(1e-5));
            CHECK(k.gaussian == Approx(1.0 / (b * (a + b))).epsilon(1e-5));
            CHECK(std::abs(k.dir1.z) == Approx(1.0).epsilon(1e-6));
            CHECK(std::abs(glm::dot(k.dir2, along)) == Approx(1.0).epsilon(1e-6));
        }
        SECTION("inner equator") {
            const field::Curvature k = ev.curvature((a - b) * radial);
            REQUIRE(k.valid);
            CHECK(k.k1 == Approx(1.0 / b).epsilon(1e-5));
            CHECK(k.k2 == Approx(-1.0 / (a - b)).epsilon(1e-5));
            CHECK(k.gaussian == Approx(-1.0 / (b * (a - b))).epsilon(1e-5));
            CHECK(k.gaussian < 0.0);
        }
    }
}

TEST_CASE("Evaluator::curvature sign agrees with eq 2.16") {
    // γ of eq 2.16 computed from the returned Hessian and gradient is −H.
    TreeBuilder t;
    t.circle({0, 0, 0}, {0, 0, 1}, 2.0, 1.0);
    const field::Field f(t.model());
    field::Evaluator ev(f);
    const double b = iso_distance(1.0, 0.5);
    for (const glm::dvec3 p : {glm::dvec3(2.0 + b, 0, 0), glm::dvec3(0, 2.0 - b, 0), glm::dvec3(2.0, 0, b)}) {
        const field::Curvature k = ev.curvature(p);
        const double g = glm::length(k.gradient);
        const double trace = k.hessian[0][0] + k.hessian[1][1] + k.hessian[2][2];
        const double gamma = 0.5 * (trace / g - glm::dot(k.gradient, k.hessian * k.gradient) / (g * g * g));
        CHECK(gamma == Approx(-k.mean).epsilon(1e-9));
    }
}
