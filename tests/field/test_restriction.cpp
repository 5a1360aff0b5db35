// The Embree-restricted evaluations equal the full tree's; batches equal
// single points; evaluations are counted exactly, also across threads.

#include "field/detail/region_cache.hpp"
#include "field/evaluator.hpp"
#include "field/loader.hpp"
#include "tests/util/random_models.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <filesystem>
#include <random>
#include <span>
#include <thread>
#include <tuple>

using namespace smarticles;

namespace {

std::vector<std::pair<std::string, field::Model>> all_models() {
    auto models = test::node_type_models();
    models.emplace_back("cluster40", test::sphere_cluster(40, 5));
    models.emplace_back("blend200", test::sphere_cluster(200, 6, 8.0, 1.0, field::NodeKind::blend));
    const std::filesystem::path dir = std::filesystem::path(SMARTICLES_SOURCE_DIR) / "models";
    if (std::filesystem::is_directory(dir))
        for (const auto& e : std::filesystem::directory_iterator(dir))
            if (e.path().extension() == ".json")
                models.emplace_back(e.path().filename().string(), field::load_model_file(e.path().string()).model);
    return models;
}

std::vector<glm::dvec3> random_points(const field::Box& box, int n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-0.1, 1.1);  // a margin outside the support too
    std::vector<glm::dvec3> pts(n);
    for (auto& p : pts) p = box.lo + glm::dvec3{u(rng), u(rng), u(rng)} * box.extent();
    return pts;
}

/// The full tree's value and gradient at each point.
std::vector<field::Sample> full_samples(const field::Field& f, const std::vector<glm::dvec3>& pts) {
    std::vector<field::Sample> full(pts.size());
    field::Evaluator ev(f, field::Restriction::full);
    ev.evaluate(pts, full);
    return full;
}

/// Whether every thread's samples are the full tree's, bit for bit.
bool all_full(const std::vector<std::vector<field::Sample>>& out, const std::vector<field::Sample>& full) {
    for (const auto& samples : out)
        for (std::size_t i = 0; i < full.size(); ++i)
            if (samples[i].value != full[i].value || samples[i].gradient != full[i].gradient) return false;
    return true;
}

}  // namespace

TEST_CASE("Evaluator restricted evaluation equals full-tree evaluation") {
    for (auto& [name, model] : all_models()) {
        SECTION(name) {
            const field::Field f(model);
            const auto pts = random_points(f.support(), 10000, 17);
            std::vector<field::Sample> full(pts.size()), region(pts.size()), query(pts.size());
            field::Evaluator ef(f, field::Restriction::full), er(f, field::Restriction::region),
                eq(f, field::Restriction::point_query);
            ef.evaluate(pts, full);
            er.evaluate(pts, region);
            eq.evaluate(pts, query);
            int nonzero = 0;
            for (std::size_t i = 0; i < pts.size(); ++i) {
                CAPTURE(name, i, full[i].value, region[i].value, query[i].value);
                REQUIRE(std::abs(full[i].value - region[i].value) <= 1e-6);
                REQUIRE(std::abs(full[i].value - query[i].value) <= 1e-6);
                REQUIRE(glm::length(full[i].gradient - region[i].gradient) <= 1e-6);
                REQUIRE(glm::length(full[i].gradient - query[i].gradient) <= 1e-6);
                nonzero += full[i].value != 0.0;
            }
            CAPTURE(name, nonzero);
            CHECK(nonzero > 300);  // the points exercise the field, not just empty space
            CHECK(er.regions_built() > 0);
        }
    }
}

