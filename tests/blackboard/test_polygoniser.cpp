// The continuation polygoniser against closed-form sphere unions.

#include "blackboard/mesh.hpp"
#include "blackboard/polygoniser.hpp"
#include "field/evaluator.hpp"
#include "tests/util/random_models.hpp"

#include <catch2/catch.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <map>
#include <numbers>
#include <random>

using namespace smarticles;
using namespace smarticles::blackboard;

namespace {

constexpr double kPi = std::numbers::pi;
const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));  // sphere radius / R at iso 0.5

struct Spheres {
    std::vector<glm::dvec3> centres;
    double R;
    field::Model model(field::NodeKind op = field::NodeKind::union_) const {
        test::TreeBuilder b;
        std::vector<std::uint32_t> kids;
        for (const auto& c : centres) kids.push_back(b.point(c, R));
        b.op(op, kids);
        return b.model();
    }
    double r() const { return kIsoRadius * R; }
    // Signed distance to the union of the spheres (exact on and outside it).
    double sdf(const glm::dvec3& x) const {
        double d = 1e300;
        for (const auto& c : centres) d = std::min(d, glm::length(x - c) - r());
        return d;
    }
};

// Area of the union of two spheres of radius r whose centres are d apart.
double two_sphere_area(double r, double d) {
    const double h = r - 0.5 * d;  // height of each cap inside the other sphere
    return 2.0 * (4.0 * kPi * r * r - 2.0 * kPi * r * h);
}

struct EdgeUse {
    int forward = 0, backward = 0;
};

// Closed and manifold: every edge is used once in each direction.
void check_closed_manifold(const Mesh& m) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, EdgeUse> edges;
    for (const auto& t : m.triangles)
        for (int e = 0; e < 3; ++e) {
            const std::uint32_t a = t[e], b = t[(e + 1) % 3];
            REQUIRE(a != b);
            if (a < b) ++edges[{a, b}].forward;
            else ++edges[{b, a}].backward;
        }
    std::size_t bad = 0;
    for (const auto& [k, u] : edges) bad += !(u.forward == 1 && u.backward == 1);
    CHECK(bad == 0);
    // Euler characteristic of a sphere-like closed surface.
    const long long chi = static_cast<long long>(m.positions.size()) - static_cast<long long>(edges.size()) +
                          static_cast<long long>(m.triangles.size());
    CHECK(chi == 2);
}

// One field polygonised at resolution 20 twice: refined crossings (a) and
// linear ones (b).
struct Both {
    Blackboard refined, linear;
    PolygonisationStats a, b;
    explicit Both(const field::Field& f) : refined(f.bounds(), {64, 20}), linear(f.bounds(), {64, 20}) {
        a = polygonise(f, refined);
        PolygoniserOptions o;
        o.refine = false;
        b = polygonise(f, linear, o);
    }
};

}  // namespace

