// Degenerate geometry through the whole system: tangent spheres, surface
// points where the gradient vanishes, creases meeting at corners, very thin
// primitives, a camera inside the model or looking along a crease,
// coincident primitives, zero-length lines and zero-area rectangles. For
// each, engine::run terminates, every traced point lies on the surface
// (|f − iso| ≤ 1e-4), and no point, visibility or statistic is NaN.

#include "engine/manager.hpp"
#include "field/evaluator.hpp"
#include "field/loader.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

using namespace smarticles;
using blackboard::FeatureKind;
using blackboard::Stage;
using field::NodeKind;

namespace {

// Radius of the iso-0.5 sphere of a point primitive of radius 1.
const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));

struct Outcome {
    engine::RunResult result;
    std::size_t traced_points = 0;
    std::size_t silhouette_points = 0, crease_points = 0;
    double worst_f = 0.0;
    double seconds = 0.0;
};

bool finite(const glm::dvec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

// Runs the engine on a model and checks what holds for every model: the run
// ends, nothing is NaN, traced points are on the surface.
Outcome run_checked(const field::Model& model, int resolution = 16) {
    const field::Field f(model);
    REQUIRE(finite(f.bounds().lo));
    REQUIRE(finite(f.bounds().hi));
    engine::EngineOptions opt;
    opt.resolution = resolution;
    Outcome o;
    const auto start = std::chrono::steady_clock::now();
    o.result = engine::run(model, f, opt);
    o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    CHECK_FALSE(o.result.partial);
    CHECK(std::isfinite(o.result.stats.wall_seconds));
    field::Evaluator ev(f);
    std::size_t nan_points = 0;
    for (const auto& l : o.result.lines) {
        CHECK(l.visible.size() == l.line.points.size());
        for (const glm::dvec3& p : l.line.points) {
            if (!finite(p)) {
                ++nan_points;
                continue;
            }
            if (l.line.stage != Stage::traced) continue;
            const double v = ev.value(p);
            CHECK(std::isfinite(v));
            o.worst_f = std::max(o.worst_f, std::abs(v - f.iso()));
            ++o.traced_points;
            if (l.line.kind == FeatureKind::silhouette) ++o.silhouette_points;
            if (l.line.kind == FeatureKind::crease) ++o.crease_points;
        }
    }
    CAPTURE(o.traced_points, o.silhouette_points, o.crease_points, o.worst_f, o.seconds);
    if (std::getenv("SMARTICLES_TEST_VERBOSE")) WARN("traced " << o.traced_points << " sil " << o.silhouette_points << " crease " << o.crease_points << " worst " << o.worst_f << " lines " << o.result.lines.size());
    CHECK(nan_points == 0);
    CHECK(o.worst_f <= 1e-4);
    return o;
}

field::Model from_json(const std::string& text) {
    field::LoadResult loaded = field::parse_model(text);
    return std::move(loaded.model);
}

void look(field::Model& m, glm::dvec3 eye, glm::dvec3 target = glm::dvec3(0.0)) {
    m.camera.eye = eye;
    m.camera.target = target;
    m.camera.up = {0.0, 1.0, 0.0};
}

}  // namespace

TEST_CASE("tangent spheres: a crease of zero length") {
    // Two iso spheres touching at the origin.
    test::TreeBuilder b;
    b.op(NodeKind::union_, {b.point({-kIsoRadius, 0, 0}, 1.0), b.point({kIsoRadius, 0, 0}, 1.0)});
    field::Model m = b.model();
    look(m, {0.3, 0.4, 4.0});
    const Outcome o = run_checked(m);
    CHECK(o.silhouette_points > 0);
}

TEST_CASE("the gradient vanishes on the surface: the pinch between two blended points") {
    // Blend of two points whose field at the midpoint is exactly iso: the
    // surface pinches to a point there, where ∇f = 0 (a saddle of f).
    const double h = std::sqrt(1.0 - std::cbrt(0.25));  // 2 (1 - h²)³ = 0.5
    test::TreeBuilder b;
    b.op(NodeKind::blend, {b.point({-h, 0, 0}, 1.0), b.point({h, 0, 0}, 1.0)});
    field::Model m = b.model();
    {
        const field::Field f(m);
        field::Evaluator ev(f);
        REQUIRE(ev.value({0, 0, 0}) == Approx(0.5).margin(1e-12));
        REQUIRE(glm::length(ev.sample({0, 0, 0}).gradient) < 1e-12);
    }
    look(m, {0.0, 0.0, 4.0});
    const Outcome o = run_checked(m);
    CHECK(o.silhouette_points > 0);
}