TEST_CASE("a new evaluator finds the regions built before without a lock, on several threads") {
    // Four threads each make an evaluator for every 64 points. Once every
    // region is built, no lookup takes a shard's lock (the regions are
    // found in the cache's table), and the values and gradients are the
    // full tree's, bit for bit. Three point seeds.
    const field::Model model = test::sphere_cluster(150, 11);
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        const field::Field f(model);
        const std::vector<glm::dvec3> pts = random_points(f.bounds(), 4000, seed);
        const std::vector<field::Sample> full = full_samples(f, pts);
        constexpr int kThreads = 4;
        constexpr std::size_t kChunk = 64;
        std::vector<std::vector<field::Sample>> out(kThreads, std::vector<field::Sample>(pts.size()));
        auto pass = [&] {
            std::vector<std::thread> threads;
            for (int t = 0; t < kThreads; ++t)
                threads.emplace_back([&, t] {
                    const std::size_t chunks = (pts.size() + kChunk - 1) / kChunk;
                    for (std::size_t c = 0; c < chunks; ++c) {
                        // Each thread starts a quarter of the chunks further on.
                        const std::size_t first = (c + chunks * static_cast<std::size_t>(t) / kThreads) % chunks * kChunk;
                        const std::size_t n = std::min(kChunk, pts.size() - first);
                        field::Evaluator ev(f, field::Restriction::region);
                        ev.evaluate(std::span(pts).subspan(first, n), std::span(out[t]).subspan(first, n));
                    }
                });
            for (auto& th : threads) th.join();
        };
        pass();  // builds the regions (some lookups wait on a lock)
        const std::size_t regions = f.regions().size();
        const std::uint64_t locked = f.regions().locked_lookups();
        CHECK(regions > 10);
        CHECK(locked >= regions);
        pass();  // finds them all
        CHECK(f.regions().size() == regions);
        CHECK(f.regions().locked_lookups() == locked);
        CHECK(all_full(out, full));
    }
}

TEST_CASE("evaluators on several threads build each region once for the field") {
    // Four threads, each with its own evaluator, evaluate the same points
    // (each thread in its own order): every region's tape is built once
    // for them all (the field's shared cache), and each value and gradient
    // is the full tree's, bit for bit. Three models, three point seeds.
    for (const auto& [name, model] : std::vector<std::pair<std::string, field::Model>>{
             {"cluster40", test::sphere_cluster(40, 5)},
             {"cluster150", test::sphere_cluster(150, 11)},
             {"blend200", test::sphere_cluster(200, 6, 8.0, 1.0, field::NodeKind::blend)}})
        for (const unsigned seed : {1u, 2u, 3u}) {
            CAPTURE(name, seed);
            const field::Field f(model);
            const std::vector<glm::dvec3> pts = random_points(f.bounds(), 4000, seed);
            const std::vector<field::Sample> full = full_samples(f, pts);
            constexpr int kThreads = 4;
            std::vector<std::vector<field::Sample>> out(kThreads, std::vector<field::Sample>(pts.size()));
            std::vector<std::uint64_t> built(kThreads, 0);
            std::vector<std::thread> threads;
            for (int t = 0; t < kThreads; ++t)
                threads.emplace_back([&, t] {
                    field::Evaluator ev(f, field::Restriction::region);
                    // Thread t starts a quarter of the points further on.
                    const std::size_t n = pts.size(), from = n * static_cast<std::size_t>(t) / kThreads;
                    for (std::size_t k = 0; k < n; ++k) {
                        const std::size_t i = (from + k) % n;
                        out[t][i] = ev.sample(pts[i]);
                    }
                    built[t] = ev.regions_built();
                });
            for (auto& th : threads) th.join();
            std::uint64_t total = 0;
            for (const std::uint64_t b : built) total += b;
            CHECK(total == f.regions().size());
            CHECK(total > 10);
            CHECK(all_full(out, full));
        }
}

TEST_CASE("Evaluator::evaluate batch equals scalar") {
    const field::Model m = test::sphere_cluster(40, 9);
    const field::Field f(m);
    const auto pts = random_points(f.support(), 2000, 4);
    for (auto r : {field::Restriction::full, field::Restriction::region, field::Restriction::point_query}) {
        field::Evaluator batch(f, r), single(f, r);
        std::vector<field::Sample> out(pts.size());
        batch.evaluate(pts, out);
        std::vector<double> vals(pts.size());
        batch.values(pts, vals);
        for (std::size_t i = 0; i < pts.size(); ++i) {
            const field::Sample s = single.sample(pts[i]);
            CAPTURE(i);
            REQUIRE(s.value == out[i].value);
            REQUIRE(s.gradient == out[i].gradient);
            REQUIRE(vals[i] == out[i].value);
        }
    }
}

