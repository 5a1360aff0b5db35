// The illustration stage against what can be checked exactly:
// - every stroke and stipple point lies on the surface;
// - lighting: with lt = ut = 0 nothing is drawn where n·l > 0; stipples are
//   denser where the surface is darker;
// - no visible point faces away from the eye, and visibility is the
//   field's own hidden-line test;
// - the dense-region termination spaces the strokes;
// - short strokes from path subsets have 2·half + 1 points;
// - the output is the same for 1 and 2 threads, and changes with the seed.

#include "engine/features_json.hpp"
#include "engine/manager.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>
#include <tbb/task_arena.h>

#include <cmath>

using namespace smarticles;
using blackboard::StrokeDirection;
using blackboard::StrokeStyle;

namespace {

/// Two blended spheres and a third apart, lit from the upper left front.
field::Model scene() {
    test::TreeBuilder b;
    const auto s0 = b.point({-0.6, 0, 0}, 1.2);
    const auto s1 = b.point({0.6, 0.2, 0}, 1.1);
    const auto s2 = b.point({0.0, -1.6, 0.3}, 0.9);
    b.op(field::NodeKind::blend, {s0, s1, s2});
    field::Model m = b.model();
    m.camera.eye = {0.3, 0.4, 6.0};
    m.camera.target = {0, -0.2, 0};
    m.camera.width = m.camera.height = 400;
    m.lights = {field::Light{{-4.0, 5.0, 4.0}}};
    return m;
}

engine::StrokeFamily hatching() {
    engine::StrokeFamily f;
    f.name = "hatching";
    f.direction = StrokeDirection::principal2;
    f.style = StrokeStyle::long_;
    f.density = 2.0;
    f.steps = 4;
    f.step_scale = 0.5;
    return f;
}

engine::StrokeFamily stipples() {
    engine::StrokeFamily f;
    f.name = "stipples";
    f.direction = StrokeDirection::wander;
    f.style = StrokeStyle::stipple;
    f.density = 3.0;
    f.steps = 5;
    f.step_scale = 0.5;
    f.spacing = 0.08;
    f.spacing_limit = 1;
    f.lighting = {true, -0.3, 0.8};
    return f;
}

engine::RunResult run_with(const field::Model& m, const field::Field& f, std::vector<engine::StrokeFamily> families,
                           std::uint64_t seed = 1) {
    engine::EngineOptions o;
    o.seed = seed;
    o.illustration.strokes = std::move(families);
    return engine::run(m, f, o);
}

double n_dot_l(const field::Model& m, const glm::dvec3& p, const glm::dvec3& n) {
    return glm::dot(n, glm::normalize(m.lights[0].position - p));
}

}  // namespace

TEST_CASE("stroke and stipple points lie on the surface, and face the eye where visible") {
    const field::Model m = scene();
    const field::Field f(m);
    field::Evaluator ev(f);
    for (const auto& fam : {hatching(), stipples()}) {
        CAPTURE(fam.name);
        const engine::RunResult r = run_with(m, f, {fam});
        REQUIRE(r.strokes.size() > 20);
        std::size_t visible = 0;
        for (const blackboard::Stroke& s : r.strokes) {
            REQUIRE(s.points.size() == s.visible.size());
            REQUIRE(s.points.size() == s.normals.size());
            CHECK(s.style == fam.style);
            for (std::size_t i = 0; i < s.points.size(); ++i) {
                const field::Sample x = ev.sample(s.points[i]);
                REQUIRE(std::abs(x.value - m.iso) <= 1e-4);
                // The normal is the field's, outward.
                REQUIRE(glm::dot(s.normals[i], -glm::normalize(x.gradient)) > 0.999);
                if (s.visible[i]) {
                    ++visible;
                    REQUIRE(glm::dot(s.normals[i], glm::normalize(m.camera.eye - s.points[i])) > 0.0);
                }
            }
        }
        CHECK(visible > 0);
    }
}

TEST_CASE("lighting thresholds choose where strokes go (lt = ut = 0: none where n·l > 0)") {
    const field::Model m = scene();
    const field::Field f(m);
    SECTION("hatching, lt = ut = 0") {
        auto fam = hatching();
        fam.lighting = {true, 0.0, 0.0};
        const engine::RunResult r = run_with(m, f, {fam});
        REQUIRE(!r.strokes.empty());
        for (const blackboard::Stroke& s : r.strokes) {
            // The stroke is chosen by the lighting at its middle point.
            const std::size_t mid = (s.points.size() - 1) / 2;
            CHECK(s.light <= 0.0);
            CHECK(n_dot_l(m, s.points[mid], s.normals[mid]) == Approx(s.light).margin(1e-9));
        }
        // Without the lighting the lit side gets strokes too.
        fam.lighting.enabled = false;
        const engine::RunResult all = run_with(m, f, {fam});
        std::size_t lit = 0;
        for (const blackboard::Stroke& s : all.strokes) lit += s.light > 0.0;
        CHECK(lit > 20);
    }
    SECTION("stipples are denser where it is darker") {
        const engine::RunResult r = run_with(m, f, {stipples()});
        // Dots per seed-bearing area: compare the fraction of candidate
        // points kept in dark and in bright regions through the per-point
        // rule, on the points themselves.
        std::size_t dark = 0, bright = 0;
        for (const blackboard::Stroke& s : r.strokes)
            for (std::size_t i = 0; i < s.points.size(); ++i) {
                const double w = n_dot_l(m, s.points[i], s.normals[i]);
                if (w < 0.0) ++dark;
                else if (w > 0.5) ++bright;
                CHECK(w < 0.8);  // never above ut
            }
        CHECK(dark > 2 * bright);
    }
}

