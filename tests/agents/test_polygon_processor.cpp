// Rough feature lines from polygon processing (§5.3) against the closed-form
// crease and silhouette circles of a two-sphere union.

#include "agents/polygon_processor.hpp"
#include "blackboard/polygoniser.hpp"
#include "tests/util/random_models.hpp"
#include "tests/util/sphere_geometry.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>
#include <numbers>
#include <set>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

using namespace smarticles;
using namespace smarticles::blackboard;

namespace {

const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));

struct Scene {
    std::vector<test::Sphere> spheres;
    field::Model model;
    std::unique_ptr<field::Field> field;
    std::unique_ptr<Blackboard> board;
    agents::RoughFeatures rough;
};

std::unique_ptr<Scene> two_spheres(int resolution, int threads = 0) {
    auto s = std::make_unique<Scene>();
    test::TreeBuilder b;
    const double R = 2.0;
    const auto a = b.point({-0.5, 0, 0}, R);
    const auto c = b.point({0.5, 0.0, 0}, R);
    b.op(field::NodeKind::union_, {a, c});
    s->model = b.model();
    s->model.camera.eye = {0.3, 0.2, 6.0};
    s->model.camera.target = {0, 0, 0};
    s->spheres = {{{-0.5, 0, 0}, kIsoRadius * R}, {{0.5, 0, 0}, kIsoRadius * R}};
    s->field = std::make_unique<field::Field>(s->model);
    s->board = std::make_unique<Blackboard>(s->field->bounds(), BlackboardOptions{64, resolution});
    auto work = [&] {
        polygonise(*s->field, *s->board);
        s->rough = agents::process_polygons(*s->field, *s->board, s->model.camera);
    };
    if (threads > 0) {
        tbb::task_arena arena(threads);
        arena.execute(work);
    } else {
        work();
    }
    return s;
}

std::vector<glm::dvec3> points_of(const agents::RoughFeatures& r, FeatureKind kind) {
    std::vector<glm::dvec3> out;
    for (const FeatureLine& l : r.lines)
        if (l.kind == kind) out.insert(out.end(), l.points.begin(), l.points.end());
    return out;
}

}  // namespace

TEST_CASE("process_polygons: rough creases and silhouettes of a two-sphere union") {
    const int res = GENERATE(20, 30);
    const auto s = two_spheres(res);
    const double voxel = s->board->voxel_size();
    CAPTURE(res, voxel);
    for (const FeatureLine& l : s->rough.lines) REQUIRE(l.stage == Stage::rough);

    SECTION("creases: near the circle and covering it") {
        const auto truth = test::union_creases(s->spheres);
        const auto found = points_of(s->rough, FeatureKind::crease);
        REQUIRE(found.size() > 10);
        for (const glm::dvec3& p : found) REQUIRE(test::nearest(truth, p) <= voxel);
        for (const glm::dvec3& q : truth) REQUIRE(test::nearest(found, q) <= voxel);
        // One closed loop.
        std::size_t crease_lines = 0;
        for (const FeatureLine& l : s->rough.lines)
            if (l.kind == FeatureKind::crease) {
                ++crease_lines;
                CHECK(l.closed);
            }
        CHECK(crease_lines == 1);
    }
    SECTION("silhouettes: near the contour circles") {
        const auto truth = test::union_silhouettes(s->spheres, s->model.camera.eye);
        const auto found = points_of(s->rough, FeatureKind::silhouette);
        REQUIRE(found.size() > 10);
        for (const glm::dvec3& p : found) REQUIRE(test::nearest(truth, p) <= voxel);
        for (const glm::dvec3& q : truth) REQUIRE(test::nearest(found, q) <= voxel);
    }
    SECTION("feature points are written into their voxels") {
        std::size_t in_voxels = 0;
        for (const VoxelKey& k : s->board->keys())
            s->board->read(k, [&](const Voxel& v) {
                in_voxels += v.feature_points.size();
                REQUIRE(v.tallies.feature_points == v.feature_points.size());
                for (const auto& fp : v.feature_points) REQUIRE(s->board->voxel_box(k).inflated(1e-9).contains(fp.position));
            });
        CHECK(in_voxels == s->rough.silhouette_points + s->rough.crease_points + s->rough.curvature_points);
    }
}

