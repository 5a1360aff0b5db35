// Curvature of closed-form surfaces, from the closed-form Hessian and from
// the numerical reference: spheres (H = 1/r, K = 1/r²), a scaled sphere
// through a transform, a cylinder (1/r and 0), a torus at its outer and inner
// equators, and the flat faces of a rounded slab and a disc (0).

#include "field/evaluator.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace smarticles;
using test::TreeBuilder;

namespace {

double iso_distance(double radius, double iso) { return radius * std::sqrt(1.0 - std::cbrt(iso)); }

enum class Method { closed_form, numerical };

field::Curvature curvature(field::Evaluator& ev, Method m, const glm::dvec3& p) {
    return m == Method::closed_form ? ev.curvature(p) : ev.curvature_numerical(p);
}

// The closed form is exact up to rounding; central differences are within
// about 1e-9 of it.
double tolerance(Method m) { return m == Method::closed_form ? 1e-11 : 1e-6; }

const char* name(Method m) { return m == Method::closed_form ? "closed form" : "numerical"; }

}  // namespace

TEST_CASE("Evaluator::curvature of a sphere") {
    const Method method = GENERATE(Method::closed_form, Method::numerical);
    const double R = GENERATE(0.7, 2.0);
    const double eps = tolerance(method);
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
        const field::Curvature k = curvature(ev, method, c + r * d);
        CAPTURE(name(method), R, i, k.mean, k.gaussian, k.k1, k.k2);
        REQUIRE(k.valid);
        CHECK(k.mean == Approx(1.0 / r).epsilon(eps));
        CHECK(k.gaussian == Approx(1.0 / (r * r)).epsilon(eps));
        CHECK(k.k1 == Approx(1.0 / r).epsilon(eps));
        CHECK(k.k2 == Approx(1.0 / r).epsilon(eps));
        // Principal directions are tangent and orthonormal.
        CHECK(std::abs(glm::dot(k.dir1, d)) < 1e-6);
        CHECK(std::abs(glm::dot(k.dir2, d)) < 1e-6);
        CHECK(std::abs(glm::dot(k.dir1, k.dir2)) < 1e-9);
    }
}

TEST_CASE("Evaluator::curvature of a sphere scaled by a transform") {
    // A transform of scale s maps a sphere of radius r to one of radius s·r:
    // the curvature divides by s (H = Rᵀ H_q R / s² over |∇f| = |∇_q f|/s).
    const Method method = GENERATE(Method::closed_form, Method::numerical);
    const double eps = tolerance(method);
    TreeBuilder b;
    const auto p = b.point({0.1, -0.2, 0.3}, 1.0);
    field::WarpParams w;
    w.scale = 2.5;
    w.rotate_deg = {30, -20, 70};
    w.translate = {1, 2, -1};
    b.warp(field::NodeKind::transform, w, p);
    const field::Field f(b.model());
    field::Evaluator ev(f);
    const double r = 2.5 * iso_distance(1.0, 0.5);
    const glm::dvec3 image = f.primitive_anchor(0);  // the centre through the transform
    std::mt19937 rng(5);
    std::normal_distribution<double> n;
    for (int i = 0; i < 20; ++i) {
        const glm::dvec3 d = glm::normalize(glm::dvec3{n(rng), n(rng), n(rng)});
        const field::Curvature k = curvature(ev, method, image + r * d);
        CAPTURE(name(method), i, k.k1, k.k2);
        CHECK(k.k1 == Approx(1.0 / r).epsilon(eps));
        CHECK(k.k2 == Approx(1.0 / r).epsilon(eps));
    }
}

TEST_CASE("Evaluator::curvature of a cylinder") {
    // A segment's interior: a cylinder of radius r, k1 = 1/r around the
    // axis, k2 = 0 along it.
    const Method method = GENERATE(Method::closed_form, Method::numerical);
    const double eps = tolerance(method);
    const glm::dvec3 a(-2, 0.5, 0.1), bb(2, -0.5, 0.4);
    TreeBuilder b;
    b.line(a, bb, 1.2);
    const field::Field f(b.model());
    field::Evaluator ev(f);
    const double r = iso_distance(1.2, 0.5);
    const glm::dvec3 axis = glm::normalize(bb - a);
    const glm::dvec3 e1 = glm::normalize(glm::cross(axis, glm::dvec3(0, 0, 1)));
    const glm::dvec3 e2 = glm::cross(axis, e1);
    for (const double s : {0.2, 0.45, 0.7}) {
        for (const double phi : {0.0, 1.0, 2.5, 4.4}) {
            const glm::dvec3 radial = std::cos(phi) * e1 + std::sin(phi) * e2;
            const field::Curvature k = curvature(ev, method, a + s * (bb - a) + r * radial);
            CAPTURE(name(method), s, phi, k.k1, k.k2);
            REQUIRE(k.valid);
            CHECK(k.k1 == Approx(1.0 / r).epsilon(eps));
            CHECK(std::abs(k.k2) < eps);
            CHECK(std::abs(k.gaussian) < eps);
            CHECK(std::abs(std::abs(glm::dot(k.dir2, axis)) - 1.0) < 1e-6);
        }
    }
}

