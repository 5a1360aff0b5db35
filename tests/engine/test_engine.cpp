// The whole system against closed-form sphere unions (SPEC §5.3): coverage
// and precision of traced creases and silhouettes, points on the surface and
// on the feature, visibility against a brute-force ray march, and the same
// features.json for any thread count.

#include "engine/features_json.hpp"
#include "engine/manager.hpp"
#include "tests/util/sanitized.hpp"
#include "tests/util/sphere_geometry.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <numbers>
#include <random>

using namespace smarticles;
using blackboard::FeatureKind;
using blackboard::Stage;

namespace {

const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));

// Sanitizer builds: one seed of each random cluster, at the looser targets.
using smarticles::test::kSanitized;

struct SphereModel {
    field::Model model;
    std::vector<test::Sphere> union_spheres;  ///< the spheres whose union is the surface
    // For a difference A − B: the bite's sphere, whose surface part inside A is the bite.
    std::optional<test::Sphere> bite;
    double diagonal = 1.0;  ///< of the surface's bounding box
};

SphereModel spheres_union(const std::vector<glm::dvec3>& centres, double R, glm::dvec3 eye) {
    SphereModel s;
    test::TreeBuilder b;
    std::vector<std::uint32_t> kids;
    field::Box box;
    for (const auto& c : centres) {
        kids.push_back(b.point(c, R));
        s.union_spheres.push_back({c, kIsoRadius * R});
        box.extend(field::Box{c - kIsoRadius * R, c + kIsoRadius * R});
    }
    b.op(field::NodeKind::union_, kids);
    s.model = b.model();
    s.model.camera.eye = eye;
    s.model.camera.target = box.center();
    s.diagonal = box.diagonal();
    return s;
}

SphereModel random_cluster(int n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<glm::dvec3> centres;
    // Spread so that neighbours overlap but do not swallow each other.
    const double spread = 0.5 * std::cbrt(static_cast<double>(n));
    for (int i = 0; i < n; ++i) centres.push_back(spread * glm::dvec3{u(rng), u(rng), u(rng)});
    return spheres_union(centres, 1.0, glm::dvec3(0.4, 0.7, 4.0 * spread + 4.0));
}

// Samples of the ground truth of one kind, evenly spaced along the curves
// (a fifth of ε apart), so that coverage is the fraction of curve length.
std::vector<glm::dvec3> truth(const SphereModel& s, FeatureKind kind) {
    const double spacing = 0.001 * s.diagonal;
    std::vector<test::Sphere> all = s.union_spheres;
    if (kind == FeatureKind::crease) {
        if (!s.bite) return test::union_creases(all, 0, spacing);
        // A − B: the circle where the two spheres meet.
        return test::union_creases({all[0], *s.bite}, 0, spacing);
    }
    std::vector<glm::dvec3> out;
    if (!s.bite) return test::union_silhouettes(all, s.model.camera.eye, 0, spacing);
    // A − B: A's contour outside B, and B's contour inside A.
    for (const auto& p : test::union_silhouettes({all[0]}, s.model.camera.eye, 0, spacing))
        if (glm::length(p - s.bite->c) > s.bite->r) out.push_back(p);
    for (const auto& p : test::union_silhouettes({*s.bite}, s.model.camera.eye, 0, spacing))
        if (glm::length(p - all[0].c) < all[0].r) out.push_back(p);
    return out;
}

double segment_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 ab = b - a;
    const double l2 = glm::dot(ab, ab);
    const double t = l2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * ab));
}

double distance_to_lines(const glm::dvec3& p, const std::vector<const blackboard::FeatureLine*>& lines) {
    double best = 1e300;
    for (const auto* l : lines) {
        const auto& pts = l->points;
        if (pts.size() == 1) best = std::min(best, glm::length(p - pts[0]));
        for (std::size_t i = 0; i + 1 < pts.size(); ++i) best = std::min(best, segment_distance(p, pts[i], pts[i + 1]));
        if (l->closed && pts.size() > 2) best = std::min(best, segment_distance(p, pts.back(), pts.front()));
    }
    return best;
}

// Brute force: march the field from p to the eye with a fine step.
bool brute_visible(field::Evaluator& ev, const field::Camera& cam, const glm::dvec3& p, double step) {
    const glm::dvec3 d = glm::normalize(cam.eye - p);
    const double len = glm::length(cam.eye - p);
    for (double t = 1e-4 * step; t < len; t += step)
        if (ev.value(p + t * d) > ev.field().iso()) return false;
    return true;
}