TEST_CASE("Field::evaluations counts every evaluation") {
    const field::Model m = test::sphere_cluster(12, 2);
    const field::Field f(m);
    const auto pts = random_points(f.support(), 500, 8);
    std::vector<field::Sample> out(pts.size());
    {
        field::Evaluator ev(f);
        ev.evaluate(pts, out);
        CHECK(ev.evaluations() == 500);
        const field::Curvature c = ev.curvature(pts[0]);  // one walk with the closed-form Hessian
        CHECK(ev.evaluations() == 501);
        ev.curvature_numerical(pts[0]);  // the sample and 6 gradients
        CHECK(ev.evaluations() == 508);
        ev.attribute(pts[1]);
        CHECK(ev.evaluations() == 509);
        glm::dmat3 h;  // the same walk as curvature's, without the shape operator
        const field::Sample s = ev.sample(pts[0], h);
        CHECK(ev.evaluations() == 510);
        CHECK(s.value == c.value);
        CHECK(s.gradient == c.gradient);
        CHECK(h == c.hessian);
    }
    CHECK(f.evaluations() == 510);  // kept after the evaluator is gone

    SECTION("concurrently, one evaluator per thread") {
        tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators;
        std::atomic<std::uint64_t> reads{0}, wrong{0};
        tbb::parallel_for(0, 4000, [&](int i) {
            auto& ev = evaluators.local();
            if (!ev) ev = std::make_unique<field::Evaluator>(f);
            const field::Sample s = ev->sample(pts[i % pts.size()]);
            wrong += s.value != out[i % pts.size()].value;  // Catch's assertions are not for worker threads
            if (i % 100 == 0) reads += f.evaluations() > 0;  // summing while others count
        });
        CHECK(wrong == 0);
        CHECK(reads == 40);
        CHECK(f.evaluations() == 510 + 4000);
    }
}

TEST_CASE("Evaluator::attribute is the label of the largest contributor") {
    test::TreeBuilder b;
    const auto left = b.point({-0.5, 0, 0}, 2.0, 1.0, "left");
    const auto right = b.point({0.5, 0, 0}, 2.0, 1.0, "right");
    const auto lone = b.point({3.0, 0, 0}, 1.0);
    const auto grp = b.op(field::NodeKind::blend, {lone});
    field::BlobTree dummy;
    (void)dummy;
    b.op(field::NodeKind::union_, {left, right, grp});
    field::Model m = b.model();
    m.tree.nodes[grp].attr = "group";  // inherited by its unlabelled primitive
    const field::Field f(m);
    field::Evaluator ev(f);
    const glm::dvec3 p(-0.6, 0.3, 0.0);
    const double fl = std::pow(1.0 - glm::dot(p - glm::dvec3(-0.5, 0, 0), p - glm::dvec3(-0.5, 0, 0)) / 4.0, 3);
    const double fr = std::pow(1.0 - glm::dot(p - glm::dvec3(0.5, 0, 0), p - glm::dvec3(0.5, 0, 0)) / 4.0, 3);
    const auto contributions = ev.contributions(p);
    REQUIRE(contributions.size() == 2);
    CHECK(contributions[0].value == Approx(fl));
    CHECK(contributions[1].value == Approx(fr));
    const field::Attribute a = ev.attribute(p);
    CHECK(a.label == "left");
    CHECK(a.ratio == Approx(fl / (fl + fr)));
    CHECK(ev.attribute({3.1, 0, 0}).label == "group");
    CHECK(ev.attribute({3.1, 0, 0}).ratio == Approx(1.0));
    CHECK(ev.attribute({10, 10, 10}).primitive == -1);
    CHECK(m.tree.labels() == std::vector<std::string>{"left", "right", "group"});
}

TEST_CASE("Field::node_bounds contain the surface") {
    const field::Model m = test::sphere_cluster(12, 3);
    const field::Field f(m);
    const double r = std::sqrt(1.0 - std::cbrt(0.5));
    for (const auto& n : m.tree.nodes) {
        if (n.kind != field::NodeKind::point) continue;
        CHECK(f.bounds().contains(n.prim.p0 + glm::dvec3(r, 0, 0)));
        CHECK(f.bounds().contains(n.prim.p0 - glm::dvec3(0, r, 0)));
    }
    // Tight: the union's bounds are the union of the spheres' supports (R = 1).
    field::Box expect;
    for (const auto& n : m.tree.nodes)
        if (n.kind == field::NodeKind::point) expect.extend(field::Box{n.prim.p0 - 1.0, n.prim.p0 + 1.0});
    CHECK(f.bounds().lo.x == Approx(expect.lo.x));
    CHECK(f.bounds().hi.z == Approx(expect.hi.z));
}

