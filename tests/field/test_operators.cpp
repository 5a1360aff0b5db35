// Operators against their formulas (SPEC §2.2), children evaluated on
// their own.

#include "field/evaluator.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>
#include <map>
#include <random>
#include <set>

using namespace smarticles;
using test::TreeBuilder;

namespace {

struct Pair {
    field::Model a, b, combined;
};

Pair make(field::NodeKind op, double iso, double ricci_n = 2.0) {
    Pair p;
    TreeBuilder ta, tb, tc;
    ta.point({-0.5, 0, 0}, 2.0);
    tb.point({0.6, 0.2, 0}, 1.6, 1.4);  // weight 1.4: f_b can exceed 2·iso at iso 0.5
    const auto x = tc.point({-0.5, 0, 0}, 2.0);
    const auto y = tc.point({0.6, 0.2, 0}, 1.6, 1.4);
    tc.op(op, {x, y}, ricci_n);
    p.a = ta.model(iso);
    p.b = tb.model(iso);
    p.combined = tc.model(iso);
    return p;
}

template <class Formula>
void check_formula(field::NodeKind op, double iso, Formula formula, double ricci_n = 2.0) {
    const Pair p = make(op, iso, ricci_n);
    const field::Field fa(p.a), fb(p.b), fc(p.combined);
    field::Evaluator ea(fa), eb(fb), ec(fc);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int i = 0; i < 2000; ++i) {
        const glm::dvec3 x{u(rng), u(rng), u(rng)};
        const double va = ea.value(x), vb = eb.value(x);
        CAPTURE(i, va, vb);
        REQUIRE(ec.value(x) == Approx(formula(va, vb)).margin(1e-12));
    }
}

}  // namespace

TEST_CASE("Evaluator::value operators follow their formulas") {
    const double iso = GENERATE(0.5, 0.3);
    CAPTURE(iso);
    SECTION("blend is the sum") {
        check_formula(field::NodeKind::blend, iso, [](double a, double b) { return a + b; });
    }
    SECTION("union is the max") {
        check_formula(field::NodeKind::union_, iso, [](double a, double b) { return std::max(a, b); });
    }
    SECTION("intersection is the min") {
        check_formula(field::NodeKind::intersection, iso, [](double a, double b) { return std::min(a, b); });
    }
    SECTION("difference is min(f0, 2 iso - f1)") {
        check_formula(field::NodeKind::difference, iso,
                      [iso](double a, double b) { return std::min(a, 2.0 * iso - b); });
    }
    SECTION("ricci is (a^n + b^n)^(1/n)") {
        check_formula(
            field::NodeKind::ricci, iso,
            [](double a, double b) { return std::pow(std::pow(a, 3.0) + std::pow(b, 3.0), 1.0 / 3.0); }, 3.0);
    }
}

TEST_CASE("Evaluator::value difference uses the min form, not the seed's printed max") {
    // A point inside A and inside B: the set difference A \ B is outside
    // (below iso); eq 2.7's max would put it inside.
    const Pair p = make(field::NodeKind::difference, 0.5);
    const field::Field fc(p.combined);
    field::Evaluator ec(fc);
    const glm::dvec3 x(0.2, 0.1, 0.0);
    const field::Field fa(p.a), fb(p.b);
    field::Evaluator ea(fa), eb(fb);
    REQUIRE(ea.value(x) > 0.5);
    REQUIRE(eb.value(x) > 0.5);
    CHECK(ec.value(x) < 0.5);
    CHECK(ec.value(x) == Approx(std::min(ea.value(x), 1.0 - eb.value(x))));
    // Inside A, outside B's support: still inside.
    const glm::dvec3 y(-1.1, 0.0, 0.0);
    REQUIRE(eb.value(y) < 0.5);
    CHECK(ec.value(y) > 0.5);
}