struct Quality {
    double coverage = 0.0, precision = 0.0;
    std::size_t truth = 0, traced = 0;
};

Quality measure(const SphereModel& s, const engine::RunResult& r, FeatureKind kind, bool visible_only,
                field::Evaluator& ev) {
    const double eps = 0.005 * s.diagonal;
    const double march = 0.002 * s.diagonal;
    std::vector<const blackboard::FeatureLine*> lines;
    std::vector<glm::dvec3> traced;
    for (const auto& l : r.lines)
        if (l.line.stage == Stage::traced && l.line.kind == kind) {
            lines.push_back(&l.line);
            for (std::size_t i = 0; i < l.line.points.size(); ++i)
                if (!visible_only || l.visible[i]) traced.push_back(l.line.points[i]);
        }
    std::vector<glm::dvec3> gt;
    for (const auto& p : truth(s, kind))
        if (!visible_only || brute_visible(ev, s.model.camera, p, march)) gt.push_back(p);
    Quality q;
    q.truth = gt.size();
    q.traced = traced.size();
    std::size_t covered = 0, precise = 0;
    for (const auto& p : gt) covered += distance_to_lines(p, lines) <= eps;
    for (const auto& p : traced) precise += test::nearest(gt.empty() ? truth(s, kind) : gt, p) <= eps;
    q.coverage = gt.empty() ? 1.0 : static_cast<double>(covered) / gt.size();
    q.precision = traced.empty() ? (gt.empty() ? 1.0 : 0.0) : static_cast<double>(precise) / traced.size();
    return q;
}

struct Targets {
    double crease = 0.97;      ///< coverage and precision of creases
    double silhouette = 0.97;  ///< ... of silhouettes on their visible parts
};

/// Checks a run on the model against its closed-form creases and
/// silhouettes; returns their coverages (crease, silhouette).
/// Junctions where a visible silhouette ends on a crease, and how many a
/// traced silhouette reaches (within ε).
struct Junctions {
    std::size_t total = 0, joined = 0;
    std::vector<double> gaps;  ///< each junction's distance to the traced silhouettes, over the diagonal
};

/// With `junctions`, also counts the junctions.
std::pair<double, double> check_model(const SphereModel& s, Targets targets = {}, Junctions* junctions = nullptr) {
    const field::Field f(s.model);
    const engine::RunResult r = engine::run(s.model, f);
    field::Evaluator ev(f, field::Restriction::full);
    const Quality crease = measure(s, r, FeatureKind::crease, false, ev);
    const Quality sil = measure(s, r, FeatureKind::silhouette, true, ev);
    CAPTURE(crease.coverage, crease.precision, crease.truth, crease.traced);
    CAPTURE(sil.coverage, sil.precision, sil.truth, sil.traced);
    CHECK(crease.coverage >= targets.crease);
    CHECK(crease.precision >= targets.crease);
    CHECK(sil.coverage >= targets.silhouette);
    CHECK(sil.precision >= targets.silhouette);
    // Where a silhouette ends on a crease, visible: a traced silhouette
    // point within ε.
    if (junctions) {
        std::vector<const blackboard::FeatureLine*> silhouettes;
        for (const auto& l : r.lines)
            if (l.line.stage == Stage::traced && l.line.kind == FeatureKind::silhouette) silhouettes.push_back(&l.line);
        for (const glm::dvec3& j : test::union_silhouette_crease_junctions(s.union_spheres, s.model.camera.eye)) {
            if (!brute_visible(ev, s.model.camera, j, 0.002 * s.diagonal)) continue;
            ++junctions->total;
            const double gap = distance_to_lines(j, silhouettes);
            junctions->joined += gap <= 0.005 * s.diagonal;
            junctions->gaps.push_back(gap / s.diagonal);
        }
    }

    // Every traced point on the surface; silhouette points on the silhouette;
    // visibility as a brute-force march says.
    std::size_t points = 0, agree = 0;
    double worst_f = 0.0, worst_nv = 0.0;
    for (const auto& l : r.lines) {
        if (l.line.stage != Stage::traced) continue;
        for (std::size_t i = 0; i < l.line.points.size(); ++i) {
            const glm::dvec3& p = l.line.points[i];
            const field::Sample smp = ev.sample(p);
            worst_f = std::max(worst_f, std::abs(smp.value - f.iso()));
            if (l.line.kind == FeatureKind::silhouette)
                worst_nv = std::max(worst_nv, std::abs(glm::dot(glm::normalize(smp.gradient), s.model.camera.view_vector(p))));
            ++points;
            agree += l.visible[i] == brute_visible(ev, s.model.camera, p, 0.002 * s.diagonal);
        }
    }
    CAPTURE(points, worst_f, worst_nv, agree);
    CHECK(worst_f <= 1e-4);
    CHECK(worst_nv <= 1e-3);
    CHECK(static_cast<double>(agree) >= 0.99 * static_cast<double>(points));
    return {crease.coverage, sil.coverage};
}

}  // namespace