TEST_CASE("Evaluator::curvature of a torus at its equators") {
    // Ring a in the xy-plane, tube radius b: outer equator k = 1/b (around
    // the tube, direction z) and 1/(a+b) (along the ring); inner equator
    // 1/b and −1/(a−b), a saddle.
    const Method method = GENERATE(Method::closed_form, Method::numerical);
    const double eps = tolerance(method);
    const double a = 2.0, R = 1.0, b = iso_distance(R, 0.5);
    TreeBuilder t;
    t.circle({0, 0, 0}, {0, 0, 1}, a, R);
    const field::Field f(t.model());
    field::Evaluator ev(f);
    for (double phi : {0.0, 0.7, 2.1, 4.0}) {
        const glm::dvec3 radial(std::cos(phi), std::sin(phi), 0.0);
        const glm::dvec3 along(-std::sin(phi), std::cos(phi), 0.0);
        CAPTURE(name(method), phi);
        SECTION("outer equator") {
            const field::Curvature k = curvature(ev, method, (a + b) * radial);
            REQUIRE(k.valid);
            CHECK(k.k1 == Approx(1.0 / b).epsilon(eps));
            CHECK(k.k2 == Approx(1.0 / (a + b)).epsilon(eps));
            CHECK(k.mean == Approx(0.5 * (1.0 / b + 1.0 / (a + b))).epsilon(eps));
            CHECK(k.gaussian == Approx(1.0 / (b * (a + b))).epsilon(eps));
            CHECK(std::abs(k.dir1.z) == Approx(1.0).epsilon(1e-6));
            CHECK(std::abs(glm::dot(k.dir2, along)) == Approx(1.0).epsilon(1e-6));
        }
        SECTION("inner equator") {
            const field::Curvature k = curvature(ev, method, (a - b) * radial);
            REQUIRE(k.valid);
            CHECK(k.k1 == Approx(1.0 / b).epsilon(eps));
            CHECK(k.k2 == Approx(-1.0 / (a - b)).epsilon(eps));
            CHECK(k.gaussian == Approx(-1.0 / (b * (a - b))).epsilon(eps));
            CHECK(k.gaussian < 0.0);
        }
    }
}

TEST_CASE("Evaluator::curvature is zero on flat faces") {
    // The faces of a rounded slab and of a disc are planes: the closed form
    // gives 0 up to rounding, where central differences leave noise.
    TreeBuilder b;
    const glm::dvec3 u(1.5, 0.2, 0.0), v(-0.1, 1.0, 0.3);
    b.rect({0.1, 0.2, 0.3}, u, v, 0.8);
    const field::Field slab(b.model());
    TreeBuilder d;
    d.disc({0, 0, 0}, {0.3, 0.2, 1.0}, 1.2, 0.6);
    const field::Field disc(d.model());
    const glm::dvec3 slab_n = glm::normalize(glm::cross(u, v));
    const glm::dvec3 disc_n = glm::normalize(glm::dvec3(0.3, 0.2, 1.0));
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> w(-0.9, 0.9);
    for (int i = 0; i < 30; ++i) {
        const glm::dvec3 on_slab = glm::dvec3(0.1, 0.2, 0.3) + w(rng) * u + w(rng) * v + iso_distance(0.8, 0.5) * slab_n;
        const glm::dvec3 t1 = glm::normalize(glm::cross(disc_n, glm::dvec3(1, 0, 0)));
        const glm::dvec3 t2 = glm::cross(disc_n, t1);
        const glm::dvec3 on_disc = 1.2 * (w(rng) * t1 + w(rng) * t2) / std::sqrt(2.0) - iso_distance(0.6, 0.5) * disc_n;
        for (auto [f, p] : {std::pair{&slab, on_slab}, std::pair{&disc, on_disc}}) {
            field::Evaluator ev(*f);
            const field::Curvature k = ev.curvature(p);
            CAPTURE(i, p.x, p.y, p.z, k.k1, k.k2, k.mean);
            REQUIRE(k.valid);
            CHECK(std::abs(k.value - 0.5) < 1e-12);
            CHECK(std::abs(k.k1) < 1e-12);
            CHECK(std::abs(k.k2) < 1e-12);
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
        for (const field::Curvature& k : {ev.curvature(p), ev.curvature_numerical(p)}) {
            const double g = glm::length(k.gradient);
            const double trace = k.hessian[0][0] + k.hessian[1][1] + k.hessian[2][2];
            const double gamma = 0.5 * (trace / g - glm::dot(k.gradient, k.hessian * k.gradient) / (g * g * g));
            CHECK(gamma == Approx(-k.mean).epsilon(1e-9));
        }
    }
}