TEST_CASE("Evaluator::value warps move the surface as their forward maps say") {
    SECTION("transform: a unit point primitive translated and scaled") {
        TreeBuilder b;
        const auto pt = b.point({0, 0, 0}, 1.0);
        field::WarpParams w;
        w.translate = {1, 2, 3};
        w.rotate_deg = {10, 20, 30};
        w.scale = 2.0;
        b.warp(field::NodeKind::transform, w, pt);
        const field::Field f(b.model());
        field::Evaluator ev(f);
        const double r = 2.0 * std::sqrt(1.0 - std::cbrt(0.5));  // scaled sphere radius
        CHECK(ev.value({1, 2, 3}) == Approx(1.0));
        for (const glm::dvec3 d : {glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::normalize(glm::dvec3(1, -1, 2))})
            CHECK(ev.value(glm::dvec3(1, 2, 3) + r * d) == Approx(0.5).margin(1e-12));
    }
    SECTION("bend: a straight line skeleton becomes an arc of radius 1/rate") {
        TreeBuilder b;
        const auto l = b.line({-1.5, 0, 0}, {1.5, 0, 0}, 1.0);
        field::WarpParams w;
        w.axis = field::Axis::x;
        w.rate = 0.5;
        b.warp(field::NodeKind::bend, w, l);
        const field::Field f(b.model());
        field::Evaluator ev(f);
        for (double t = -1.4; t <= 1.4; t += 0.2) {
            const double theta = 0.5 * t;
            const glm::dvec3 on_arc(std::sin(theta) / 0.5, (1.0 - std::cos(theta)) / 0.5, 0.0);
            CAPTURE(t);
            CHECK(ev.value(on_arc) == Approx(1.0).margin(1e-12));
        }
    }
    SECTION("twist: a line along y through x = 1 is rotated about z by rate * z") {
        TreeBuilder b;
        const auto l = b.line({1, -0.5, -2}, {1, -0.5, 2}, 0.5);
        field::WarpParams w;
        w.axis = field::Axis::z;
        w.rate = 0.7;
        b.warp(field::NodeKind::twist, w, l);
        const field::Field f(b.model());
        field::Evaluator ev(f);
        for (double z = -1.8; z <= 1.8; z += 0.3) {
            const double a = 0.7 * z;
            const glm::dvec3 q(std::cos(a) * 1.0 + 0.5 * std::sin(a), std::sin(a) * 1.0 - 0.5 * std::cos(a), z);
            CAPTURE(z);
            CHECK(ev.value(q) == Approx(1.0).margin(1e-12));
        }
    }
    SECTION("taper: the cross-section radius scales by 1 + rate * t") {
        TreeBuilder b;
        const auto l = b.line({0, 0, -1}, {0, 0, 1}, 1.0);
        field::WarpParams w;
        w.axis = field::Axis::z;
        w.rate = 0.25;
        b.warp(field::NodeKind::taper, w, l);
        const field::Field f(b.model());
        field::Evaluator ev(f);
        const double r = std::sqrt(1.0 - std::cbrt(0.5));
        for (double z = -0.8; z <= 0.8; z += 0.4) {
            const double s = 1.0 + 0.25 * z;
            CAPTURE(z);
            CHECK(ev.value({s * r, 0, z}) == Approx(0.5).margin(1e-12));
            CHECK(ev.value({0, -s * r, z}) == Approx(0.5).margin(1e-12));
        }
    }
}