TEST_CASE("the gradient vanishes on the surface: the centre of a torus that closes up") {
    // A circle primitive whose field at its centre is exactly iso: the hole
    // of the torus shrinks to the centre, where ∇f = 0.
    const double ring = std::sqrt(1.0 - std::cbrt(0.5));  // f(centre) = (1 - ring²)³ = 0.5
    test::TreeBuilder b;
    b.circle({0, 0, 0}, {0, 0, 1}, ring, 1.0);
    field::Model m = b.model();
    look(m, {0.5, 0.7, 4.0});
    const Outcome o = run_checked(m);
    CHECK(o.silhouette_points > 0);
}

TEST_CASE("the gradient vanishes off the surface: four blended points around a saddle") {
    test::TreeBuilder b;
    b.op(NodeKind::blend, {b.point({-0.6, -0.6, 0}, 1.0), b.point({0.6, -0.6, 0}, 1.0),
                           b.point({-0.6, 0.6, 0}, 1.0), b.point({0.6, 0.6, 0}, 1.0)});
    field::Model m = b.model();
    look(m, {0.2, 0.3, 4.0});
    run_checked(m);
}

TEST_CASE("creases meeting at corners: three mutually overlapping spheres") {
    test::TreeBuilder b;
    b.op(NodeKind::union_,
         {b.point({0, 0.35, 0}, 1.0), b.point({-0.3, -0.175, 0}, 1.0), b.point({0.3, -0.175, 0}, 1.0)});
    field::Model m = b.model();
    look(m, {0.3, 0.2, 4.0});
    const Outcome o = run_checked(m);
    CHECK(o.crease_points > 0);
}

TEST_CASE("creases meeting at corners: the intersection of three cylinders") {
    // The Steinmetz solid: twelve creases meeting three at a time at eight corners.
    field::Model m = from_json(R"({"root": {"op": "intersection", "children": [
        {"prim": "line", "a": [-1, 0, 0], "b": [1, 0, 0], "radius": 1},
        {"prim": "line", "a": [0, -1, 0], "b": [0, 1, 0], "radius": 1},
        {"prim": "line", "a": [0, 0, -1], "b": [0, 0, 1], "radius": 1}]}})");
    look(m, {2.0, 1.6, 3.0});
    const Outcome o = run_checked(m);
    CHECK(o.crease_points > 0);
}

// A box made of three intersected rect slabs (radii r.x, r.y, r.z, each
// slab's rect larger than the box), moved by a transform: its twelve edges
// are creases, meeting three at a time at its eight corners.
struct SlabBox {
    glm::dvec3 radii{0.4};
    glm::dvec3 rotate_deg{0.0};
    double scale = 1.0;
    glm::dvec3 translate{0.0};

    // Half the box's edge along each local axis: the slab of radius r has
    // f = (1 - z²/r²)³, iso 0.5 at |z| = r·kIsoRadius.
    glm::dvec3 half() const { return radii * kIsoRadius; }
    glm::dmat3 rotation() const {
        const glm::dvec3 r = glm::radians(rotate_deg);
        return glm::dmat3(glm::rotate(glm::dmat4(1.0), r.z, glm::dvec3(0, 0, 1)) *
                          glm::rotate(glm::dmat4(1.0), r.y, glm::dvec3(0, 1, 0)) *
                          glm::rotate(glm::dmat4(1.0), r.x, glm::dvec3(1, 0, 0)));
    }
    glm::dvec3 world(const glm::dvec3& local) const { return translate + scale * (rotation() * local); }
    // The bounding box's diagonal, rotation apart.
    double diagonal() const { return 2.0 * scale * glm::length(half()); }

