// Complete, clean outlines, each traced once, against closed forms:
// - the tasks of an iteration share their lines (each stretch traced once);
// - primitives thinner than a voxel are found from their skeletons (capsules,
//   whose silhouettes are two segments beside the axis);
// - creases narrower than a voxel are found from the tree: the circles where
//   small balls are cut from or added to a big one;
// - curvature lines only where H really changes sign: none on a rounded
//   slab (convex everywhere), the two H = 0 circles of a fat torus;
// - the run's cost by stage adds up to the run's.

#include "engine/crease_seeds.hpp"
#include "engine/features_json.hpp"
#include "engine/manager.hpp"
#include "field/detail/region_cache.hpp"
#include "field/loader.hpp"
#include "tests/util/random_models.hpp"
#include "tests/util/sanitized.hpp"
#include "tests/util/thread_evaluators.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <random>

using namespace smarticles;
using blackboard::FeatureKind;
using blackboard::Stage;

namespace {

const double kIsoFactor = std::sqrt(1.0 - std::cbrt(0.5));  // surface radius / influence radius at iso 0.5

struct Segment {
    glm::dvec3 a, b;
};

/// The model, seen along -z by a parallel camera centred on x.
field::Model seen_along_z(const test::TreeBuilder& b, double x) {
    field::Model m = b.model();
    m.camera.orthographic = true;
    m.camera.ortho_height = 6.0;
    m.camera.eye = {x, 0, 10};
    m.camera.target = {x, 0, 0};
    return m;
}

/// The silhouette of a tube of surface radius r round a segment lying in
/// the view plane z = const, seen along z: `count` + 1 points at ±r beside
/// the axis, from `from` to `to` along it.
void beside_axis(const Segment& s, double r, double from, double to, int count, std::vector<glm::dvec3>& truth) {
    const glm::dvec3 axis = glm::normalize(s.b - s.a);
    const glm::dvec3 side = glm::normalize(glm::cross(axis, glm::dvec3(0, 0, 1)));
    for (int i = 0; i <= count; ++i) {
        const glm::dvec3 p = s.a + (from + (to - from) * i / count) * axis;
        truth.push_back(p + r * side);
        truth.push_back(p - r * side);
    }
}

std::vector<glm::dvec3> traced_points(const engine::RunResult& r, FeatureKind kind, bool visible_only = false) {
    std::vector<glm::dvec3> out;
    for (const engine::OutputLine& l : r.lines)
        if (l.line.stage == Stage::traced && l.line.kind == kind)
            for (std::size_t i = 0; i < l.line.points.size(); ++i)
                if (!visible_only || l.visible[i]) out.push_back(l.line.points[i]);
    return out;
}

double distance_to_segments(const glm::dvec3& p, const engine::RunResult& r, FeatureKind kind) {
    double best = 1e300;
    for (const engine::OutputLine& l : r.lines) {
        if (l.line.stage != Stage::traced || l.line.kind != kind) continue;
        const auto& q = l.line.points;
        for (std::size_t i = 0; i + 1 < q.size(); ++i) {
            const glm::dvec3 ab = q[i + 1] - q[i];
            const double len2 = glm::dot(ab, ab);
            const double t = len2 > 0.0 ? std::clamp(glm::dot(p - q[i], ab) / len2, 0.0, 1.0) : 0.0;
            best = std::min(best, glm::length(p - (q[i] + t * ab)));
        }
        if (q.size() == 1) best = std::min(best, glm::length(p - q[0]));
    }
    return best;
}

/// The fraction of `truth` within eps of the run's traced lines of a kind.
double coverage(const std::vector<glm::dvec3>& truth, const engine::RunResult& run, FeatureKind kind, double eps) {
    std::size_t covered = 0;
    for (const glm::dvec3& p : truth) covered += distance_to_segments(p, run, kind) <= eps;
    return static_cast<double>(covered) / static_cast<double>(truth.size());
}

std::uint64_t traced_line_points(const engine::RunResult& r) {
    std::uint64_t n = 0;
    for (const engine::OutputLine& l : r.lines)
        if (l.line.stage == Stage::traced) n += l.line.points.size();
    return n;
}

}  // namespace