TEST_CASE("Sample::part names the operand each union, intersection and difference selects") {
    // Two balls of support radius 1 blended with a third, that blend in a
    // union with a fourth ball and cut by a fifth: the surface has a part
    // per selection. Points on each part's own surface, away from the
    // creases, must all carry one part and different parts differ.
    TreeBuilder t;
    const auto b0 = t.point({-0.3, 0, 0}, 1.0), b1 = t.point({0.3, 0, 0}, 1.0), b2 = t.point({0, 0.5, 0}, 1.0);
    const auto blend = t.op(field::NodeKind::blend, {b0, b1});
    const auto uni = t.op(field::NodeKind::union_, {blend, b2});
    const auto bite = t.point({0, -0.3, 0.7}, 0.8);
    t.op(field::NodeKind::difference, {uni, bite});
    const field::Model m = t.model();
    const field::Field f(m);
    field::Evaluator full(f, field::Restriction::full), region(f, field::Restriction::region),
        query(f, field::Restriction::point_query);
    // The value of each part alone, to tell which one the field takes.
    TreeBuilder tb, tc, td;
    tb.op(field::NodeKind::blend, {tb.point({-0.3, 0, 0}, 1.0), tb.point({0.3, 0, 0}, 1.0)});
    tc.point({0, 0.5, 0}, 1.0);
    td.point({0, -0.3, 0.7}, 0.8);
    const field::Field fb(tb.model()), fc(tc.model()), fd(td.model());
    field::Evaluator eb(fb, field::Restriction::full), ec(fc, field::Restriction::full), ed(fd, field::Restriction::full);

    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.2, 1.2);
    std::map<int, std::set<std::uint64_t>> parts;  // selection → the parts seen there
    int margin_skipped = 0;
    for (int i = 0; i < 20000; ++i) {
        const glm::dvec3 p(u(rng), u(rng), u(rng));
        const double vb = eb.value(p), vc = ec.value(p), vd = 2.0 * f.iso() - ed.value(p);
        const double un = std::max(vb, vc);
        const double v = std::min(un, vd);
        if (v <= 0.0) continue;
        // Far enough from every tie that rounding cannot flip a selection.
        if (std::abs(vb - vc) < 1e-6 || std::abs(un - vd) < 1e-6) { ++margin_skipped; continue; }
        const int selection = un <= vd ? (vb >= vc ? 0 : 1) : 2;
        if (selection == 2 && vd == 2.0 * f.iso()) continue;  // deep inside, where the bite has no support
        const field::Sample s = full.sample(p);
        REQUIRE(std::abs(s.value - v) < 1e-12);
        CHECK(region.sample(p).part == s.part);  // the pruned tapes keep the node ids
        CHECK(query.sample(p).part == s.part);
        parts[selection].insert(s.part);
    }
    CAPTURE(margin_skipped);
    REQUIRE(parts.size() == 3);
    for (const auto& [selection, seen] : parts) {
        CAPTURE(selection);
        CHECK(seen.size() == 1);
    }
    CHECK(*parts[0].begin() != *parts[1].begin());
    CHECK(*parts[1].begin() != *parts[2].begin());
    CHECK(*parts[0].begin() != *parts[2].begin());

    // A blend alone makes no selection.
    for (int i = 0; i < 200; ++i) CHECK(eb.sample(glm::dvec3(u(rng), u(rng), u(rng))).part == 0);
}