    field::Model model() const {
        auto v = [](glm::dvec3 p) { return "[" + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) + "]"; };
        auto slab = [&](glm::dvec3 u, glm::dvec3 w, double r) {
            return R"({"prim": "rect", "center": [0, 0, 0], "u": )" + v(u) + R"(, "v": )" + v(w) +
                   R"(, "radius": )" + std::to_string(r) + "}";
        };
        const double big = 2.5 * std::max({radii.x, radii.y, radii.z});
        const std::string text = R"({"root": {"op": "transform", "rotate_deg": )" + v(rotate_deg) +
                                 R"(, "scale": )" + std::to_string(scale) + R"(, "translate": )" + v(translate) +
                                 R"(, "child": {"op": "intersection", "children": [)" +
                                 slab({0, big, 0}, {0, 0, big}, radii.x) + ", " + slab({big, 0, 0}, {0, 0, big}, radii.y) +
                                 ", " + slab({big, 0, 0}, {0, big, 0}, radii.z) + "]}}}";
        field::Model m = from_json(text);
        look(m, world(glm::dvec3(5.0, 4.0, 7.5) * half()), world(glm::dvec3(0.0)));
        return m;
    }
    struct Edge {
        glm::dvec3 a, b;
    };
    std::vector<Edge> edges() const {
        std::vector<Edge> out;
        const glm::dvec3 h = half();
        for (int axis = 0; axis < 3; ++axis)
            for (int s = 0; s < 4; ++s) {
                glm::dvec3 a = h, b = h;
                a[axis] = -h[axis];
                const int i = (axis + 1) % 3, j = (axis + 2) % 3;
                a[i] = b[i] = (s & 1) ? h[i] : -h[i];
                a[j] = b[j] = (s & 2) ? h[j] : -h[j];
                out.push_back({world(a), world(b)});
            }
        return out;
    }
};

// Where p projects onto the segment (0 to 1, clamped) and how far it is.
std::pair<double, double> along(const SlabBox::Edge& e, const glm::dvec3& p) {
    const glm::dvec3 d = e.b - e.a;
    const double t = std::clamp(glm::dot(p - e.a, d) / glm::dot(d, d), 0.0, 1.0);
    return {t, glm::length(p - (e.a + t * d))};
}

// The traced creases against the box's edges: every crease point within ε
// of an edge (0.5 % of the box's diagonal), and each edge followed by traced
// crease segments, both ends within ε of it, over 90 % of its length.
void check_edges_traced(const SlabBox& box, int resolution = 16) {
    const field::Model m = box.model();
    {
        // The test's geometry is the field's: the face centres are on the surface.
        const field::Field f(m);
        field::Evaluator ev(f);
        for (int axis = 0; axis < 3; ++axis)
            for (double sign : {-1.0, 1.0}) {
                glm::dvec3 c(0.0);
                c[axis] = sign * box.half()[axis];
                REQUIRE(ev.value(box.world(c)) == Approx(0.5).margin(1e-9));
            }
    }
    const Outcome o = run_checked(m, resolution);
    const double eps = 0.005 * box.diagonal();
    const std::vector<SlabBox::Edge> edges = box.edges();
    std::vector<std::vector<std::pair<double, double>>> covered(edges.size());
    std::size_t crease_points = 0, off_edge = 0;
    double worst = 0.0;
    for (const auto& l : o.result.lines) {
        if (l.line.stage != Stage::traced || l.line.kind != FeatureKind::crease) continue;
        const auto& pts = l.line.points;
        for (std::size_t k = 0; k < pts.size(); ++k) {
            double nearest = std::numeric_limits<double>::infinity();
            for (const auto& e : edges) nearest = std::min(nearest, along(e, pts[k]).second);
            ++crease_points;
            worst = std::max(worst, nearest);
            if (nearest > eps) ++off_edge;
            const std::size_t next = k + 1 < pts.size() ? k + 1 : (l.line.closed ? 0 : pts.size());
            if (next == pts.size() || next == k) continue;
            for (std::size_t e = 0; e < edges.size(); ++e) {
                const auto [t0, d0] = along(edges[e], pts[k]);
                const auto [t1, d1] = along(edges[e], pts[next]);
                if (d0 <= eps && d1 <= eps) covered[e].push_back(std::minmax(t0, t1));
            }
        }
    }
    CAPTURE(eps, crease_points, off_edge, worst, o.result.lines.size());
    CHECK(crease_points > 0);
    CHECK(off_edge == 0);
    std::size_t traced_edges = 0;
    double least = 1.0;
    for (std::size_t e = 0; e < edges.size(); ++e) {
        auto& iv = covered[e];
        std::sort(iv.begin(), iv.end());
        double length = 0.0, end = 0.0;
        for (const auto& [a, b] : iv) {
            if (b <= end) continue;
            length += b - std::max(a, end);
            end = b;
        }
        CAPTURE(e, length);
        CHECK(length >= 0.9);
        traced_edges += length >= 0.9;
        least = std::min(least, length);
    }
    if (std::getenv("SMARTICLES_TEST_VERBOSE"))
        WARN("edges traced " << traced_edges << " / 12 (the least covered over " << least << " of its length), crease points "
                             << crease_points << ", worst distance " << worst << " (eps " << eps << ")");
}