TEST_CASE("polygonise: two overlapping spheres by union") {
    const Spheres s{{{-0.5, 0, 0}, {0.5, 0, 0}}, 2.0};
    const field::Model model = s.model();
    const field::Field f(model);
    Blackboard board(f.bounds(), {64, 40});
    const PolygonisationStats st = polygonise(f, board);
    const Mesh m = collect_mesh(board);
    CAPTURE(st.voxels, st.triangles, st.vertices, st.field_evaluations);
    REQUIRE(st.voxels > 100);
    CHECK(board.size() == st.voxels);
    CHECK(m.triangles.size() == st.triangles);
    CHECK(m.positions.size() == st.vertices);

    SECTION("closed and manifold") { check_closed_manifold(m); }
    SECTION("vertices on the surface, normals outward") {
        double worst = 0.0;
        for (std::size_t i = 0; i < m.positions.size(); ++i) {
            worst = std::max(worst, std::abs(s.sdf(m.positions[i])));
            // Outward: along the direction from the nearest centre.
            const glm::dvec3& p = m.positions[i];
            const glm::dvec3 c = glm::length(p - s.centres[0]) < glm::length(p - s.centres[1]) ? s.centres[0] : s.centres[1];
            REQUIRE(glm::dot(m.normals[i], glm::normalize(p - c)) > 0.9);
        }
        CHECK(worst <= 1e-4 * s.R);
    }
    SECTION("triangles face outward") {
        for (const auto& t : m.triangles) {
            const glm::dvec3 n = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
            const glm::dvec3 vn = m.normals[t[0]] + m.normals[t[1]] + m.normals[t[2]];
            if (glm::length(n) > 1e-12) REQUIRE(glm::dot(n, vn) > 0.0);
        }
    }
    SECTION("area within 2 % of the closed form at resolution 40") {
        const double exact = two_sphere_area(s.r(), 1.0);
        CAPTURE(m.area(), exact);
        CHECK(std::abs(m.area() - exact) <= 0.02 * exact);
    }
    SECTION("voxels hold corners, stats and triangles") {
        std::size_t with_triangles = 0;
        for (const VoxelKey& k : board.keys())
            board.read(k, [&](const Voxel& v) {
                REQUIRE(v.corners_sampled);
                REQUIRE(v.corners_inside > 0);
                REQUIRE(v.corners_inside < 8);
                REQUIRE(v.corner_stats.value.count == 8);
                REQUIRE(v.vertex_stats.value.count == v.vertices.size());
                with_triangles += !v.triangles.empty();
                for (const SamplePoint& p : v.vertices) {
                    REQUIRE(board.voxel_box(k).inflated(1e-9).contains(p.position));
                    // Curvature of a sphere away from the crease: H = 1/r.
                    if (std::abs(p.position.x) > 0.3)
                        REQUIRE(p.mean_curvature == Approx(1.0 / s.r()).epsilon(1e-3));
                }
            });
        CHECK(with_triangles == board.size());
    }
}

TEST_CASE("polygonise: linear interpolation is the cheaper, rougher option") {
    const Spheres s{{{-0.5, 0, 0}, {0.5, 0, 0}}, 2.0};
    const field::Model model = s.model();
    const field::Field f(model);
    Both both(f);
    const auto &a = both.a, &b = both.b;
    const Blackboard &refined = both.refined, &linear = both.linear;
    CHECK(a.voxels == b.voxels);
    CHECK(b.field_evaluations < a.field_evaluations);
    double worst_refined = 0.0, worst_linear = 0.0;
    for (const auto& p : collect_mesh(refined).positions) worst_refined = std::max(worst_refined, std::abs(s.sdf(p)));
    for (const auto& p : collect_mesh(linear).positions) worst_linear = std::max(worst_linear, std::abs(s.sdf(p)));
    CHECK(worst_refined <= 1e-4 * s.R);
    CHECK(worst_linear > 10.0 * worst_refined);
    check_closed_manifold(collect_mesh(linear));
}

TEST_CASE("polygonise: a refined crossing costs about two evaluations more than a linear one") {
    // Newton's method on the field from the root of the edge's cubic (corner
    // values and slopes), the last evaluation giving the vertex's gradient
    // and curvature; the crossing lands on iso to 1e-12.
    for (const unsigned seed : {3u, 4u, 5u}) {
        const field::Model model = test::sphere_cluster(6, seed, 2.0, 1.5);
        const field::Field f(model);
        Both both(f);
        const auto &a = both.a, &b = both.b;
        const Blackboard& refined = both.refined;
        REQUIRE(a.vertices == b.vertices);
        const double extra = double(a.field_evaluations - b.field_evaluations) / double(a.vertices);
        CAPTURE(seed, a.vertices, a.field_evaluations, b.field_evaluations, extra);
        // Measured 2.09–2.10; 2.94–2.96 by Newton from the linear guess, 5.9–6.0
        // by regula falsi from it.
        CHECK(extra <= 2.5);
        double worst = 0.0;
        for (const VoxelKey& k : refined.keys())
            refined.read(k, [&](const Voxel& v) {
                for (const SamplePoint& p : v.vertices) worst = std::max(worst, std::abs(p.value - f.iso()));
            });
        CHECK(worst <= 1e-12);
    }
}