TEST_CASE("the dense-region termination spaces strokes out") {
    const field::Model m = scene();
    const field::Field f(m);
    auto fam = hatching();
    fam.lighting.enabled = false;
    fam.density = 6.0;
    fam.steps = 8;
    fam.spacing = 0.0;
    const engine::RunResult dense = run_with(m, f, {fam});
    fam.spacing = 0.3;
    fam.spacing_limit = 1;
    const engine::RunResult spaced = run_with(m, f, {fam});
    std::size_t a = 0, b = 0;
    for (const auto& s : dense.strokes) a += s.points.size();
    for (const auto& s : spaced.strokes) b += s.points.size();
    CAPTURE(a, b);
    CHECK(b < 0.7 * static_cast<double>(a));
}

TEST_CASE("short strokes from path subsets: every n-th step with m either side") {
    const field::Model m = scene();
    const field::Field f(m);
    auto fam = hatching();
    fam.style = StrokeStyle::short_;
    fam.lighting.enabled = false;
    fam.steps = 10;
    fam.every = 4;
    fam.half = 1;
    const engine::RunResult r = run_with(m, f, {fam});
    REQUIRE(!r.strokes.empty());
    std::size_t full = 0;
    for (const auto& s : r.strokes) {
        CHECK(s.points.size() <= 3);
        full += s.points.size() == 3;
    }
    CHECK(full > r.strokes.size() / 2);
}

TEST_CASE("the illustration is the same for 1 and 2 threads and follows the seed") {
    const field::Model m = scene();
    const field::Field f(m);
    auto text = [&](int threads, std::uint64_t seed) {
        tbb::task_arena arena(threads);
        std::string out;
        arena.execute([&] {
            engine::RunResult r = run_with(m, f, {hatching(), stipples()}, seed);
            r.stats = {};
            out = engine::features_json(m, r);
        });
        return out;
    };
    const std::string one = text(1, 1);
    CHECK(one == text(2, 1));
    CHECK(one != text(2, 2));
}

TEST_CASE("seek strokes reach their target; strokes between two seek paths join them") {
    test::TreeBuilder b;
    b.point({0, 0, 0}, 2.0);
    field::Model m = b.model();
    m.camera.eye = {0, 0, 8};
    m.camera.target = {0, 0, 0};
    m.lights = {field::Light{{0, 0, 8}}};
    const field::Field f(m);
    const double r = 2.0 * std::sqrt(1.0 - std::cbrt(0.5));  // the sphere's radius at iso 0.5
    auto on = [&](double x, double y) { return glm::dvec3(x, y, std::sqrt(r * r - x * x - y * y)); };
    engine::StrokeFamily fam;
    fam.name = "between";
    fam.seeds = engine::StrokeSeeds::seek;
    fam.direction = StrokeDirection::seek;
    fam.steps = 200;
    fam.start = on(-0.6, 0.5);
    fam.target = on(0.6, 0.5);
    fam.start2 = on(-0.6, -0.5);
    fam.target2 = on(0.6, -0.5);
    fam.count = 5;
    const engine::RunResult run = run_with(m, f, {fam});
    std::size_t seeks = 0, between = 0;
    engine::EngineOptions probe;
    const double step = 2.5 * f.bounds().extent().x / probe.resolution / probe.lod;  // the tracing step, roughly
    for (const blackboard::Stroke& s : run.strokes) {
        REQUIRE(s.points.size() >= 2);
        if (s.direction == StrokeDirection::seek) {
            ++seeks;
            CHECK(glm::distance(s.points.back(), seeks == 1 ? fam.target : fam.target2) <= 1e-6);
        } else {
            REQUIRE(s.direction == StrokeDirection::between);
            ++between;
            // From the first seek path (y ≈ 0.5) to the second (y ≈ −0.5).
            CHECK(s.points.front().y > 0.3);
            CHECK(s.points.back().y < -0.3);
            for (std::size_t i = 1; i < s.points.size(); ++i) CHECK(glm::distance(s.points[i - 1], s.points[i]) <= 1.01 * step);
        }
    }
    CHECK(seeks == 2);
    CHECK(between == 5);
}