TEST_CASE("creases meeting at corners: the edges of boxes made of three slabs are traced") {
    SECTION("a cube, axis-aligned") { check_edges_traced({}); }
    SECTION("a larger cube, rotated and moved") {
        check_edges_traced({glm::dvec3(1.0), {30.0, 45.0, 10.0}, 1.0, {0.3, -0.2, 0.5}});
    }
    SECTION("a small cube, scaled up by the transform and turned about one axis") {
        check_edges_traced({glm::dvec3(0.15), {0.0, 0.0, 20.0}, 2.5, {0.0, 0.0, 0.0}});
    }
    SECTION("a box of three different edges, turned") {
        check_edges_traced({{0.3, 0.5, 0.8}, {-20.0, 15.0, 65.0}, 1.0, {0.0, 0.1, 0.0}});
    }
}

TEST_CASE("very thin primitives") {
    SECTION("a needle: a line of radius 0.05 and length 2") {
        field::Model m = from_json(
            R"({"root": {"prim": "line", "a": [-1, 0, 0], "b": [1, 0, 0], "radius": 0.05}})");
        look(m, {0.3, 0.4, 3.0});
        CHECK(run_checked(m).silhouette_points > 0);
    }
    SECTION("a sheet: a disc of radius 1 with an influence radius of 0.05") {
        field::Model m = from_json(
            R"({"root": {"prim": "disc", "center": [0, 0, 0], "normal": [0, 0, 1], "disc_radius": 1,
                         "radius": 0.05}})");
        look(m, {0.5, 0.6, 3.0});
        CHECK(run_checked(m).silhouette_points > 0);
    }
    SECTION("thinner than a voxel: a line of radius 0.01 (drawn from --res 128 on)") {
        field::Model m = from_json(
            R"({"root": {"prim": "line", "a": [-1, 0, 0], "b": [1, 0, 0], "radius": 0.01}})");
        look(m, {0.3, 0.4, 3.0});
        run_checked(m);
        CHECK(run_checked(m, 128).silhouette_points > 0);
    }
    SECTION("a thin line unioned with a sphere twenty times its radius") {
        field::Model m = from_json(R"({"root": {"op": "union", "children": [
            {"prim": "point", "center": [0, 0, 0], "radius": 1},
            {"prim": "line", "a": [0, 0, 0], "b": [1.5, 0, 0], "radius": 0.05}]}})");
        look(m, {0.3, 0.4, 4.0});
        CHECK(run_checked(m).silhouette_points > 0);
    }
}

TEST_CASE("a field that overflows: a Ricci blend of exponent 1e308") {
    // (A fuzzer's find.) The blend's Hessian was not a number where the
    // field is below 1, and the explorers' steps, predicted with it,
    // proposed points that were not numbers, whose voxel keys were integer
    // conversions out of range (UBSan). Now the Hessian is the operand's,
    // and a point that is not a number has a voxel no board holds
    // (Blackboard::key_of). The run ends and writes no point that is not
    // finite.
    const field::Model m = from_json(R"({"root": {"op": "ricci", "n": 1e308, "children": [
        {"prim": "point", "center": [0, 0, 0], "radius": 1}]}})");
    const field::Field f(m);
    engine::EngineOptions opt;
    opt.resolution = 6;
    const engine::RunResult r = engine::run(m, f, opt);
    for (const auto& l : r.lines)
        for (const glm::dvec3& p : l.line.points) CHECK(finite(p));
}

TEST_CASE("a camera inside the model") {
    field::Model m = from_json(R"({"root": {"op": "union", "children": [
        {"prim": "point", "center": [0, 0, 0], "radius": 2},
        {"prim": "point", "center": [1, 0, 0], "radius": 2}]}})");
    look(m, {0.2, 0.1, 0.0}, {0.2, 0.1, -1.0});  // the eye is inside both spheres
    run_checked(m);
}

TEST_CASE("a camera looking along a crease") {
    // The crease circle of two spheres lies in the plane x = 0; an eye in that
    // plane sees it edge-on, its tangent along the view at two points.
    field::Model m = from_json(R"({"root": {"op": "union", "children": [
        {"prim": "point", "center": [-0.3, 0, 0], "radius": 1},
        {"prim": "point", "center": [0.3, 0, 0], "radius": 1}]}})");
    look(m, {0.0, 0.0, 4.0});
    const Outcome o = run_checked(m);
    CHECK(o.crease_points > 0);
}

