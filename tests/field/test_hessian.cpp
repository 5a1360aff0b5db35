// Closed-form Hessians (one walk of the tape) against the numerical reference
// (central differences of the analytic gradient) for every primitive kind,
// every operator, transforms and warps, alone and nested, at points near the
// surface; how curvature samples are counted; batch against scalar; the
// restrictions against the full tape.

#include "field/evaluator.hpp"
#include "field/loader.hpp"
#include "tests/util/random_models.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <random>

using namespace smarticles;
using test::TreeBuilder;

namespace {

double frobenius(const glm::dmat3& m) {
    double s = 0.0;
    for (int i = 0; i < 3; ++i) s += glm::dot(m[i], m[i]);
    return std::sqrt(s);
}

// Models beyond one per node type: Ricci exponents below and above 2 (the
// second-order term changes sign), point blocks with negative weights and
// under warps, chains of curved warps (their second derivatives compose),
// CSG with several operands, and the models shipped with smarticles.
std::vector<std::pair<std::string, field::Model>> hessian_models() {
    auto models = test::node_type_models();
    for (const double n : {0.8, 1.6, 8.0}) {
        TreeBuilder b;
        const auto a = b.point({-0.4, 0.1, 0}, 1.5);
        const auto c = b.circle({0.3, -0.2, 0.1}, {0.3, 1, 0.2}, 0.8, 0.9);
        b.op(field::NodeKind::ricci, {a, c}, n);
        models.emplace_back("ricci n=" + std::to_string(n), b.model());
    }
    {
        TreeBuilder b;
        std::vector<std::uint32_t> kids;
        kids.push_back(b.point({0, 0, 0}, 1.4));
        kids.push_back(b.point({0.9, 0.2, 0}, 1.1));
        kids.push_back(b.point({0.3, 0.8, 0.3}, 0.9, -0.4));
        kids.push_back(b.point({-0.5, -0.6, 0.2}, 1.0, 0.7));
        kids.push_back(b.line({-1, 0, -0.5}, {1, 0.1, -0.6}, 0.7));
        b.op(field::NodeKind::blend, kids);
        models.emplace_back("point block", b.model());
    }
    {
        TreeBuilder b;
        const auto p0 = b.point({0, 0, -0.6}, 1.0);
        const auto p1 = b.point({0.5, 0, 0.4}, 1.0);
        const auto p2 = b.point({-0.3, 0.4, 0.5}, 0.9);
        const auto bl = b.op(field::NodeKind::blend, {p0, p1, p2});
        field::WarpParams tw;
        tw.axis = field::Axis::z;
        tw.rate = 1.3;
        const auto t = b.warp(field::NodeKind::twist, tw, bl);
        field::WarpParams bd;
        bd.axis = field::Axis::z;
        bd.rate = 0.4;
        b.warp(field::NodeKind::bend, bd, t);
        models.emplace_back("point block under twist and bend", b.model());
    }
    {
        TreeBuilder b;
        const auto l = b.line({-0.9, 0, 0}, {0.9, 0.1, 0.1}, 0.6);
        const auto d = b.disc({0.2, 0.1, 0.2}, {0.2, 0.3, 1}, 0.5, 0.5);
        const auto c = b.circle({-0.3, 0, -0.1}, {1, 0.2, 0}, 0.4, 0.5);
        const auto bl = b.op(field::NodeKind::blend, {l, d, c});
        field::WarpParams tr;
        tr.rotate_deg = {15, 25, -40};
        tr.scale = 0.8;
        tr.translate = {0.1, 0.2, -0.1};
        const auto w0 = b.warp(field::NodeKind::transform, tr, bl);
        field::WarpParams tw;
        tw.axis = field::Axis::x;
        tw.rate = 0.9;
        const auto w1 = b.warp(field::NodeKind::twist, tw, w0);
        field::WarpParams tp;
        tp.axis = field::Axis::y;
        tp.rate = -0.25;
        const auto w2 = b.warp(field::NodeKind::taper, tp, w1);
        field::WarpParams bd;
        bd.axis = field::Axis::x;
        bd.rate = 0.35;
        const auto w3 = b.warp(field::NodeKind::bend, bd, w2);
        field::WarpParams tr2;
        tr2.rotate_deg = {-10, 40, 5};
        tr2.scale = 1.2;
        b.warp(field::NodeKind::transform, tr2, w3);
        models.emplace_back("warp chain", b.model());
    }
    {
        TreeBuilder b;
        const auto r = b.rect({0, 0, 0}, {1.0, 0.1, 0}, {0.0, 0.6, 0.2}, 0.7);
        const auto p0 = b.point({0.6, 0.2, 0.3}, 0.8);
        const auto p1 = b.line({-0.8, -0.3, -0.4}, {-0.2, 0.4, -0.5}, 0.6);
        b.op(field::NodeKind::difference, {r, p0, p1});
        models.emplace_back("difference of two", b.model());
    }
    {
        TreeBuilder b;
        const auto c = b.circle({0, 0, 0}, {0, 0, 1}, 1.0, 0.7);
        const auto d = b.disc({0.3, 0.2, 0.1}, {1, 0, 0.3}, 0.6, 0.6);
        const auto l = b.line({-0.5, -0.5, 0}, {0.5, 0.6, 0.4}, 0.5);
        const auto u = b.op(field::NodeKind::union_, {c, d, l});
        const auto p = b.point({0.2, 0.1, 0}, 2.2);
        b.op(field::NodeKind::intersection, {u, p});
        models.emplace_back("intersection of a union", b.model());
    }
    const std::filesystem::path dir = std::filesystem::path(SMARTICLES_SOURCE_DIR) / "models";
    for (const char* file : {"pear.json", "warps.json", "csg.json", "torus.json"})
        models.emplace_back(file, field::load_model_file((dir / file).string()).model);
    return models;
}

// Random points near the surface: uniform in the support, moved onto the
// surface by Newton steps, then off it along the normal.
std::vector<glm::dvec3> near_surface(const field::Field& f, field::Evaluator& ev, int n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const field::Box box = f.support();
    std::vector<glm::dvec3> out;
    for (int tries = 0; static_cast<int>(out.size()) < n && tries < 1000 * n; ++tries) {
        glm::dvec3 p = box.lo + glm::dvec3{u(rng), u(rng), u(rng)} * box.extent();
        bool on = false;
        for (int k = 0; k < 30 && !on; ++k) {
            const field::Sample s = ev.sample(p);
            const double g2 = glm::dot(s.gradient, s.gradient);
            if (!(g2 > 1e-12)) break;
            p -= (s.value - f.iso()) * s.gradient / g2;
            on = std::abs(s.value - f.iso()) < 1e-9;
        }
        if (!on || !box.contains(p)) continue;
        // Off the surface by up to a tenth of iso/|∇f|: f stays within about
        // ±10 % of iso.
        const field::Sample s = ev.sample(p);
        const double off = (2.0 * u(rng) - 1.0) * 0.1 * f.iso() / glm::length(s.gradient);
        out.push_back(p + off * glm::normalize(s.gradient));
    }
    return out;
}

}  // namespace