TEST_CASE("Field::node_surface_bounds bound where each node reaches iso, in closed form") {
    // A point primitive of weight w reaches iso 0.5 within
    // R sqrt(1 - cbrt(0.5 / w)) of its centre; one of weight below iso never
    // does. Unions, intersections and differences combine their operands'
    // boxes; a blend's is its support's, as its sum reaches iso where no
    // operand does. A transform maps its child's box.
    test::TreeBuilder b;
    const auto a = b.point({0, 0, 0}, 1.0);             // 0.4542 of R
    const auto c = b.point({0.5, 0, 0}, 1.0, 2.0);      // 0.6083 of R
    const auto faint = b.point({0, 3, 0}, 1.0, 0.4);    // never reaches iso
    const auto both = b.op(field::NodeKind::intersection, {a, c});
    const auto cut = b.op(field::NodeKind::difference, {b.point({0, 0, 4}, 1.0), b.point({0, 0.5, 4}, 1.0)});
    const auto sum = b.op(field::NodeKind::blend, {b.point({5, 0, 0}, 1.0), b.point({5.8, 0, 0}, 1.0)});
    field::WarpParams twice;
    twice.scale = 2.0;
    twice.translate = {0, -6, 0};
    const auto big = b.warp(field::NodeKind::transform, twice, b.point({0, 0, 0}, 1.0));
    const auto root = b.op(field::NodeKind::union_, {both, faint, cut, sum, big});
    const field::Model m = b.model();
    const field::Field f(m);
    const std::vector<field::Box>& s = f.node_surface_bounds();
    const double ra = std::sqrt(1.0 - std::cbrt(0.5)), rc = std::sqrt(1.0 - std::cbrt(0.25));
    auto is_box = [](const field::Box& box, glm::dvec3 lo, glm::dvec3 hi) {
        return glm::length(box.lo - lo) < 1e-12 && glm::length(box.hi - hi) < 1e-12;
    };
    CHECK(is_box(s[a], glm::dvec3(-ra), glm::dvec3(ra)));
    CHECK(is_box(s[c], glm::dvec3(0.5 - rc, -rc, -rc), glm::dvec3(0.5 + rc, rc, rc)));
    CHECK(s[faint].empty());
    CHECK(!f.node_bounds()[faint].empty());
    CHECK(is_box(s[both], glm::dvec3(0.5 - rc, -ra, -ra), glm::dvec3(ra, ra, ra)));
    CHECK(is_box(s[cut], glm::dvec3(-ra, -ra, 4 - ra), glm::dvec3(ra, ra, 4 + ra)));
    CHECK(is_box(s[sum], glm::dvec3(4, -1, -1), glm::dvec3(6.8, 1, 1)));
    CHECK(is_box(s[big], glm::dvec3(-2 * ra, -6 - 2 * ra, -2 * ra), glm::dvec3(2 * ra, -6 + 2 * ra, 2 * ra)));
    CHECK(is_box(s[root], glm::dvec3(-2 * ra, -6 - 2 * ra, -1), glm::dvec3(6.8, 1, 4 + ra)));
    // The boxes hold the surface: a lone ball's reaches iso on its box's faces.
    field::Evaluator ev(f);
    CHECK(ev.value({ra, 0, 0}) == Approx(0.5).margin(1e-12));
    CHECK(ev.value({0, -6 + 2 * ra, 0}) == Approx(0.5).margin(1e-12));
}

TEST_CASE("nested transforms map bounds as one composed transform") {
    // 40 rotations by 9° about z make a full turn: the composed map is the
    // identity, so the point's support stays the cube [-1, 1]³. Boxing after
    // every rotation would grow it by up to cos 9° + sin 9° per level.
    const int levels = 40;
    std::string text = R"({"root": )";
    for (int i = 0; i < levels; ++i) text += R"({"op": "transform", "rotate_deg": [0, 0, 9], "child": )";
    text += R"({"prim": "point", "center": [0.5, 0, 0], "radius": 1})" + std::string(levels, '}') + "}";
    const field::Field f(field::parse_model(text).model);
    REQUIRE(f.primitive_count() == 1);
    const field::Box& s = f.primitive_support(0);
    CHECK(s.lo.x == Approx(-0.5).margin(1e-9));
    CHECK(s.hi.x == Approx(1.5).margin(1e-9));
    CHECK(s.lo.y == Approx(-1.0).margin(1e-9));
    CHECK(s.hi.y == Approx(1.0).margin(1e-9));
    // Every node's bounds, in world space, are the same cube.
    for (const field::Box& b : f.node_bounds()) {
        CHECK(b.lo.y == Approx(-1.0).margin(1e-9));
        CHECK(b.hi.y == Approx(1.0).margin(1e-9));
    }
    // A bend above the chain checks its domain against the tight bounds (a
    // box per level made this chain's bounds 218 wide, beyond any bend).
    const std::string bent = R"({"root": {"op": "bend", "axis": "x", "rate": 0.2, "child": )" + text.substr(9) + "}";
    const field::Field g(field::parse_model(bent).model);
    CHECK(g.primitive_support(0).extent().x < 2.5);
}