TEST_CASE("a camera looking along the axis of two spheres") {
    // The crease circle is seen face-on behind the nearer sphere.
    field::Model m = from_json(R"({"root": {"op": "union", "children": [
        {"prim": "point", "center": [0, 0, -0.3], "radius": 1},
        {"prim": "point", "center": [0, 0, 0.3], "radius": 1}]}})");
    look(m, {0.0, 0.0, 4.0});
    run_checked(m);
}

TEST_CASE("coincident primitives") {
    SECTION("a union of two identical spheres (ties everywhere)") {
        test::TreeBuilder b;
        b.op(NodeKind::union_, {b.point({0, 0, 0}, 1.0), b.point({0, 0, 0}, 1.0)});
        field::Model m = b.model();
        look(m, {0.3, 0.4, 3.0});
        const Outcome o = run_checked(m);
        CHECK(o.silhouette_points > 0);
    }
    SECTION("a blend of two identical lines") {
        test::TreeBuilder b;
        b.op(NodeKind::blend, {b.line({-1, 0, 0}, {1, 0, 0}, 0.6), b.line({-1, 0, 0}, {1, 0, 0}, 0.6)});
        field::Model m = b.model();
        look(m, {0.3, 0.4, 4.0});
        run_checked(m);
    }
    SECTION("an intersection of a sphere with itself") {
        test::TreeBuilder b;
        b.op(NodeKind::intersection, {b.point({0, 0, 0}, 1.0), b.point({0, 0, 0}, 1.0)});
        field::Model m = b.model();
        look(m, {0.3, 0.4, 3.0});
        run_checked(m);
    }
}

TEST_CASE("zero-length lines") {
    SECTION("a line whose ends coincide is a sphere") {
        field::Model m =
            from_json(R"({"root": {"prim": "line", "a": [0.5, 0, 0], "b": [0.5, 0, 0], "radius": 1}})");
        const field::Field f(m);
        field::Evaluator ev(f);
        CHECK(ev.value({0.5 + kIsoRadius, 0, 0}) == Approx(0.5).margin(1e-12));
        look(m, {0.5, 0.4, 3.0}, {0.5, 0, 0});
        const Outcome o = run_checked(m);
        CHECK(o.silhouette_points > 0);
    }
    SECTION("unioned with a sphere") {
        field::Model m = from_json(R"({"root": {"op": "union", "children": [
            {"prim": "point", "center": [0, 0, 0], "radius": 1},
            {"prim": "line", "a": [0.6, 0, 0], "b": [0.6, 0, 0], "radius": 1}]}})");
        look(m, {0.3, 0.4, 4.0});
        run_checked(m);
    }
}

TEST_CASE("zero-area rectangles") {
    // The loader refuses a rect whose u and v are parallel; a tree built in
    // code may hold one, and it acts as the segment c ± (|u| + |v|) d.
    SECTION("parallel u and v") {
        test::TreeBuilder b;
        b.rect({0, 0, 0}, {0.5, 0, 0}, {0.25, 0, 0}, 0.8);
        field::Model m = b.model();
        const field::Field f(m);
        field::Evaluator ev(f);
        // The segment from -0.75 to 0.75 along x: on its end the field is the weight.
        CHECK(ev.value({0.75, 0, 0}) == Approx(1.0));
        CHECK(ev.value({0, 0.8 * kIsoRadius, 0}) == Approx(0.5).margin(1e-12));
        CHECK(std::isfinite(ev.sample({0.1, 0.2, 0.3}).gradient.x));
        look(m, {0.3, 0.4, 3.0});
        const Outcome o = run_checked(m);
        CHECK(o.silhouette_points > 0);
    }
    SECTION("u and v both zero: a point") {
        test::TreeBuilder b;
        b.rect({0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 1.0);
        field::Model m = b.model();
        const field::Field f(m);
        field::Evaluator ev(f);
        CHECK(ev.value({kIsoRadius, 0, 0}) == Approx(0.5).margin(1e-12));
        look(m, {0.3, 0.4, 3.0});
        run_checked(m);
    }
    SECTION("a rect of nearly zero height, in JSON") {
        field::Model m = from_json(
            R"({"root": {"prim": "rect", "center": [0, 0, 0], "u": [1, 0, 0], "v": [0, 1e-9, 0], "radius": 0.5}})");
        look(m, {0.3, 0.4, 3.0});
        run_checked(m);
    }
}
