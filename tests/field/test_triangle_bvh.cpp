// Ray casts against triangles (field::TriangleBvh) on a unit cube whose
// twelve triangles face outwards: the hits along a ray, in order, with
// the side each is crossed from, against the closed form.

#include "field/triangle_bvh.hpp"

#include <catch2/catch.hpp>
#include <tbb/parallel_for.h>

#include <array>
#include <random>
#include <stdexcept>
#include <vector>

using namespace smarticles;
using Hit = field::TriangleBvh::Hit;

namespace {

// The cube [0, 1]³, two triangles a face, (v1 − v0) × (v2 − v0) outwards.
void unit_cube(std::vector<glm::dvec3>& v, std::vector<std::array<std::uint32_t, 3>>& t) {
    for (int i = 0; i < 8; ++i) v.push_back({i & 1, (i >> 1) & 1, (i >> 2) & 1});
    // Each face as four corners counter-clockwise seen from outside.
    const std::array<std::array<std::uint32_t, 4>, 6> faces = {{
        {0, 2, 3, 1},  // z = 0, outward −z
        {4, 5, 7, 6},  // z = 1
        {0, 1, 5, 4},  // y = 0
        {2, 6, 7, 3},  // y = 1
        {0, 4, 6, 2},  // x = 0
        {1, 3, 7, 5},  // x = 1
    }};
    for (const auto& f : faces) {
        t.push_back({f[0], f[1], f[2]});
        t.push_back({f[0], f[2], f[3]});
    }
}

}  // namespace

TEST_CASE("a triangle BVH gives a ray's hits in order, with the side each is crossed from") {
    std::vector<glm::dvec3> v;
    std::vector<std::array<std::uint32_t, 3>> t;
    unit_cube(v, t);
    // The winding really faces outwards.
    for (const auto& tri : t) {
        const glm::dvec3 n = glm::cross(v[tri[1]] - v[tri[0]], v[tri[2]] - v[tri[0]]);
        const glm::dvec3 c = (v[tri[0]] + v[tri[1]] + v[tri[2]]) / 3.0;
        REQUIRE(glm::dot(n, c - glm::dvec3(0.5)) > 0.0);
    }
    const field::TriangleBvh bvh(v, t);
    CHECK(bvh.size() == 12);
    std::array<Hit, 4> out{};
    // Through the cube along +x at (y, z) = (0.3, 0.6): in at x = 0, out at x = 1.
    const glm::dvec3 o(-1.0, 0.3, 0.6), d(1.0, 0.0, 0.0);
    REQUIRE(bvh.hits(o, d, 0.0, 10.0, out) == 2);
    CHECK(out[0].t == Approx(1.0).margin(1e-6));
    CHECK(out[0].entering);
    CHECK(out[1].t == Approx(2.0).margin(1e-6));
    CHECK_FALSE(out[1].entering);
    // From inside: only the way out; limited to t < 1.5: nothing.
    REQUIRE(bvh.hits(o, d, 1.5, 10.0, out) == 1);
    CHECK_FALSE(out[0].entering);
    CHECK(bvh.hits(o, d, 0.0, 0.9, out) == 0);
    // At most as many as asked for.
    CHECK(bvh.hits(o, d, 0.0, 10.0, std::span<Hit>(out.data(), 1)) == 1);
    // Beside the cube: none.
    CHECK(bvh.hits({-1.0, 1.3, 0.6}, d, 0.0, 10.0, out) == 0);
    // Diagonally, random rays through the cube's centre: in where the ray
    // meets the first face plane it crosses, out at the last.
    std::mt19937 rng(3);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int i = 0; i < 100; ++i) {
        const glm::dvec3 dir = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
        const glm::dvec3 from = glm::dvec3(0.5) - 3.0 * dir;
        // The slab method: t where the ray enters and leaves [0, 1]³.
        double t0 = -1e300, t1 = 1e300;
        for (int a = 0; a < 3; ++a) {
            const double u = (0.0 - from[a]) / dir[a], w = (1.0 - from[a]) / dir[a];
            t0 = std::max(t0, std::min(u, w));
            t1 = std::min(t1, std::max(u, w));
        }
        REQUIRE(bvh.hits(from, dir, 0.0, 10.0, out) == 2);
        CHECK(out[0].t == Approx(t0).margin(1e-5));
        CHECK(out[0].entering);
        CHECK(out[1].t == Approx(t1).margin(1e-5));
        CHECK_FALSE(out[1].entering);
    }
}

TEST_CASE("a triangle BVH answers many threads at once as it answers one") {
    std::vector<glm::dvec3> v;
    std::vector<std::array<std::uint32_t, 3>> t;
    unit_cube(v, t);
    const field::TriangleBvh bvh(v, t);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.5, 1.5);
    std::vector<glm::dvec3> origins(4000);
    for (auto& o : origins) o = {u(rng), u(rng), -2.0};
    auto cast = [&](std::size_t i) {
        std::array<Hit, 2> out{};
        const std::size_t n = bvh.hits(origins[i], {0.0, 0.0, 1.0}, 0.0, 10.0, out);
        return n == 0 ? -1.0 : out[0].t + 10.0 * static_cast<double>(n);
    };
    std::vector<double> serial(origins.size()), parallel(origins.size());
    for (std::size_t i = 0; i < origins.size(); ++i) serial[i] = cast(i);
    tbb::parallel_for(std::size_t{0}, origins.size(), [&](std::size_t i) { parallel[i] = cast(i); });
    CHECK(serial == parallel);
    // Every ray whose origin lies over the cube's face goes through it.
    std::size_t through = 0, over = 0;
    for (std::size_t i = 0; i < origins.size(); ++i) {
        through += serial[i] > 0.0;
        over += origins[i].x > 0.0 && origins[i].x < 1.0 && origins[i].y > 0.0 && origins[i].y < 1.0;
    }
    CHECK(through == over);
    CHECK(over > 800);
}

TEST_CASE("a triangle BVH refuses an index out of range and casts nothing without triangles") {
    std::vector<glm::dvec3> v{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const std::vector<std::array<std::uint32_t, 3>> bad{{0, 1, 3}};
    CHECK_THROWS_AS(field::TriangleBvh(v, bad), std::invalid_argument);
    const field::TriangleBvh empty(v, {});
    std::array<Hit, 2> out{};
    CHECK(empty.hits({0.2, 0.2, -1.0}, {0, 0, 1}, 0.0, 10.0, out) == 0);
    const field::TriangleBvh one(v, std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}});
    REQUIRE(one.hits({0.2, 0.2, -1.0}, {0, 0, 1}, 0.0, 10.0, out) == 1);
    CHECK(out[0].t == Approx(1.0).margin(1e-6));
    CHECK_FALSE(out[0].entering);  // along +z, from the back of (v1 − v0) × (v2 − v0) = +z to its front
}