TEST_CASE("a subtree's tape is that subtree's field alone, through the warps above it") {
    // root = union(twist(transform(blend(line, point, circle))), point): the
    // blend's subtree tape equals the field of a model whose root is
    // twist(transform(blend(...))), and the transform's equals it too; the
    // second point's is that point's alone. Values and gradients agree at
    // random points, pruned to every primitive or to those near the point.
    auto build = [](bool whole) {
        test::TreeBuilder b;
        const auto l = b.line({-0.9, 0, 0}, {0.9, 0.1, 0.1}, 0.6);
        const auto p = b.point({0.3, 0.4, 0.0}, 0.7);
        const auto c = b.circle({-0.3, 0, -0.1}, {1, 0.2, 0}, 0.4, 0.5);
        const auto bl = b.op(field::NodeKind::blend, {l, p, c});
        field::WarpParams tr;
        tr.rotate_deg = {15, 25, -40};
        tr.scale = 0.8;
        tr.translate = {0.1, 0.2, -0.1};
        const auto w0 = b.warp(field::NodeKind::transform, tr, bl);
        field::WarpParams tw;
        tw.axis = field::Axis::x;
        tw.rate = 0.9;
        const auto w1 = b.warp(field::NodeKind::twist, tw, w0);
        if (whole) b.op(field::NodeKind::union_, {w1, b.point({1.2, 0.3, 0.2}, 0.9)});
        return b.model();
    };
    const field::Model whole = build(true), part = build(false);
    test::TreeBuilder lone;
    lone.point({1.2, 0.3, 0.2}, 0.9);
    const field::Model point = lone.model();
    const field::Field f(whole), g(part), h(point);
    const std::vector<field::FlatNode>& flat = f.flat();
    auto preorder_of = [&](field::NodeKind kind) {
        for (std::uint32_t i = 0; i < flat.size(); ++i)
            if (flat[i].kind == kind) return i;
        FAIL("no node of that kind");
        return 0u;
    };
    const std::uint32_t blend = preorder_of(field::NodeKind::blend);
    std::vector<std::uint32_t> all(f.primitive_count());
    for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
    std::vector<std::uint32_t> scratch;
    const field::Tape blend_tape = f.prune_subtree(blend, all, scratch);
    const field::Tape warp_tape = f.prune_subtree(preorder_of(field::NodeKind::twist), all, scratch);
    const std::uint32_t last = static_cast<std::uint32_t>(f.primitive_count() - 1);
    const field::Tape point_tape = f.prune_subtree(f.primitive_preorder(last), all, scratch);
    CHECK(f.prune_subtree(blend, std::vector<std::uint32_t>{last}, scratch).empty());  // not in the subtree
    field::Evaluator ev(f), ref(g, field::Restriction::full), ref_point(h, field::Restriction::full);
    for (const unsigned seed : {1u, 2u, 3u})
        for (const glm::dvec3& x : random_points(f.support(), 200, seed)) {
            const field::Sample want = ref.sample(x);
            std::vector<std::uint32_t> near;
            f.primitives_containing(x, near);
            std::sort(near.begin(), near.end());
            for (const field::Tape* t : {&blend_tape, &warp_tape}) {
                const field::Sample got = ev.sample(*t, x);
                REQUIRE(got.value == Approx(want.value).margin(1e-12));
                REQUIRE(glm::length(got.gradient - want.gradient) <= 1e-10);
            }
            const field::Sample pruned = ev.sample(f.prune_subtree(blend, near, scratch), x);
            REQUIRE(pruned.value == Approx(want.value).margin(1e-12));
            REQUIRE(ev.sample(point_tape, x).value == Approx(ref_point.value(x)).margin(1e-12));
        }
}