TEST_CASE("engine::run traces two overlapping spheres") {
    check_model(spheres_union({{-0.5, 0, 0}, {0.5, 0, 0}}, 2.0, {0.3, 0.4, 6.0}));
}

TEST_CASE("engine::run traces a sphere with a spherical bite") {
    SphereModel s;
    test::TreeBuilder b;
    const double R = 2.0;
    const auto a = b.point({0, 0, 0}, R);
    const auto c = b.point({0.8, 0.2, 0.5}, 1.2);
    b.op(field::NodeKind::difference, {a, c});
    s.model = b.model();
    s.model.camera.eye = {1.0, 0.8, 6.0};
    s.union_spheres = {{{0, 0, 0}, kIsoRadius * R}};
    s.bite = test::Sphere{{0.8, 0.2, 0.5}, kIsoRadius * 1.2};
    s.diagonal = 2.0 * std::sqrt(3.0) * kIsoRadius * R;
    check_model(s);
}

TEST_CASE("engine::run traces random clusters of spheres") {
    // Nearly tangent spheres make deep grooves (normals up to 170° apart)
    // with crease circles smaller than a voxel, spheres that overlap far
    // make shallow creases (normals 20° apart), and third spheres come
    // close to creases, at shallow angles to a side's part: the hard cases
    // for the dual tracker; the silhouettes of neighbouring spheres, and the
    // creases of neighbouring pairs, run side by side (told apart by their
    // parts). Four to six seeds of each size, both at 0.99 on each. Where a
    // visible silhouette ends on a crease, a traced silhouette point lies
    // within ε at every junction of the seeds (measured: 413 of 413; 409
    // when a silhouette point that a crease team notices is covered by a
    // line of another part, or by its own part's line beyond that line's
    // open end, and 409 when a silhouette step whose tries all fail to snap
    // past a crease ends the path where it is). The sanitizer builds
    // (another compiler, another rounding, other paths through these cases)
    // check one of each at 0.97.
    struct Case {
        int n;
        std::vector<unsigned> seeds;
    };
    const std::vector<Case> cases = kSanitized ? std::vector<Case>{{12, {112}}, {40, {140}}}
                                               : std::vector<Case>{{12, {112, 12, 5, 1, 2}}, {40, {140, 40, 9, 2, 1, 6}}, {150, {150, 7, 3, 2}}};
    Junctions all;
    for (const Case& c : cases)
        for (const unsigned seed : c.seeds) {
            CAPTURE(c.n, seed);
            Junctions junctions;
            check_model(random_cluster(c.n, seed), kSanitized ? Targets{} : Targets{0.99, 0.99}, &junctions);
            CAPTURE(junctions.total, junctions.joined);
            if (!kSanitized) CHECK(junctions.joined >= junctions.total);
            all.total += junctions.total;
            all.joined += junctions.joined;
            all.gaps.insert(all.gaps.end(), junctions.gaps.begin(), junctions.gaps.end());
        }
    CAPTURE(all.total, all.joined);
    if (!kSanitized) CHECK(all.joined >= all.total);
    // Within 1e-3 of the diagonal, the join the tracers aim for: every one
    // (measured: 413 of 413; 408 when linking two lines leaves out the next
    // line's end behind the joined end though it is off the joined line:
    // where two balls' silhouettes meet at a crease, one ends on it behind
    // the other's end in depth; 400 and 212 without the two mechanisms
    // above).
    const auto wide = std::count_if(all.gaps.begin(), all.gaps.end(), [](double g) { return g > 1e-3; });
    CAPTURE(wide);
    if (!kSanitized) CHECK(wide == 0);
}