TEST_CASE("process_polygons: curvature sign changes on a blend") {
    // Two blended spheres make a neck whose mean curvature is negative.
    test::TreeBuilder b;
    const auto a = b.point({-0.95, 0, 0}, 1.6);
    const auto c = b.point({0.95, 0, 0}, 1.6);
    b.op(field::NodeKind::blend, {a, c});
    const field::Model m = b.model();
    const field::Field f(m);
    const int res = GENERATE(40, 60);
    CAPTURE(res);
    Blackboard board(f.bounds(), {64, res});
    polygonise(f, board);
    const auto rough = agents::process_polygons(f, board, m.camera);
    const auto found = points_of(rough, FeatureKind::curvature);
    REQUIRE(found.size() > 10);
    // Every rough point, moved to the surface, has |H| small compared with
    // the spheres' curvature, and the points form two loops around the neck.
    field::Evaluator ev(f);
    double worst = 0.0;
    for (const glm::dvec3& p : found) {
        const auto q = agents::correct_to_surface(ev, p, 20);
        worst = std::max(worst, std::abs(ev.curvature(q.position).mean));
    }
    CAPTURE(worst, found.size());
    CHECK(worst < 0.25 / (kIsoRadius * 1.6));
    std::size_t loops = 0;
    for (const FeatureLine& l : rough.lines) loops += l.kind == FeatureKind::curvature && l.closed;
    CHECK(loops == 2);
    CHECK(points_of(rough, FeatureKind::crease).empty());
}

TEST_CASE("process_polygons: the same rough lines for 1, 2 and 8 threads") {
    tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 8);
    auto flatten = [](const agents::RoughFeatures& r) {
        std::vector<double> out;
        for (const FeatureLine& l : r.lines) {
            out.push_back(static_cast<double>(l.kind));
            out.push_back(l.closed);
            for (const auto& p : l.points) out.insert(out.end(), {p.x, p.y, p.z});
        }
        return out;
    };
    const auto one = flatten(two_spheres(20, 1)->rough);
    REQUIRE(one.size() > 100);
    CHECK(flatten(two_spheres(20, 2)->rough) == one);
    CHECK(flatten(two_spheres(20, 8)->rough) == one);
}

TEST_CASE("process_polygons searches each mesh edge for a discontinuity once") {
    // The crease role registered a second time under another name asks
    // about every edge the first one asked about: its answers come from the
    // first search (the same points), at no evaluation. Edges on voxel
    // faces are asked by both their voxels, and the silhouette role asks
    // about the crease edges its sign changes on: each is searched once.
    auto run = [](bool twice) {
        auto s = two_spheres(20);
        agents::BehaviourRegistry r;
        const agents::BehaviourInfo& crease = agents::builtin_behaviours().at("polygon_crease");
        r.add(crease);
        r.add(agents::builtin_behaviours().at("polygon_silhouette"));
        if (twice) {
            agents::BehaviourInfo again = crease;
            again.name = "polygon_crease_again";
            r.add(again);
        }
        field::EvaluationCounter counter;
        agents::PolygonProcessingOptions o;
        o.behaviours = &r;
        o.counter = &counter;
        const agents::RoughFeatures rough = agents::process_polygons(*s->field, *s->board, s->model.camera, o);
        return std::pair{counter.total(), rough.crease_points};
    };
    const auto [once, points] = run(false);
    const auto [both, points_both] = run(true);
    REQUIRE(points > 10);
    CHECK(points_both == 2 * points);
    CHECK(both == once);
}