TEST_CASE("Field::ray_supports gives the stretches of a ray inside the supports, grazing rays too") {
    // Against the slab test of every support box, on rays from random points
    // (some outside the supports) in random directions, and on rays along a
    // box's face and through its corner.
    for (const unsigned seed : {11u, 12u, 13u}) {
        const field::Model m = test::sphere_cluster(60, seed, 6.0, 1.0);
        const field::Field f(m);
        const std::vector<glm::dvec3> from = random_points(f.support(), 300, seed);
        std::mt19937 rng(seed + 100);
        std::normal_distribution<double> g(0.0, 1.0);
        std::vector<std::pair<glm::dvec3, glm::dvec3>> rays;
        for (const glm::dvec3& p : from) rays.push_back({p, glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)))});
        const field::Box& b0 = f.primitive_support(0);
        rays.push_back({glm::dvec3(b0.lo.x - 1.0, b0.hi.y, b0.lo.z), {1, 0, 0}});     // along a face's edge
        rays.push_back({b0.lo - 1.0, glm::normalize(b0.hi - b0.lo)});                  // through two corners
        rays.push_back({glm::dvec3(b0.lo.x - 1.0, b0.lo.y, b0.hi.z), {1, 0, 0}});
        std::size_t differ = 0, met = 0;
        for (const auto& [p, d] : rays) {
            const double t_max = 20.0;
            std::vector<field::RaySpan> spans;
            f.ray_supports(p, d, t_max, spans);
            std::vector<std::tuple<std::uint32_t, double, double>> got, want;
            for (const field::RaySpan& s : spans) got.push_back({s.primitive, s.t0, s.t1});
            for (std::uint32_t i = 0; i < f.primitive_count(); ++i) {
                const field::Box& b = f.primitive_support(i);
                double t0 = 0.0, t1 = t_max;
                for (int a = 0; a < 3; ++a) {
                    if (d[a] == 0.0) {
                        if (p[a] < b.lo[a] || p[a] > b.hi[a]) t1 = -1.0;
                        continue;
                    }
                    const double u = (b.lo[a] - p[a]) / d[a], v = (b.hi[a] - p[a]) / d[a];
                    t0 = std::max(t0, std::min(u, v));
                    t1 = std::min(t1, std::max(u, v));
                }
                if (t0 <= t1) want.push_back({i, t0, t1});
            }
            std::sort(got.begin(), got.end());
            std::sort(want.begin(), want.end());
            met += !want.empty();
            differ += got != want;
        }
        CAPTURE(seed, met);
        CHECK(met > 100);
        CHECK(differ == 0);
    }
}