TEST_CASE("a union of point primitives is its largest point, with that point's gradient, Hessian and part") {
    // The points directly under a union are evaluated as one block: the
    // largest of them (the first of tied ones), its gradient and Hessian
    // alone. Each point's own field, in a model of its own under the same
    // warp, is the reference, bit for bit; points of another kind under the
    // same union (a segment, a blend of two balls) are operands beside it.
    for (const unsigned seed : {1u, 2u, 3u}) {
        for (const bool warped : {false, true}) {
            for (const bool mixed : {false, true}) {
                CAPTURE(seed, warped, mixed);
                std::mt19937 rng(seed);
                std::uniform_real_distribution<double> centre(-1.0, 1.0), radius(0.5, 1.5), weight(-0.5, 1.5);
                field::WarpParams tr;
                tr.rotate_deg = {20, -35, 50};
                tr.scale = 0.7;
                tr.translate = {0.2, -0.1, 0.3};
                struct Ball {
                    glm::dvec3 c;
                    double r, w;
                };
                std::vector<Ball> balls;
                for (int i = 0; i < 30; ++i) balls.push_back({{centre(rng), centre(rng), centre(rng)}, radius(rng), weight(rng)});
                // Each operand as a model of its own, under the same warp.
                std::vector<field::Model> alone;
                auto own = [&](auto build) {
                    TreeBuilder t;
                    const auto n = build(t);
                    if (warped) t.warp(field::NodeKind::transform, tr, n);
                    alone.push_back(t.model());
                };
                TreeBuilder u;
                std::vector<std::uint32_t> kids;
                for (std::size_t i = 0; i < balls.size(); ++i) {
                    const Ball& b = balls[i];
                    if (mixed && i == 10) {  // operands of other kinds between the points
                        kids.push_back(u.line({-0.8, 0.1, 0}, {0.7, -0.2, 0.4}, 0.6));
                        kids.push_back(u.op(field::NodeKind::blend, {u.point({0.3, 0.3, 0.3}, 0.9), u.point({0.5, 0.2, 0.1}, 0.8)}));
                        own([](TreeBuilder& t) { return t.line({-0.8, 0.1, 0}, {0.7, -0.2, 0.4}, 0.6); });
                        own([](TreeBuilder& t) {
                            return t.op(field::NodeKind::blend, {t.point({0.3, 0.3, 0.3}, 0.9), t.point({0.5, 0.2, 0.1}, 0.8)});
                        });
                    }
                    kids.push_back(u.point(b.c, b.r, b.w));
                    own([&](TreeBuilder& t) { return t.point(b.c, b.r, b.w); });
                }
                const auto un = u.op(field::NodeKind::union_, kids);
                if (warped) u.warp(field::NodeKind::transform, tr, un);
                const field::Field f(u.model());
                // The 30 points are one block on the whole tree's tape.
                int blocks = 0;
                for (const field::Instruction& ins : f.tape().code)
                    if (ins.op == field::Opcode::point_union) {
                        ++blocks;
                        CHECK(ins.count == 30);
                    }
                CHECK(blocks == 1);
                std::vector<std::unique_ptr<field::Field>> fields;
                for (const field::Model& m : alone) fields.push_back(std::make_unique<field::Field>(m));
                field::Evaluator full(f, field::Restriction::full), region(f, field::Restriction::region),
                    query(f, field::Restriction::point_query);
                std::map<std::size_t, std::set<std::uint64_t>> parts;  // operand selected → parts seen
                std::uniform_real_distribution<double> at(-1.6, 1.6);
                int checked = 0;
                for (int i = 0; i < 3000; ++i) {
                    const glm::dvec3 p(at(rng), at(rng), at(rng));
                    std::size_t best = 0;
                    double v = -std::numeric_limits<double>::infinity(), second = v;
                    std::vector<field::Curvature> c(fields.size());
                    for (std::size_t k = 0; k < fields.size(); ++k) {
                        field::Evaluator e(*fields[k], field::Restriction::full);
                        c[k] = e.curvature(p);
                        if (c[k].value > v) {
                            second = v;
                            v = c[k].value;
                            best = k;
                        } else {
                            second = std::max(second, c[k].value);
                        }
                    }
                    if (v <= 0.0 || v - second < 1e-9) continue;  // nothing there, or a tie
                    CAPTURE(i, best, v);
                    ++checked;
                    const field::Curvature got = full.curvature(p);
                    CHECK(got.value == v);
                    CHECK(full.sample(p).value == v);
                    CHECK(full.sample(p).gradient == c[best].gradient);
                    CHECK(got.gradient == c[best].gradient);
                    CHECK(got.hessian == c[best].hessian);
                    const std::uint64_t part = full.sample(p).part;
                    CHECK(region.sample(p).part == part);
                    CHECK(query.sample(p).part == part);
                    CHECK(region.sample(p).value == v);
                    parts[best].insert(part);
                }
                CAPTURE(checked);
                CHECK(checked > 500);
                // One part per operand selected, a different one for each.
                std::set<std::uint64_t> all;
                for (const auto& [k, seen] : parts) {
                    CAPTURE(k);
                    CHECK(seen.size() == 1);
                    all.insert(*seen.begin());
                }
                CHECK(all.size() == parts.size());
                CHECK(parts.size() > 10);
            }
        }
    }
}