TEST_CASE("the tasks of an iteration share their lines: each stretch is traced once") {
    // One sphere (several sizes and views): its silhouette is one loop, on
    // which the first iteration starts several tasks, one per stretch of
    // the line (the batch's rule that keeps the cores busy).
    for (const unsigned seed : {3u, 11u, 29u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        test::TreeBuilder b;
        b.point({0, 0, 0}, 1.5 + 0.5 * u(rng));
        field::Model m = b.model();
        m.camera.eye = glm::dvec3(u(rng), u(rng), 6.0);
        m.camera.target = {0, 0, 0};
        const field::Field f(m);
        const engine::RunResult shared = engine::run(m, f);
        engine::EngineOptions alone;
        alone.share_lines = false;
        const engine::RunResult each = engine::run(m, f, alone);
        const auto& s = shared.stats;
        CAPTURE(s.points_traced, s.points_kept, each.stats.points_traced, each.stats.points_kept);
        REQUIRE(s.points_kept > 40);
        CHECK(s.points_kept == traced_line_points(shared));
        // Shared: at most a fifth more points traced than kept (the ends of
        // stretches). Each task on its own traces its whole loop, as every
        // other task of its iteration on that loop does.
        CHECK(static_cast<double>(s.points_traced) <= 1.2 * static_cast<double>(s.points_kept));
        CHECK(static_cast<double>(each.stats.points_traced) >= 2.0 * static_cast<double>(each.stats.points_kept));
        CHECK(s.stage(engine::RunStage::tracing).field_evals < each.stats.stage(engine::RunStage::tracing).field_evals);
        // The stretches meet and are linked: one closed silhouette.
        std::size_t loops = 0, open = 0;
        for (const auto& l : shared.lines)
            if (l.line.stage == Stage::traced && l.line.kind == FeatureKind::silhouette) (l.line.closed ? loops : open) += 1;
        CHECK(loops == 1);
        CHECK(open == 0);
    }
}

TEST_CASE("on the spiral shell, with its thousand small parts, each silhouette is traced about once") {
    // Every spike's and whorl's skeleton gives seeds and refines the rough
    // candidates around it, and many lie within a snap of a line another
    // task traced. A task whose first snap landed on such a line marks the
    // candidates as far around its seed as the snap went (they would land
    // there too): without that, 1.29 points are traced per point kept.
    const field::LoadResult loaded = field::load_model_file(SMARTICLES_SOURCE_DIR "/models/shell.json");
    const field::Field f(loaded.model);
    const engine::RunStats s = engine::run(loaded.model, f).stats;
    CAPTURE(s.points_traced, s.points_kept, s.tasks);
    REQUIRE(s.points_kept > 5000);
    CHECK(static_cast<double>(s.points_traced) <= 1.2 * static_cast<double>(s.points_kept));
}

TEST_CASE("on a dense union of 500 balls the creases are traced about once") {
    // Balls of radius 1 in a cube of edge 7.9: many creases of third balls
    // pass close to others. A crease team whose line's points all ran along
    // lines traced before kept nothing, and the branches it noticed where it
    // ended were the seeds of the tasks that had started it: without the
    // cut at the team's own stopping radius and without the record of the
    // seeds that kept nothing, 15 706 crease tasks traced 45 208 points to
    // keep 6 993 (8.5 M evaluations instead of 1.6 M).
    const field::Model m = test::with_default_camera(test::sphere_cluster(500, 1500, std::cbrt(500.0), 1.0));
    const field::Field f(m);
    const engine::RunResult r = engine::run(m, f);
    const auto& s = r.stats;
    std::size_t crease_tasks = 0;
    for (const engine::TaskRecord& t : r.tasks) crease_tasks += t.behaviour == "crease";
    CAPTURE(s.points_traced, s.points_kept, s.tasks, crease_tasks, s.field_evals);
    REQUIRE(s.points_kept > 15000);
    CHECK(static_cast<double>(s.points_traced) <= 1.2 * static_cast<double>(s.points_kept));
    CHECK(crease_tasks < 2000);
}

TEST_CASE("primitives thinner than a voxel are found from their skeletons") {
    // A ball and four thin capsules beside it, seen along -z by a parallel
    // camera: each capsule's silhouette is two segments at the surface
    // radius from its axis. The capsules are 0.11 across, the default
    // voxel about 0.3: the rough polygonisation misses them.
    const double R = 0.12, r = kIsoFactor * R;
    test::TreeBuilder b;
    std::vector<std::uint32_t> kids{b.point({0, 0, 0}, 2.0)};
    std::vector<Segment> capsules;
    for (int k = 0; k < 4; ++k) {
        const double y = -1.8 + 1.2 * k;
        capsules.push_back({{1.5, y, 0.1 * k}, {3.0, y + 0.3 * k, 0.1 * k}});
        kids.push_back(b.line(capsules.back().a, capsules.back().b, R));
    }
    b.op(field::NodeKind::union_, kids);
    const field::Model m = seen_along_z(b, 0.8);
    const field::Field f(m);
    const double eps = 0.005 * f.bounds().diagonal();
    // Ground truth: the segments at ±r beside each axis, in the view
    // plane, away from the caps.
    std::vector<glm::dvec3> truth;
    for (const Segment& c : capsules) {
        const double len = glm::length(c.b - c.a);
        beside_axis(c, r, 0.05 * len, 0.95 * len, 100, truth);
    }
    const engine::RunResult with = engine::run(m, f);
    engine::EngineOptions off;
    off.primitive_seeds = false;
    const engine::RunResult without = engine::run(m, f, off);
    const double cov_with = coverage(truth, with, FeatureKind::silhouette, eps),
                 cov_without = coverage(truth, without, FeatureKind::silhouette, eps);
    CAPTURE(cov_with, cov_without, eps, with.stats.voxels);
    CHECK(cov_with >= 0.95);
    CHECK(cov_without <= 0.5);
    // The capsules' silhouette points lie on the surface and on n·V = 0.
    field::Evaluator ev(f, field::Restriction::full);
    for (const glm::dvec3& p : traced_points(with, FeatureKind::silhouette)) {
        const field::Sample s = ev.sample(p);
        REQUIRE(std::abs(s.value - 0.5) <= 1e-6);
        REQUIRE(std::abs(glm::dot(glm::normalize(s.gradient), m.camera.view_vector(p))) <= 1e-4);
    }
}

TEST_CASE("a thin bar whose ends are inside what it joins is found from its middle") {
    // Beside a big ball, three dumbbells: a bar (0.07 across, 0.5 long, less
    // than the two voxels between skeleton samples) between two small balls
    // that hold its ends. From the ends the skeleton search finds only the
    // balls; the bar's silhouette, two segments at its surface radius beside
    // the axis, is found from the middle of its skeleton.
    const double R = 0.08, r = kIsoFactor * R, ball = 0.3;
    test::TreeBuilder b;
    std::vector<std::uint32_t> kids{b.point({0, 0, 0}, 2.0)};
    std::vector<Segment> bars;
    for (int k = 0; k < 3; ++k) {
        const double y = -1.2 + 1.2 * k, tilt = 0.1 * (k - 1);
        bars.push_back({{2.2, y, 0.0}, {2.2 + 0.5 * std::cos(tilt), y + 0.5 * std::sin(tilt), 0.0}});
        kids.push_back(b.point(bars.back().a, ball));
        kids.push_back(b.point(bars.back().b, ball));
        kids.push_back(b.line(bars.back().a, bars.back().b, R));
    }
    b.op(field::NodeKind::union_, kids);
    const field::Model m = seen_along_z(b, 1.0);
    const field::Field f(m);
    const double eps = 0.005 * f.bounds().diagonal();
    // The bar's silhouette between the balls, away from the creases where
    // it meets them (each ball's surface is kIsoFactor · 0.3 from its centre).
    std::vector<glm::dvec3> truth;
    for (const Segment& c : bars) {
        const double from = kIsoFactor * ball + 0.02;
        beside_axis(c, r, from, glm::length(c.b - c.a) - from, 50, truth);
    }
    const engine::RunResult run = engine::run(m, f);
    CAPTURE(run.stats.voxels, eps);
    REQUIRE(glm::length(bars[0].b - bars[0].a) < 2.0 * f.bounds().extent().x / 20.0);  // under two voxels
    const double covered = coverage(truth, run, FeatureKind::silhouette, eps);
    CAPTURE(covered);
    CHECK(covered >= 0.95);
}

TEST_CASE("creases narrower than a voxel are found where a difference's or a union's operands meet") {
    // A ball of surface radius 1 with small balls cut from it (a difference)
    // and small balls added to it (a union), all facing a parallel camera
    // on +z. Each small ball's sphere meets the big one's in a circle, in
    // closed form; the crease circles are 0.06–0.1 across, the voxel about
    // 0.12: the rough polygonisation misses them.
    const double k = kIsoFactor;
    for (const unsigned seed : {5u, 17u, 41u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        struct Ball {
            glm::dvec3 c;
            double r;
        };
        std::vector<Ball> cuts, bumps;
        test::TreeBuilder b;
        const std::uint32_t big = b.point({0, 0, 0}, 1.0 / k);
        std::vector<std::uint32_t> cut_nodes{big}, bump_nodes;
        for (int i = 0; i < 6; ++i) {
            // Directions 15°–35° from +z, spread round it.
            const double polar = (15.0 + 20.0 * u(rng)) * std::numbers::pi / 180.0;
            const double az = (i + 0.3 * u(rng)) * std::numbers::pi / 3.0;
            const glm::dvec3 dir(std::sin(polar) * std::cos(az), std::sin(polar) * std::sin(az), std::cos(polar));
            const double r = 0.05 + 0.02 * u(rng);
            // A cut's centre just outside the big sphere, a bump's just inside.
            const Ball ball{dir * (i % 2 == 0 ? 1.0 + 0.3 * r : 1.0 - 0.3 * r), r};
            if (i % 2 == 0) {
                cuts.push_back(ball);
                cut_nodes.push_back(b.point(ball.c, r / k));
            } else {
                bumps.push_back(ball);
                bump_nodes.push_back(b.point(ball.c, r / k));
            }
        }
        const std::uint32_t cut = b.op(field::NodeKind::difference, cut_nodes);
        bump_nodes.insert(bump_nodes.begin(), cut);
        b.op(field::NodeKind::union_, bump_nodes);
        field::Model m = b.model();
        m.camera.orthographic = true;
        m.camera.ortho_height = 2.6;
        m.camera.eye = {0, 0, 10};
        m.camera.target = {0, 0, 0};
        const field::Field f(m);
        // A tenth of the smallest circle's radius (0.5 % of the diagonal would
        // be most of a circle's radius).
        const double eps = 0.005;
        // The circles |x| = 1, |x − c| = r: on the plane at a = (d² + 1 − r²) / 2d
        // along c, radius ρ = √(1 − a²).
        struct Circle {
            glm::dvec3 centre, axis;
            double radius;
        };
        std::vector<Circle> circles;
        for (const auto* set : {&cuts, &bumps})
            for (const Ball& ball : *set) {
                const double d = glm::length(ball.c), a = (d * d + 1.0 - ball.r * ball.r) / (2.0 * d);
                circles.push_back({a * ball.c / d, ball.c / d, std::sqrt(1.0 - a * a)});
            }
        auto off_circles = [&](const glm::dvec3& p) {
            double off = 1e300;
            for (const Circle& c : circles) {
                const glm::dvec3 q = p - c.centre;
                const double h = glm::dot(q, c.axis);
                off = std::min(off, std::hypot(h, glm::length(q - h * c.axis) - c.radius));
            }
            return off;
        };
        // The seeds: on the circles, every circle seeded.
        {
            // One evaluator per thread: the search runs on the TBB pool.
            test::ThreadEvaluators evaluators(f);
            engine::CreaseSeedRules rules;
            rules.voxel = 2.6 / 20.0;
            const engine::CreaseSeeds seeds = engine::crease_seeds(f, std::ref(evaluators), rules);
            CHECK(seeds.pairs == 6);
            std::vector<int> seeded(circles.size(), 0);
            for (const glm::dvec3& p : seeds.points) {
                CAPTURE(p.x, p.y, p.z);
                CHECK(off_circles(p) <= 1e-7);
                for (std::size_t i = 0; i < circles.size(); ++i)
                    seeded[i] += std::abs(glm::length(p - circles[i].centre) - circles[i].radius) <= 1e-6;
            }
            for (std::size_t i = 0; i < circles.size(); ++i) {
                CAPTURE(i);
                CHECK(seeded[i] >= 1);
            }
        }
        std::vector<glm::dvec3> truth;
        for (const Circle& c : circles) {
            glm::dvec3 t1, t2;
            t1 = glm::normalize(glm::cross(c.axis, glm::dvec3(1, 0, 0)));
            t2 = glm::cross(c.axis, t1);
            for (int i = 0; i < 64; ++i) {
                const double phi = 2.0 * std::numbers::pi * i / 64.0;
                truth.push_back(c.centre + c.radius * (std::cos(phi) * t1 + std::sin(phi) * t2));
            }
        }
        // The crease seeds alone: the small balls' skeleton seeds also
        // refine the rough crease candidates near them to the balls' scale,
        // which finds some of the circles on its own (a third to four fifths
        // of them, depending on the seed and on the compiler's rounding).
        // Measured with the crease seeds alone 1.00, 0.99 and 0.96 of the
        // circles, without 0.16, 0.14 and 0.31. Since the covered tests ask
        // for the parts and silhouettes end on their creases, other tasks
        // meet more of the circles on their way: without the seeds 0.38,
        // 0.13 and 0.39, and 0.53 for seed 41 in the sanitizer build.
        engine::EngineOptions on, off;
        on.primitive_seeds = off.primitive_seeds = false;
        off.crease_seeds = false;
        const engine::RunResult with = engine::run(m, f, on);
        const engine::RunResult without = engine::run(m, f, off);
        const double cov_with = coverage(truth, with, FeatureKind::crease, eps),
                     cov_without = coverage(truth, without, FeatureKind::crease, eps);
        CAPTURE(cov_with, cov_without, eps, with.stats.voxels);
        CHECK(cov_with >= 0.95);
        CHECK(cov_without <= 0.7);
        // And with both kinds of seeds (the default).
        CHECK(coverage(truth, engine::run(m, f), FeatureKind::crease, eps) >= 0.95);
        // Every crease point is on the surface and on one of the circles.
        field::Evaluator ev(f, field::Restriction::full);
        for (const glm::dvec3& p : traced_points(with, FeatureKind::crease)) {
            REQUIRE(std::abs(ev.value(p) - 0.5) <= 1e-6);
            REQUIRE(off_circles(p) <= 1e-4);
        }
    }
}

TEST_CASE("two small creases closer than the run's step are both kept") {
    // A thin ring (a torus, tube radius r) lying on a ball of radius 1 meets
    // it in two circles about 2r apart, far closer than the run's step:
    // each is traced at the ring's own step and kept, not taken for a
    // second pass over the other. In the (ρ, z) half-plane the tube's
    // circle about (ρ0, z0) meets the unit circle at two points.
    const double k = kIsoFactor;
    for (const double polar_deg : {25.0, 35.0, 45.0}) {
        CAPTURE(polar_deg);
        const double polar = polar_deg * std::numbers::pi / 180.0, rho0 = std::sin(polar), z0 = std::cos(polar);
        const double r = 0.025;
        test::TreeBuilder b;
        const std::uint32_t ball = b.point({0, 0, 0}, 1.0 / k);
        const std::uint32_t ring = b.circle({0, 0, z0}, {0, 0, 1}, rho0, r / k);
        b.op(field::NodeKind::union_, {ball, ring});
        field::Model m = b.model();
        m.camera.orthographic = true;
        m.camera.ortho_height = 2.6;
        m.camera.eye = {0, 0, 10};
        m.camera.target = {0, 0, 0};
        const field::Field f(m);
        // The unit circle meets the circle of radius r about c = (ρ0, z0)
        // (|c| = 1) at c·(1 − r²/2) ± r·√(1 − r²/4)·c⊥.
        const glm::dvec2 c(rho0, z0), perp(-z0, rho0);
        const double along = 1.0 - 0.5 * r * r, across = r * std::sqrt(1.0 - 0.25 * r * r);
        std::vector<glm::dvec2> meets{along * c + across * perp, along * c - across * perp};
        const engine::RunResult run = engine::run(m, f);
        for (const glm::dvec2& q : meets) {
            CAPTURE(q.x, q.y);
            std::size_t covered = 0;
            for (int i = 0; i < 64; ++i) {
                const double phi = 2.0 * std::numbers::pi * i / 64.0;
                const glm::dvec3 p(q.x * std::cos(phi), q.x * std::sin(phi), q.y);
                covered += distance_to_segments(p, run, FeatureKind::crease) <= 0.2 * r;
            }
            // Measured: 45–64 of 64 (a crease team in these narrow grooves
            // may still end a few steps early); 22–36 when a piece is
            // compared with the lines before it at the run's step.
            CHECK(covered >= 40);
        }
    }
}

TEST_CASE("a rounded slab, convex everywhere, has no curvature line") {
    for (const glm::dvec3 eye : {glm::dvec3(1.0, 2.0, 6.0), glm::dvec3(-3.0, 4.0, 2.0), glm::dvec3(0.5, -5.0, 3.0)}) {
        CAPTURE(eye.x, eye.y, eye.z);
        test::TreeBuilder b;
        b.rect({0, 0, 0}, {1.5, 0, 0}, {0, 0.2, 1.0}, 0.6);
        field::Model m = b.model();
        m.camera.eye = eye;
        m.camera.target = {0, 0, 0};
        const field::Field f(m);
        const engine::RunResult r = engine::run(m, f);
        std::size_t rough = 0;
        for (const auto& l : r.lines)
            if (l.line.kind == FeatureKind::curvature && l.line.stage == Stage::rough) rough += l.line.points.size();
        CHECK(rough == 0);
        CHECK(traced_points(r, FeatureKind::curvature).empty());
        CHECK(traced_points(r, FeatureKind::silhouette).size() > 20);  // the slab itself is drawn
    }
}

TEST_CASE("a torus whose tube is fatter than half its ring has its two H = 0 circles traced") {
    // Ring ρ, tube r: H = 0 where cos v = -ρ / (2 r), on two circles of
    // radius ρ + r cos v at heights ±r sin v.
    for (const double radius : {1.5, 1.7}) {
        const double ring = 1.0, r = kIsoFactor * radius;
        CAPTURE(radius, r);
        REQUIRE(r > 0.5 * ring);
        test::TreeBuilder b;
        b.circle({0, 0, 0}, {0, 0, 1}, ring, radius);
        field::Model m = b.model();
        m.camera.eye = {0.5, 4.0, 6.0};
        m.camera.target = {0, 0, 0};
        const field::Field f(m);
        const engine::RunResult run = engine::run(m, f);
        const double cv = -ring / (2.0 * r), sv = std::sqrt(1.0 - cv * cv);
        const double rho = ring + r * cv, h = r * sv;
        const double eps = 0.005 * f.bounds().diagonal();
        std::vector<glm::dvec3> truth;
        for (const double z : {h, -h})
            for (int i = 0; i < 200; ++i) {
                const double phi = 2.0 * std::numbers::pi * i / 200.0;
                truth.push_back({rho * std::cos(phi), rho * std::sin(phi), z});
            }
        const double covered = coverage(truth, run, FeatureKind::curvature, eps);
        const std::vector<glm::dvec3> traced = traced_points(run, FeatureKind::curvature);
        std::size_t precise = 0;
        for (const glm::dvec3& p : traced)
            precise += std::abs(std::hypot(p.x, p.y) - rho) <= eps && std::abs(std::abs(p.z) - h) <= eps;
        const double precision = traced.empty() ? 0.0 : static_cast<double>(precise) / traced.size();
        CAPTURE(covered, precision, traced.size());
        CHECK(covered >= 0.97);
        CHECK(precision >= 0.97);
    }
}

TEST_CASE("the run's cost by stage adds up to the run's, in features.json too") {
    const field::Model m = test::sphere_cluster(12, 7);
    const field::Field f(m);
    const engine::RunResult r = engine::run(m, f);
    std::uint64_t evals = 0;
    double seconds = 0.0;
    for (const engine::StageStats& s : r.stats.stages) {
        evals += s.field_evals;
        seconds += s.seconds;
    }
    CHECK(evals == r.stats.field_evals);
    CHECK(seconds <= r.stats.wall_seconds * 1.001 + 1e-6);
    for (const engine::RunStage s : {engine::RunStage::polygonise, engine::RunStage::tracing, engine::RunStage::visibility})
        CHECK(r.stats.stage(s).field_evals > 0);
    engine::EngineOptions no_explore;
    no_explore.explore = false;
    CHECK(engine::run(m, f, no_explore).stats.stage(engine::RunStage::exploration).field_evals == 0);
    // Exploration has a budget: a fraction of what the rest of the run spent.
    engine::EngineOptions tight, loose;
    tight.explore_budget = 0.05;
    loose.explore_budget = 100.0;
    const engine::RunStats t = engine::run(m, f, tight).stats, l = engine::run(m, f, loose).stats;
    const auto explored = [](const engine::RunStats& s) { return s.stage(engine::RunStage::exploration).field_evals; };
    CAPTURE(explored(t), explored(l), t.field_evals, l.field_evals);
    CHECK(explored(t) < explored(l));
    CHECK(explored(t) > 0);  // at least one explorer is always sent
    // The batch is sized to what is left of the budget: exploration spends
    // about its fraction of what was spent before it (visibility comes
    // after), not a whole batch of 128 explorers whatever the budget. The
    // first batch is sized by a guess of an explorer's cost, the others by
    // what explorers cost so far: a first guess half too low is allowed.
    for (const engine::RunStats* st : {&t, &r.stats}) {
        const double before = static_cast<double>(st->stage(engine::RunStage::polygonise).field_evals +
                                                  st->stage(engine::RunStage::polygon_processing).field_evals +
                                                  st->stage(engine::RunStage::tracing).field_evals);
        const double budget = (st == &t ? 0.05 : engine::EngineOptions{}.explore_budget) * before;
        CAPTURE(explored(*st), budget);
        CHECK(static_cast<double>(explored(*st)) <= 1.5 * budget + 100.0);
    }

    const nlohmann::json doc = nlohmann::json::parse(engine::features_json(m, r));
    const nlohmann::json& st = doc.at("stats");
    CHECK(st.at("points_traced").get<std::uint64_t>() == r.stats.points_traced);
    CHECK(st.at("points_kept").get<std::uint64_t>() == r.stats.points_kept);
    std::uint64_t json_evals = 0;
    for (const char* name : {"polygonise", "polygon_processing", "tracing", "exploration", "visibility"}) {
        CAPTURE(name);
        REQUIRE(st.at("stages").contains(name));
        json_evals += st.at("stages").at(name).at("field_evals").get<std::uint64_t>();
        CHECK(st.at("stages").at(name).at("seconds").get<double>() >= 0.0);
    }
    CHECK(json_evals == st.at("field_evals").get<std::uint64_t>());
}

TEST_CASE("tracing a union of 150 balls costs a bounded number of evaluations per kept point") {
    // Most of a dense union's cost is in its creases, which end where third
    // balls meet them. A side that lands on a third ball, or both sides on
    // one ball, runs no crease search between them (Newton there settles
    // nowhere and bisection finds nothing), and the crease ends at the
    // junction. Measured: 45.1 and 41.3 evaluations per kept point, against
    // 55.3 and 49.8 with those searches. (Since the crease search's samples
    // are no longer corrected to the surface, leaving out the one-part check
    // alone costs nothing here: 44.7 and 41.8.) Since Newton takes a sample
    // as its part's by its gradient, and runs where the sides are placed
    // again: 43.0 and 38.3. Since a side on a third part with no junction
    // ahead halves the step only twice before the team closes in (five
    // times before): 42.7 and 36.6, against 44.5 and 38.9. Since the lines
    // of other parts do not cover a candidate, silhouette points noticed on
    // their lines are covered only within three quarters of a step, and
    // silhouettes stop where the part changes or the snap no longer
    // advances: 47.5 and 38.3 (51.1 and 40.2 with the five tries back).
    // Since crease searches close in with the sides' tangent planes, the
    // triple junction samples a quarter of its last step out and tasks
    // share a line only on its parts: 44.4 and 36.8. Since a crease team's
    // sides settle at |f − iso| < 1e-9 and are sampled, not corrected,
    // where the racetrack and W move them: 39.1 and 32.3 (42.0 and 34.4
    // with those corrections). Since the triple junction's samples are not
    // corrected to the surface: 35.7 and 30.4 (the creases alone 56.0 and
    // 45.6, against 64.3 and 50.8 before these three). Since a silhouette
    // locates the crease it meets with the parts' tangent planes, not by
    // bisection alone: 33.5 and 28.4; the silhouettes alone 16.3 and 17.0
    // (20.5 and 20.4 by bisection), the creases 56.2 and 45.6. Since a
    // silhouette's step starts at the length its last step was taken at
    // where the surface turned fast (on these balls nearly every first try
    // at the whole step turned too far): 29.0 and 23.8; the silhouettes
    // 9.3 and 9.4, the creases 55.0 and 45.2. Since the crease search
    // samples its parts beside the estimate at twice the error the planes
    // leave (not twice the last step, which lags an iteration behind) and
    // stops where four times that error is within its tolerance: 25.9 and
    // 21.5; the creases 47.3 and 39.6.
    // (The sanitizer builds, another compiler, have looser bounds.)
    for (const unsigned seed : {1150u, 7u}) {
        CAPTURE(seed);
        const field::Model m = test::dense_cluster(150, seed);
        const field::Field f(m);
        const engine::RunResult r = engine::run(m, f);
        const double per_point = static_cast<double>(r.stats.stage(engine::RunStage::tracing).field_evals) /
                                 static_cast<double>(r.stats.points_kept);
        std::uint64_t evals[2] = {0, 0};
        std::size_t kept[2] = {0, 0};
        for (const engine::TaskRecord& t : r.tasks)
            for (const int k : {0, 1})
                if (t.behaviour == (k == 0 ? "silhouette" : "crease")) {
                    evals[k] += t.field_evals;
                    kept[k] += t.kept;
                }
        auto per_kept = [&](int k) {
            return static_cast<double>(evals[k]) / static_cast<double>(std::max<std::size_t>(kept[k], 1));
        };
        const double silhouettes = per_kept(0), creases = per_kept(1);
        CAPTURE(per_point, r.stats.points_kept, silhouettes, creases);
        CHECK(r.stats.points_kept > 4000);
        CHECK(per_point <= (test::kSanitized ? 53.0 : 28.0));
        CHECK(silhouettes <= (test::kSanitized ? 24.0 : 12.0));
        CHECK(creases <= (test::kSanitized ? 68.0 : 50.0));
    }
}

TEST_CASE("a whole run on one ball costs at most 10 000 evaluations") {
    // Polygonisation (Newton crossings from the edges' cubics), the
    // silhouette, a little exploration and hidden lines (only on the ray's
    // stretch inside the support, skipping what the slope bound rules out).
    // Measured 8 186–8 255; 9 880–10 015 without the visibility march's
    // coarse skips, 11 100–11 280 without any of its skips (and some 4 000
    // more with regula falsi crossings).
    for (const auto& [radius, centre] : {std::pair{1.0, glm::dvec3(0.0)}, std::pair{2.0, glm::dvec3(0.3, -0.2, 0.1)},
                                         std::pair{0.5, glm::dvec3(5.0)}}) {
        test::TreeBuilder b;
        b.point(centre, radius);
        const field::Model m = test::with_default_camera(b.model());
        const field::Field f(m);
        for (const std::uint64_t seed : {1u, 2u}) {
            engine::EngineOptions o;
            o.seed = seed;
            const engine::RunResult r = engine::run(m, f, o);
            CAPTURE(radius, seed, r.stats.field_evals, r.stats.points_kept);
            CHECK(r.stats.points_kept >= 40);  // the silhouette circle
            CHECK(r.stats.field_evals <= 10000);
        }
    }
}

TEST_CASE("crease tracing on the bundled jug, tooth, plate and heart costs a bounded number of evaluations per kept point") {
    // The crease search between a team's sides is Newton on the two parts'
    // planes, from samples taken off the surface beside the estimate. There
    // the other part may be the larger field on a sample's side: the sample
    // is its part's by its gradient (and the missing part is sampled again
    // further out) rather than ending the search in a bisection. Where the
    // sides fell onto one part and are placed again, Newton runs before
    // bisection too; and the point where the planes meet, off the surface
    // by their linearisation error, is put on it by a step along the
    // gradient. The team's first straddle is located so too, and where
    // Newton gives up, bisection closes in with the sides' tangent planes.
    // Measured per kept point: jug 33.5 and 35.9, tooth 32.5 and 33.2,
    // plate 24.9 and 24.5. Each of those left out fails a limit here (the
    // jug, for one, costs 46.7 with the first straddle bisected, 38.3 with
    // plain bisection after Newton). The heart's creases end where a
    // vessel's tight blended parts meet the body: its triple-junction
    // searches sample the parts a quarter of the last step out, and again
    // at the whole step where a quarter step lands on another part. 52.5
    // and 52.4 per kept point (76.5 and more with the quarter step alone,
    // whose searches failed 150 times of 177).
    // The sides' own surface corrections stop at |f − iso| < 1e-9 (the
    // crease point is located to 1e-8 between them): jug 30.8 and 33.0,
    // tooth 30.9 and 31.5, plate 23.2 and 22.7, heart 49.6 and 53.2,
    // against 33.1 and 35.4, 32.2 and 32.9, 24.4 and 24.9, 51.8 and 51.6
    // with them at 1e-12. Since the racetrack and the straddle corrector
    // W sample the side they move rather than correct it to the surface
    // (the next proposals from it are): jug 27.0 and 28.2, tooth 25.4 and
    // 26.0, plate 22.6 and 19.2, heart 43.6 and 47.5; since the triple
    // junction's samples are not corrected to the surface either: plate
    // 22.3 and 19.2, heart 41.3 and 44.0; since the crease search samples
    // its parts at twice the error its planes leave, not twice its last
    // step: jug 24.3 and 25.5, tooth 23.7 and 24.3, plate 19.1 and 18.8,
    // heart 38.7 and 39.4. (The sanitizer builds, another compiler, keep
    // the looser bounds.)
    struct Case {
        const char* model;
        double limit;
        double sanitized_limit;
    };
    for (const Case c : {Case{"jug", 27.0, 37.0}, Case{"tooth", 25.0, 34.5}, Case{"plate", 21.0, 26.5},
                         Case{"heart", 41.0, 56.0}})
        for (const std::uint64_t seed : {1u, 2u}) {
            CAPTURE(c.model, seed);
            const field::LoadResult loaded =
                field::load_model_file(std::string(SMARTICLES_SOURCE_DIR "/models/") + c.model + ".json");
            const field::Field f(loaded.model);
            engine::EngineOptions o;
            o.seed = seed;
            const engine::RunResult r = engine::run(loaded.model, f, o);
            std::uint64_t evals = 0;
            std::size_t kept = 0;
            for (const engine::TaskRecord& t : r.tasks)
                if (t.behaviour == "crease") {
                    evals += t.field_evals;
                    kept += t.kept;
                }
            const double per_point = static_cast<double>(evals) / static_cast<double>(std::max<std::size_t>(kept, 1));
            CAPTURE(evals, kept, per_point);
            CHECK(kept > 50);
            CHECK(per_point <= (test::kSanitized ? c.sanitized_limit : c.limit));
        }
}

TEST_CASE("the crease seeds' pulls onto a tie start only where both operands reach, and stop outside the box their points are kept in") {
    // Each probe's point on an operand's surface is pulled by Newton onto
    // the tie of the two operands on the model's surface. Where the other
    // operand's field and gradient are zero, the pull would walk by the
    // first one's field alone: it does not start (one evaluation, not
    // three). A point outside the operands' overlap (widened by half the
    // primitive) is not kept, so a pull that wanders out of it stops there.
    // The seeds are the same: 1 180 on the locomotive's 137 operand pairs
    // searched, for 404.9 k evaluations (with all 164 pairs searched, as
    // below: 422.2 k; 429.0 k without the stop, 447.5 k without the test of
    // the other operand, 462.8 k without either).
    const field::LoadResult loaded = field::load_model_file(SMARTICLES_SOURCE_DIR "/models/locomotive.json");
    const field::Field f(loaded.model);
    test::ThreadEvaluators evaluators(f);
    engine::CreaseSeedRules rules;
    const glm::dvec3 e = f.bounds().extent();
    rules.voxel = std::max({e.x, e.y, e.z}) / 20.0;
    const std::uint64_t e0 = f.evaluations();
    const engine::CreaseSeeds seeds = engine::crease_seeds(f, std::ref(evaluators), rules);
    const std::uint64_t evals = f.evaluations() - e0;
    CAPTURE(evals, seeds.points.size(), seeds.pairs);
    CHECK(seeds.pairs == 137);
    CHECK(seeds.points.size() >= 900);
    CHECK(evals <= 425'000);
}

TEST_CASE("the crease seeds skip operand pairs whose surfaces are apart, and find the same seeds") {
    // Two operands of a union, an intersection or a difference meet on the
    // model's surface only where both reach iso: where the boxes of their
    // surfaces (each primitive's support shrunk to where its kernel reaches
    // iso) are apart, their supports may overlap but no crease is there.
    // The seeds are the same with those pairs searched and not; on a
    // cluster of balls most pairs are of that kind. Measured: the
    // locomotive 137 of 164 pairs searched (404.9 k evaluations, not
    // 422.2 k), 300 balls 779 of 5 759 (291 k, not 1.45 M; 1 002 of the
    // 1 005 seeds the same, the others within a seed's spacing), 150 balls
    // 418 of 2 710 (158 k, not 701 k; 462 seeds the same).
    struct Case {
        const char* name;
        field::Model model;
    };
    const std::vector<Case> cases = {
        {"locomotive", field::load_model_file(SMARTICLES_SOURCE_DIR "/models/locomotive.json").model},
        {"300 balls", test::sphere_cluster(300, 1300, std::cbrt(300.0), 1.0)},
        {"150 balls", test::sphere_cluster(150, 1150, std::cbrt(150.0), 1.0)}};
    for (const Case& c : cases) {
        CAPTURE(c.name);
        const field::Field f(c.model);
        test::ThreadEvaluators evaluators(f);
        engine::CreaseSeedRules rules;
        const glm::dvec3 e = f.bounds().extent();
        // The locomotive at its default voxels; the balls (supports 2
        // across) narrower than four voxels, so that their pairs are searched.
        rules.voxel = c.name == std::string("locomotive") ? std::max({e.x, e.y, e.z}) / 20.0 : 0.6;
        const std::uint64_t e0 = f.evaluations();
        const engine::CreaseSeeds skipped = engine::crease_seeds(f, std::ref(evaluators), rules);
        const std::uint64_t e1 = f.evaluations();
        rules.skip_apart = false;
        const engine::CreaseSeeds all = engine::crease_seeds(f, std::ref(evaluators), rules);
        const std::uint64_t e2 = f.evaluations();
        CAPTURE(skipped.pairs, all.pairs, e1 - e0, e2 - e1);
        CHECK(skipped.pairs < all.pairs);
        CHECK(e1 - e0 < e2 - e1);
        // Each seed of either is one of the other's or within the distance
        // at which two seeds are one (a pair whose surfaces are apart can
        // still tie on another crease of the surface and take its place).
        auto within = [](const engine::CreaseSeeds& from, const engine::CreaseSeeds& to) {
            std::size_t same = 0, near = 0;
            for (std::size_t i = 0; i < from.points.size(); ++i) {
                double d = std::numeric_limits<double>::infinity();
                for (const glm::dvec3& q : to.points) d = std::min(d, glm::length(q - from.points[i]));
                same += d == 0.0;
                near += d < 2.0 * from.scales[i];
            }
            return std::pair{same, near};
        };
        const auto [same_a, near_a] = within(skipped, all);
        const auto [same_b, near_b] = within(all, skipped);
        CAPTURE(skipped.points.size(), all.points.size(), same_a, near_a, same_b, near_b);
        CHECK(near_a == skipped.points.size());
        CHECK(near_b == all.points.size());
        CHECK(static_cast<double>(same_a) >= 0.99 * static_cast<double>(skipped.points.size()));
    }
}

TEST_CASE("the bundled heart's coronary vessels get their curvature lines at the default settings") {
    // Each vessel is a blend of eight capsules, 0.07 from the skeleton to
    // the surface, lying on the body: the mean curvature changes sign along
    // both flanks, where the tube's bulge meets the valley of its blend.
    // The rough polygonisation's voxels are about 0.24 across: the
    // curvature candidates there would trace the flanks at the run's step,
    // three times the vessel's width, and lose them. The capsules' seeds
    // refine every tracer's candidates around them, the curvature
    // tracer's too. Measured: 256 of the 308 tenths of the skeletons have a
    // curvature point beside them (the candidates at the run's step: 18;
    // a --res 80 run: 270).
    const field::LoadResult loaded = field::load_model_file(SMARTICLES_SOURCE_DIR "/models/heart.json");
    const field::Field f(loaded.model);
    // The coronary capsules, from the model's tree.
    std::vector<Segment> vessels;
    const field::BlobTree& tree = loaded.model.tree;
    for (std::uint32_t i = 0; i < tree.nodes.size(); ++i) {
        const field::Node& n = tree.nodes[i];
        if (n.attr != "coronary artery") continue;
        for (const std::uint32_t c : n.children)
            vessels.push_back({tree.nodes[c].prim.p0, tree.nodes[c].prim.p1});
    }
    REQUIRE(vessels.size() == 28);
    const engine::RunResult r = engine::run(loaded.model, f);
    std::vector<std::array<char, 11>> covered(vessels.size(), std::array<char, 11>{});
    field::Evaluator ev(f, field::Restriction::full);
    std::size_t beside = 0;
    for (const glm::dvec3& p : traced_points(r, FeatureKind::curvature)) {
        double best = 0.25;
        std::size_t which = vessels.size();
        double at = 0.0;
        for (std::size_t v = 0; v < vessels.size(); ++v) {
            const glm::dvec3 ab = vessels[v].b - vessels[v].a;
            const double t = std::clamp(glm::dot(p - vessels[v].a, ab) / glm::dot(ab, ab), 0.0, 1.0);
            const double d = glm::length(p - (vessels[v].a + t * ab));
            if (d < best) {
                best = d;
                which = v;
                at = t;
            }
        }
        if (which == vessels.size()) continue;
        ++beside;
        covered[which][static_cast<std::size_t>(10.0 * at)] = 1;
        REQUIRE(std::abs(ev.sample(p).value - f.iso()) <= 1e-6);
    }
    std::size_t tenths = 0;
    for (const auto& c : covered) tenths += static_cast<std::size_t>(std::count(c.begin(), c.end(), 1));
    CAPTURE(beside, tenths);
    CHECK(tenths >= 231);  // three quarters of 28 × 11
}

TEST_CASE("a run on a model of many small primitives builds a region for many evaluations, not a handful") {
    // The region grid's cells are half the median primitive radius, but at
    // least a thirty-second of the bounds' diagonal: the locomotive's 616
    // primitives have a median support of 0.185 across a diagonal of 15.4,
    // and cells of 0.046 made a run build 160 000 regions (more than the
    // field's cache holds, so the evaluators built their own again) for
    // 1.4 M evaluations: 0.62 s where it now takes 0.38, with the same
    // output. The shell and the heart too (0.54 → 0.45 s, 0.091 → 0.078 s).
    for (const char* name : {"locomotive", "shell"}) {
        CAPTURE(name);
        const field::LoadResult loaded =
            field::load_model_file(std::string(SMARTICLES_SOURCE_DIR "/models/") + name + ".json");
        const field::Field f(loaded.model);
        CHECK(f.region_size() >= f.bounds().diagonal() / 32.0);
        const engine::RunResult r = engine::run(loaded.model, f);
        const std::size_t regions = f.regions().size();
        const double per_region = static_cast<double>(r.stats.field_evals) / static_cast<double>(regions);
        CAPTURE(regions, r.stats.field_evals, per_region);
        CHECK(regions < 20000);
        CHECK(per_region >= 100.0);
    }
}

TEST_CASE("the seeds of small features crowded in one place are traced a batch at a time, not one an iteration") {
    // The shell's spire and the locomotive's rivets and spokes: hundreds of
    // small primitives' seeds within a voxel of each other. A batch is
    // filled again with a smaller neighbourhood when it would hold few
    // tasks; two small features' seeds crowd each other there only within
    // six of their own steps. Measured: the shell 76 system iterations
    // (620 when they crowded each other within a voxel, most of them of a
    // single task that found nothing), the locomotive 35 (176), for the
    // same coverage and about the same evaluations; the points traced
    // stay within 1.12 of those kept (measured: the shell 1.0999, 1.1001
    // in the sanitizer builds, since three 2-point pieces that ended 0.4 to
    // 1.1 steps beside a line's end, running back the other way, are
    // dropped instead of being joined to it as a hook: 1.0993 before; the
    // locomotive 1.008).
    struct Case {
        const char* model;
        std::size_t iterations;
    };
    for (const Case c : {Case{"shell", 150}, Case{"locomotive", 70}}) {
        CAPTURE(c.model);
        const field::LoadResult loaded =
            field::load_model_file(std::string(SMARTICLES_SOURCE_DIR "/models/") + c.model + ".json");
        const field::Field f(loaded.model);
        const engine::RunResult r = engine::run(loaded.model, f);
        CAPTURE(r.stats.iterations, r.stats.points_traced, r.stats.points_kept);
        CHECK(r.stats.iterations <= c.iterations);
        CHECK(static_cast<double>(r.stats.points_traced) <= 1.12 * static_cast<double>(r.stats.points_kept));
    }
}