TEST_CASE("engine::run traces a silhouette arc between two creases that a dip into a neighbour cuts off") {
    // Three balls of a random cluster of 150 (seed 2), seen as there: ball
    // a's silhouette dips into b for 0.064 and comes out again, runs 0.16,
    // and enters c. The arc between the creases a–b and a–c is shorter
    // than a step at every resolution here, and its only candidates are
    // the silhouette points the crease team a–b notices beside it, beyond
    // the end of a's longer arc (which ends on the same crease 0.064
    // before) and 0.03 from b's silhouette. Every visible junction of a
    // silhouette and a crease has a traced silhouette point within 1e-3
    // of the diagonal, at resolutions 4 to 20 (measured: at most 6e-4; up
    // to 0.028 when a line's points cover such a point beyond its end or
    // from another part, and up to 0.028 when a silhouette step whose
    // tries all fail to snap past the crease ends the path where it is).
    const std::vector<glm::dvec3> c = {{0.956538, 0.941195, 2.050014}, {1.584533, 0.289784, 2.099525},
                                       {1.457635, 1.178972, 1.892759}};
    const SphereModel s = spheres_union(c, 1.0, glm::dvec3(0.4, 0.7, 4.0 * 0.5 * std::cbrt(150.0) + 4.0));
    const field::Field f(s.model);
    field::Evaluator ev(f, field::Restriction::full);
    for (const int res : {4, 5, 6, 7, 8, 10, 20}) {
        CAPTURE(res);
        engine::EngineOptions o;
        o.resolution = res;
        const engine::RunResult r = engine::run(s.model, f, o);
        std::vector<const blackboard::FeatureLine*> silhouettes;
        for (const auto& l : r.lines)
            if (l.line.stage == Stage::traced && l.line.kind == FeatureKind::silhouette) silhouettes.push_back(&l.line);
        std::size_t visible = 0;
        for (const glm::dvec3& j : test::union_silhouette_crease_junctions(s.union_spheres, s.model.camera.eye)) {
            if (!brute_visible(ev, s.model.camera, j, 0.002 * s.diagonal)) continue;
            ++visible;
            CAPTURE(j);
            CHECK(distance_to_lines(j, silhouettes) <= 1e-3 * s.diagonal);
        }
        CHECK(visible == 4);
    }
}

TEST_CASE("engine::run ends a visible run where its silhouette goes behind the surface") {
    // Ball a in front of ball b, apart, each silhouette a circle; where b's
    // silhouette passes behind a (as the eye sees it, a T-junction) its
    // visible run ends at the point whose ray to the eye grazes a: within
    // a sixteenth of the segment it lies on, from the last visible point to
    // the first hidden one (the bisection keeps a thirty-second), not up to
    // a whole step short. Every point is
    // still on b's silhouette. Three placements of a, two junctions each.
    for (const glm::dvec3 a : {glm::dvec3(0.55, 0.3, 1.2), glm::dvec3(-0.6, 0.1, 1.0), glm::dvec3(0.2, -0.65, 1.4)}) {
        CAPTURE(a);
        const glm::dvec3 b(0.0);
        const SphereModel s = spheres_union({a, b}, 1.0, glm::dvec3(0.1, 0.2, 6.0));
        const test::Sphere sa = s.union_spheres[0], sb = s.union_spheres[1];
        const glm::dvec3 eye = s.model.camera.eye;
        // b's silhouette circle, and where its point's ray to the eye
        // grazes a (the distance from a's centre to the segment is a's radius).
        const glm::dvec3 e = eye - sb.c;
        const double d = glm::length(e);
        const test::Circle sil{sb.c + (sb.r * sb.r / (d * d)) * e, e / d, sb.r * std::sqrt(1.0 - sb.r * sb.r / (d * d))};
        auto graze = [&](double t) {
            const glm::dvec3 p = sil.at(t), u = glm::normalize(eye - p);
            const glm::dvec3 q = sa.c - p;
            const double along = std::clamp(glm::dot(q, u), 0.0, glm::length(eye - p));
            return glm::length(q - along * u) - sa.r;
        };
        std::vector<glm::dvec3> junctions;
        for (const double t : test::sign_changes(graze, 4096)) junctions.push_back(sil.at(t));
        REQUIRE(junctions.size() == 2);
        const field::Field f(s.model);
        const engine::RunResult r = engine::run(s.model, f);
        field::Evaluator ev(f, field::Restriction::full);
        std::size_t ends = 0;
        for (const auto& l : r.lines) {
            if (l.line.stage != Stage::traced || l.line.kind != FeatureKind::silhouette) continue;
            const std::size_t n = l.line.points.size();
            for (std::size_t i = 0; i < n; ++i) {
                const glm::dvec3& p = l.line.points[i];
                if (std::abs(glm::length(p - sb.c) - sb.r) > 1e-6) continue;  // a's silhouette
                const field::Sample smp = ev.sample(p);
                CHECK(std::abs(glm::dot(glm::normalize(smp.gradient), s.model.camera.view_vector(p))) <= 1e-3);
                for (const std::size_t j : {i + 1, i + n - 1}) {
                    if (!l.line.closed && (j == i + n - 1 ? i == 0 : i + 1 == n)) continue;
                    const std::size_t k = j % n;
                    if (!l.visible[i] || l.visible[k]) continue;
                    // A visible end beside a hidden point: at a junction,
                    // within a sixteenth of the segment it was found on
                    // (from the point before it to the hidden one).
                    double best = 1e300;
                    for (const glm::dvec3& jn : junctions) best = std::min(best, glm::length(p - jn));
                    const bool forward = k == (i + 1) % n;
                    const bool has_before = l.line.closed || (forward ? i > 0 : i + 1 < n);
                    const std::size_t before = forward ? (i + n - 1) % n : (i + 1) % n;
                    const double segment = glm::length(l.line.points[k] - l.line.points[has_before ? before : i]);
                    CAPTURE(i, k, best, segment);
                    CHECK(best <= segment / 16.0 + 1e-5);
                    ++ends;
                }
            }
        }
        CHECK(ends == 2);
    }
}