TEST_CASE("Evaluator::curvature Hessian matches central differences") {
    for (auto& [name, model] : hessian_models()) {
        SECTION(name) {
            const field::Field f(model);
            field::Evaluator ev(f, field::Restriction::full);
            const double h = f.hessian_step();
            double worst = 0.0;
            int tested = 0, edges = 0;
            for (const unsigned seed : {1u, 2u, 3u}) {
                for (const glm::dvec3& p : near_surface(f, ev, 150, seed)) {
                    const field::Curvature c = ev.curvature(p);
                    if (!(glm::length(c.gradient) > 1e-9)) continue;
                    // Skip points within a step of a tie or of a skeleton
                    // edge, where central differences straddle two branches
                    // of the Hessian. There the closed form's second
                    // difference over ±h is as large as its first difference
                    // (the jump); where the Hessian is smooth it is h/L times
                    // smaller (L the feature size).
                    bool edge = false;
                    for (int j = 0; j < 3 && !edge; ++j) {
                        glm::dvec3 a = p, b = p;
                        a[j] += h;
                        b[j] -= h;
                        const glm::dmat3 ha = ev.curvature(a).hessian, hb = ev.curvature(b).hessian;
                        edge = frobenius(ha - 2.0 * c.hessian + hb) >
                               0.05 * frobenius(ha - hb) + 1e-9 * frobenius(c.hessian);
                    }
                    if (edge) {
                        ++edges;
                        continue;
                    }
                    const field::Curvature r = ev.curvature_numerical(p);
                    const double err = frobenius(c.hessian - r.hessian) / frobenius(r.hessian);
                    CAPTURE(name, seed, p.x, p.y, p.z, c.value, err);
                    REQUIRE(err <= 1e-5);
                    REQUIRE(c.value == r.value);
                    REQUIRE(c.gradient == r.gradient);
                    worst = std::max(worst, err);
                    ++tested;
                }
            }
            CAPTURE(name, tested, edges, worst);
            CHECK(tested >= 300);
            CHECK(edges < tested / 10);
            CHECK(worst <= 1e-5);
        }
    }
}