TEST_CASE("polygonise: every connected component is found") {
    // Two disjoint spheres and a third blob, far apart.
    const Spheres s{{{-3, 0, 0}, {3, 0.5, 0}, {0, 4, 1}}, 1.5};
    const field::Model model = s.model(field::NodeKind::blend);
    const field::Field f(model);
    Blackboard board(f.bounds(), {64, 30});
    polygonise(f, board);
    const Mesh m = collect_mesh(board);
    std::vector<int> near(3, 0);
    for (const auto& p : m.positions)
        for (int i = 0; i < 3; ++i) near[i] += glm::length(p - s.centres[i]) < 1.5 * s.r();
    CHECK(near[0] > 50);
    CHECK(near[1] > 50);
    CHECK(near[2] > 50);
    const double sphere = 4.0 * kPi * s.r() * s.r();
    CHECK(m.area() == Approx(3.0 * sphere).epsilon(0.03));
}

TEST_CASE("polygonise: the same voxels and triangles for 1, 2 and 8 threads") {
    const field::Model model = test::sphere_cluster(12, 21, 3.0, 1.0);
    const field::Field f(model);
    // Allow more threads than cores: 8 threads must oversubscribe on small machines.
    tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 8);
    auto run = [&](int threads) {
        Blackboard board(f.bounds(), {64, 24});
        tbb::task_arena arena(threads);
        arena.execute([&] { polygonise(f, board); });
        std::vector<std::pair<VoxelKey, std::vector<double>>> out;
        for (const VoxelKey& k : board.keys())
            board.read(k, [&](const Voxel& v) {
                std::vector<double> data;
                for (const Triangle& t : v.triangles)
                    for (auto i : t.v) {
                        data.push_back(v.vertices[i].position.x);
                        data.push_back(v.vertices[i].position.y);
                        data.push_back(v.vertices[i].position.z);
                    }
                out.emplace_back(k, std::move(data));
            });
        return out;
    };
    const auto one = run(1);
    REQUIRE(one.size() > 200);
    CHECK(run(2) == one);
    CHECK(run(8) == one);
}

TEST_CASE("polygonise: the voxel limit is explicit") {
    const Spheres s{{{0, 0, 0}}, 1.0};
    const field::Model model = s.model();
    const field::Field f(model);
    Blackboard board(f.bounds(), {64, 40});
    PolygoniserOptions o;
    o.max_voxels = 100;
    CHECK_THROWS_AS(polygonise(f, board, o), std::length_error);
}

TEST_CASE("polygonise: a primitive smaller than a voxel is seeded from one crossing") {
    // A ball and 40 small ones around it, each small one's support less
    // than a voxel across: every crossing of a small ball lies within the
    // block of voxels around any one of them, so its rays stop at the first
    // crossing found. The big ball's surface is found as before.
    test::TreeBuilder b;
    std::vector<std::uint32_t> kids{b.point({0, 0, 0}, 3.0)};
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 40; ++i) {
        const glm::dvec3 d = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
        kids.push_back(b.point((3.0 * kIsoRadius + 0.5) * d, 0.08));
    }
    b.op(field::NodeKind::blend, kids);
    const field::Model model = b.model();
    const field::Field f(model);
    Blackboard board(f.bounds(), {64, 20});
    REQUIRE(f.primitive_support(1).diagonal() < board.voxel_size());
    const PolygonisationStats st = polygonise(f, board);
    const Mesh m = collect_mesh(board);
    const double r = 3.0 * kIsoRadius;
    CHECK(m.area() == Approx(4.0 * kPi * r * r).epsilon(0.03));
    CAPTURE(st.field_evaluations);
    // Measured 5 303; 7 536 when every small ball casts all 14 rays.
    CHECK(st.field_evaluations < 6000);
}