TEST_CASE("process_polygons searches no edge that bends smoothly") {
    // Dense ball unions have many mesh edges whose normals turn by more
    // than the crease angle over one ball's own surface. Those whose turn
    // is what the Hessians at their ends predict are not searched: the
    // crease crossings found are among those a search of every wide edge
    // finds (the same search on the same edge gives the same point), nearly
    // all of them, at far fewer evaluations. The boards without Hessians
    // search every wide edge.
    for (const unsigned seed : {1u, 2u}) {
        CAPTURE(seed);
        const field::Model model = test::dense_cluster(150, seed);
        const field::Field f(model);
        auto run = [&](bool hessians) {
            Blackboard board(f.bounds(), BlackboardOptions{64, 20});
            polygonise(f, board);
            if (!hessians)
                for (const VoxelKey& k : board.keys()) board.update_existing(k, [](Voxel& v) { v.vertex_hessians.clear(); });
            field::EvaluationCounter counter;
            agents::PolygonProcessingOptions o;
            o.counter = &counter;
            o.shallow_creases = false;  // narrow edges searched: the rule below
            const agents::RoughFeatures rough = agents::process_polygons(f, board, model.camera, o);
            return std::pair{counter.total(), points_of(rough, FeatureKind::crease)};
        };
        const auto [all_evals, all_points] = run(false);
        const auto [evals, points] = run(true);
        CAPTURE(all_evals, evals, all_points.size(), points.size());
        REQUIRE(all_points.size() > 500);
        std::size_t among = 0;
        for (const glm::dvec3& p : points)
            among += std::find(all_points.begin(), all_points.end(), p) != all_points.end();
        CHECK(among == points.size());
        // Measured 0.990 and 0.981: the crossings not found lie within a
        // voxel of one found on the same crease.
        CHECK(static_cast<double>(points.size()) >= 0.97 * static_cast<double>(all_points.size()));
        CHECK(static_cast<double>(evals) <= 0.8 * static_cast<double>(all_evals));  // measured 0.74 and 0.76
    }
}

TEST_CASE("process_polygons finds a shallow crease whose edges turn by less than the crease angle") {
    // Two balls that overlap far meet on a circle where their normals are
    // only 2·asin(d / 2r) apart (18° to 26° here): few mesh edges across it
    // turn by the crease angle (30°), but every one bends off what the
    // curvature at its ends predicts by the dihedral angle. The crossings
    // found lie on the circle, all the way round.
    for (const double d : {0.14, 0.17, 0.2}) {
        CAPTURE(d);
        test::TreeBuilder b;
        const glm::dvec3 ca(-0.5 * d, 0.03, -0.02), cb(0.5 * d, 0.03, -0.02);
        b.op(field::NodeKind::union_, {b.point(ca, 1.0), b.point(cb, 1.0)});
        field::Model model = b.model();
        model.camera.eye = {0.3, 0.2, 4.0};
        const field::Field f(model);
        const double r = kIsoRadius, rho = std::sqrt(r * r - 0.25 * d * d);
        const glm::dvec3 centre = 0.5 * (ca + cb);
        auto sectors = [&](bool shallow) {
            Blackboard board(f.bounds(), BlackboardOptions{64, 20});
            polygonise(f, board);
            agents::PolygonProcessingOptions o;
            o.shallow_creases = shallow;
            const auto points = points_of(agents::process_polygons(f, board, model.camera, o), FeatureKind::crease);
            // Each crossing on the circle; the twelve sectors it falls in.
            std::set<int> hit;
            for (const glm::dvec3& p : points) {
                const glm::dvec3 q = p - centre;
                CHECK(std::abs(q.x) < 1e-3);
                CHECK(std::abs(std::hypot(q.y, q.z) - rho) < 1e-3);
                const double a = std::atan2(q.z, q.y) + std::numbers::pi;
                hit.insert(std::min(11, static_cast<int>(a / (std::numbers::pi / 6.0))));
            }
            return hit.size();
        };
        const std::size_t with = sectors(true), without = sectors(false);
        CAPTURE(with, without);
        CHECK(with == 12);
        CHECK(without <= 3);  // measured 0 for each distance
    }
}