TEST_CASE("Evaluator::curvature counts one evaluation a sample") {
    const auto models = test::node_type_models();
    const auto ricci = std::find_if(models.begin(), models.end(), [](const auto& m) { return m.first == "ricci"; });
    REQUIRE(ricci != models.end());
    const field::Field f(ricci->second);  // over a point and a line
    field::Evaluator ev(f);
    const glm::dvec3 p(0.1, 0.2, 0.05);
    const field::Sample s = ev.sample(p);
    std::uint64_t before = ev.evaluations();
    const field::Curvature c = ev.curvature(p);
    CHECK(ev.evaluations() - before == 1);
    // The Hessian's walk gives the same value and gradient as sample().
    CHECK(c.value == s.value);
    CHECK(c.gradient == s.gradient);
    before = ev.evaluations();
    const field::Curvature c2 = ev.curvature(p, s);
    CHECK(ev.evaluations() - before == 1);
    CHECK(c2.hessian == c.hessian);
    before = ev.evaluations();
    const field::Curvature r = ev.curvature_numerical(p);
    CHECK(ev.evaluations() - before == 7);
    before = ev.evaluations();
    ev.curvature_numerical(p, s);
    CHECK(ev.evaluations() - before == 6);
    CHECK(r.value == c.value);
    CHECK(f.evaluations() == ev.evaluations());
}

TEST_CASE("Evaluator::curvatures batch equals single points, restricted equals full") {
    for (auto& [name, model] : hessian_models()) {
        SECTION(name) {
            const field::Field f(model);
            field::Evaluator full(f, field::Restriction::full), region(f, field::Restriction::region),
                query(f, field::Restriction::point_query);
            const std::vector<glm::dvec3> pts = near_surface(f, full, 200, 7);
            REQUIRE(pts.size() == 200);
            std::vector<field::Curvature> batch(pts.size());
            const std::uint64_t before = region.evaluations();
            region.curvatures(pts, batch);
            CHECK(region.evaluations() - before == pts.size());
            for (std::size_t i = 0; i < pts.size(); ++i) {
                const field::Curvature one = region.curvature(pts[i]);
                CAPTURE(name, i);
                REQUIRE(one.hessian == batch[i].hessian);
                REQUIRE(one.mean == batch[i].mean);
                const field::Curvature a = full.curvature(pts[i]), b = query.curvature(pts[i]);
                const double scale = frobenius(a.hessian);
                REQUIRE(frobenius(a.hessian - batch[i].hessian) <= 1e-12 * scale);
                REQUIRE(frobenius(a.hessian - b.hessian) <= 1e-12 * scale);
            }
        }
    }
}

TEST_CASE("Evaluator::curvature is finite for a Ricci operand of tiny weight") {
    // (f_i/F)^(n−2) overflows for n < 2 when f_i/F is tiny, while ∇f_i ∇f_iᵀ
    // underflows: their product must not become inf · 0.
    TreeBuilder b;
    const auto big = b.point({0, 0, 0}, 1.5);
    const auto tiny = b.point({0.3, 0.1, 0}, 1.0, 1e-300);
    b.op(field::NodeKind::ricci, {big, tiny}, 0.8);
    const field::Field f(b.model());
    field::Evaluator ev(f);
    for (const glm::dvec3 p : {glm::dvec3(0.2, 0.1, 0.3), glm::dvec3(0.6, 0.0, 0.0), glm::dvec3(-0.1, 0.4, 0.2)}) {
        const field::Curvature c = ev.curvature(p);
        CAPTURE(p.x, p.y, p.z, c.value, c.mean);
        REQUIRE(c.value > 0.0);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) REQUIRE(std::isfinite(c.hessian[i][j]));
        REQUIRE(std::isfinite(c.mean));
        // The tiny operand changes nothing measurable: the sphere's own Hessian.
        TreeBuilder alone;
        alone.point({0, 0, 0}, 1.5);
        const field::Field fa(alone.model());
        field::Evaluator ea(fa);
        CHECK(frobenius(c.hessian - ea.curvature(p).hessian) <= 1e-12 * frobenius(c.hessian));
    }
}