TEST_CASE("engine::run gives the same features.json for 1, 2 and 8 threads") {
    tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 8);
    const SphereModel s = random_cluster(12, 7);
    const field::Field f(s.model);
    auto without_stats = [&](int threads) {
        tbb::task_arena arena(threads);
        std::string text;
        arena.execute([&] {
            engine::RunResult r = engine::run(s.model, f);
            r.stats = {};
            text = engine::features_json(s.model, r);
        });
        return text;
    };
    const std::string one = without_stats(1);
    REQUIRE(one.size() > 1000);
    CHECK(without_stats(2) == one);
    CHECK(without_stats(8) == one);
}

TEST_CASE("engine::run ends the three creases of three spheres on their two triple points") {
    // Three spheres on a triangle whose circumradius q is less than their
    // radius R: three crease arcs, each from one triple point (0, 0, ±√(R² − q²))
    // to the other. A crease ends where it meets the third sphere, on the
    // point where the three surfaces meet, and the three lines that end on
    // a triple point stay three lines.
    const double R = kIsoRadius, q = 0.6 * R;
    std::vector<glm::dvec3> centres;
    for (int k = 0; k < 3; ++k) {
        const double a = 0.3 + 2.0 * std::numbers::pi * k / 3.0;
        centres.push_back({q * std::cos(a), q * std::sin(a), 0.0});
    }
    for (const glm::dvec3 eye : {glm::dvec3(0.3, 0.4, 4.0), glm::dvec3(2.5, -1.0, 0.7)}) {
        CAPTURE(eye.x, eye.y, eye.z);
        const SphereModel s = spheres_union(centres, 1.0, eye);
        const double h = std::sqrt(R * R - q * q);
        const glm::dvec3 top(0.0, 0.0, h), bottom(0.0, 0.0, -h);
        const field::Field f(s.model);
        const engine::RunResult r = engine::run(s.model, f);
        field::Evaluator ev(f, field::Restriction::full);
        const Quality crease = measure(s, r, FeatureKind::crease, false, ev);
        CAPTURE(crease.coverage, crease.precision);
        CHECK(crease.coverage >= 0.99);
        CHECK(crease.precision >= 0.99);
        std::size_t lines = 0, ends = 0;
        double worst_end = 0.0;
        for (const auto& l : r.lines) {
            if (l.line.stage != Stage::traced || l.line.kind != FeatureKind::crease) continue;
            ++lines;
            if (l.line.closed) continue;
            for (const glm::dvec3& e : {l.line.points.front(), l.line.points.back()}) {
                worst_end = std::max(worst_end, std::min(glm::length(e - top), glm::length(e - bottom)));
                ++ends;
            }
        }
        CAPTURE(lines, ends, worst_end);
        CHECK(lines == 3);
        CHECK(ends == 6);
        CHECK(worst_end < 1e-6);
    }
}