TEST_CASE("Field::primitive_slope bounds the field's gradient by the primitives whose supports hold the point") {
    // At random points of every node type's model (warps and transforms
    // included), the bundled models and clusters: |∇f| is at most the sum of
    // the bounds of the primitives there. For one ball the bound is the
    // kernel's steepest slope, 6 w (1/√5)(4/5)² / R, at d = R/√5.
    std::size_t finite = 0, checked = 0;
    auto models = all_models();
    {
        // A transform that shrinks (scale 0.4) steepens the field 2.5 times.
        test::TreeBuilder b;
        field::WarpParams t;
        t.scale = 0.4;
        t.rotate_deg = {30, 10, -20};
        t.translate = {0.2, 0.1, 0.0};
        b.warp(field::NodeKind::transform, t, b.op(field::NodeKind::blend, {b.point({0, 0, 0}, 1.0), b.point({0.5, 0, 0}, 1.0)}));
        models.emplace_back("shrunk", b.model());
    }
    {
        // A Ricci blend with n < 1 steepens where one operand is small.
        test::TreeBuilder b;
        b.op(field::NodeKind::ricci, {b.point({0, 0, 0}, 1.0), b.point({0.8, 0, 0}, 1.0)}, 0.5);
        models.emplace_back("ricci n 0.5", b.model());
    }
    for (const auto& [name, m] : models) {
        CAPTURE(name);
        const field::Field f(m);
        field::Evaluator ev(f, field::Restriction::full);
        std::vector<std::uint32_t> here;
        std::vector<std::pair<std::uint32_t, double>> scratch;
        std::size_t worse = 0, tree_worse = 0, above_sum = 0;
        for (const unsigned seed : {21u, 22u}) {
            for (const glm::dvec3& p : random_points(f.support(), 400, seed)) {
                here.clear();
                f.primitives_containing(p, here);
                double bound = 0.0;
                for (const std::uint32_t i : here) bound += f.primitive_slope(i);
                const double tree = f.slope_bound(here, scratch);
                const double g = glm::length(ev.sample(p).gradient);
                worse += g > bound * (1.0 + 1e-9) + 1e-12;
                tree_worse += g > tree * (1.0 + 1e-9) + 1e-12;
                above_sum += tree > bound * (1.0 + 1e-12);
                checked += !here.empty();
            }
        }
        CHECK(tree_worse == 0);
        CHECK(above_sum == 0);
        for (std::uint32_t i = 0; i < f.primitive_count(); ++i) finite += std::isfinite(f.primitive_slope(i));
        CHECK(worse == 0);
    }
    CHECK(checked > 5000);
    CHECK(finite > 100);  // all but the primitives under twists, tapers and bends

    test::TreeBuilder b;
    const double R = 1.3, w = 0.9;
    b.point({0.1, 0.2, 0.3}, R, w);
    const field::Model one = b.model();
    const field::Field f(one);
    field::Evaluator ev(f, field::Restriction::full);
    double steepest = 0.0;
    for (double d = 0.0; d < R; d += 1e-4 * R)
        steepest = std::max(steepest, glm::length(ev.sample(glm::dvec3(0.1 + d, 0.2, 0.3)).gradient));
    const double exact = 6.0 * w / std::sqrt(5.0) * (16.0 / 25.0) / R;
    CHECK(steepest == Approx(exact).epsilon(1e-6));
    CHECK(f.primitive_slope(0) == Approx(exact).epsilon(1e-12));
}

TEST_CASE("Field::slope_bound takes a union's steepest operand and a blend's sum") {
    // Balls of radii 0.5–1.5 under a union, a blend of two of them beside
    // them, a difference cutting one: the bound over a set of primitives is
    // the closed-form combination of their kernels' steepest slopes.
    test::TreeBuilder b;
    const std::uint32_t p0 = b.point({0, 0, 0}, 1.0), p1 = b.point({2, 0, 0}, 0.5), p2 = b.point({4, 0, 0}, 1.5);
    const std::uint32_t q0 = b.point({0, 3, 0}, 1.0, 2.0), q1 = b.point({0.5, 3, 0}, 0.8);
    const std::uint32_t c0 = b.point({6, 0, 0}, 1.0), c1 = b.point({6.5, 0, 0}, 0.4);
    b.op(field::NodeKind::union_, {p0, p1, p2, b.op(field::NodeKind::blend, {q0, q1}),
                                   b.op(field::NodeKind::difference, {c0, c1})});
    const field::Model m = b.model();
    const field::Field f(m);
    std::vector<std::pair<std::uint32_t, double>> scratch;
    auto slope = [](double w, double r) { return 6.0 / std::sqrt(5.0) * (16.0 / 25.0) * w / r; };
    // Primitive indices follow the leaves' order in the tree.
    auto bound = [&](std::initializer_list<std::uint32_t> prims) {
        const std::vector<std::uint32_t> v(prims);
        return f.slope_bound(v, scratch);
    };
    CHECK(bound({}) == 0.0);
    CHECK(bound({0}) == Approx(slope(1.0, 1.0)).epsilon(1e-12));
    CHECK(bound({0, 1, 2}) == Approx(slope(1.0, 0.5)).epsilon(1e-12));            // the steepest
    CHECK(bound({3, 4}) == Approx(slope(2.0, 1.0) + slope(1.0, 0.8)).epsilon(1e-12));  // a blend: the sum
    CHECK(bound({2, 3, 4}) == Approx(slope(2.0, 1.0) + slope(1.0, 0.8)).epsilon(1e-12));
    CHECK(bound({5, 6}) == Approx(slope(1.0, 0.4)).epsilon(1e-12));              // a difference: the steepest
    CHECK(bound({0, 1, 2, 3, 4, 5, 6}) ==
          Approx(std::max(slope(1.0, 0.4), slope(2.0, 1.0) + slope(1.0, 0.8))).epsilon(1e-12));
    for (std::uint32_t i = 0; i < f.primitive_count(); ++i) CHECK(bound({i}) == f.primitive_slope(i));
}
