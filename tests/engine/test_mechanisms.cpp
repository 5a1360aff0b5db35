// The manager's mechanisms one by one, each in a test that fails without
// it: line-end linking, the skip of covered candidates, priorities that
// follow the work, the commit's key order under concurrent writes, hidden
// line removal's fine march near occluders, where visibility changes
// along a line, per-run evaluation counts.

#include "agents/contour_tracer.hpp"
#include "blackboard/polygoniser.hpp"
#include "blackboard/priority.hpp"
#include "engine/batch.hpp"
#include "engine/commit.hpp"
#include "engine/crease_seeds.hpp"
#include "engine/line_linking.hpp"
#include "engine/manager.hpp"
#include "engine/task_list.hpp"
#include "engine/visibility.hpp"
#include "tests/util/random_models.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>

using namespace smarticles;
using blackboard::FeatureKind;
using blackboard::FeatureLine;
using blackboard::Stage;

namespace {

const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));

FeatureLine line(std::vector<glm::dvec3> points, FeatureKind kind = FeatureKind::silhouette) {
    return {kind, Stage::traced, false, std::move(points)};
}

field::Model two_spheres() {
    test::TreeBuilder b;
    // Iso radius 0.68 each, centres 1.005 apart: one crease circle.
    b.op(field::NodeKind::union_, {b.point({-0.5, 0, 0}, 1.5), b.point({0.5, 0.1, 0}, 1.5)});
    field::Model m = b.model();
    m.camera.eye = {0.3, 0.5, 4.0};
    m.camera.target = {0, 0, 0};
    return m;
}

}  // namespace

TEST_CASE("link_end_points joins lines whose ends meet and head for each other") {
    SECTION("two pieces of one line") {
        std::vector<FeatureLine> lines{line({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}), line({{4, 0, 0}, {3, 0, 0}, {2.01, 0, 0}})};
        engine::link_end_points(lines, 0.1);
        REQUIRE(lines.size() == 1);
        CHECK(lines[0].points.size() == 6);
        CHECK(!lines[0].closed);
        CHECK(std::abs(lines[0].points.front().x - lines[0].points.back().x) == Approx(4.0));
    }
    SECTION("three arcs of a circle close it") {
        std::vector<glm::dvec3> circle;
        for (int i = 0; i < 30; ++i) circle.push_back({std::cos(i * 2.0 * M_PI / 30), std::sin(i * 2.0 * M_PI / 30), 0.0});
        std::vector<FeatureLine> lines;
        for (int a = 0; a < 3; ++a) lines.push_back(line({circle.begin() + 10 * a, circle.begin() + 10 * a + 10}));
        std::reverse(lines[1].points.begin(), lines[1].points.end());  // traced the other way
        engine::link_end_points(lines, 0.25);  // the points are 0.209 apart
        REQUIRE(lines.size() == 1);
        CHECK(lines[0].closed);
        CHECK(lines[0].points.size() == 30);
    }
    SECTION("ends that turn away, ends too far apart and lines of other kinds stay apart") {
        std::vector<FeatureLine> lines{line({{0, 0, 0}, {1, 0, 0}}), line({{1.05, 0, 0}, {0.5, 1, 0}}),
                                       line({{5, 0, 0}, {6, 0, 0}}), line({{6.5, 0, 0}, {7, 0, 0}}),
                                       line({{10, 0, 0}, {11, 0, 0}}), line({{11.01, 0, 0}, {12, 0, 0}}, FeatureKind::crease)};
        engine::link_end_points(lines, 0.1);
        CHECK(lines.size() == 6);
    }
    SECTION("the gap a join may span is three steps of the coarser line, beyond one and a half heading straight") {
        auto run = [](double step, double gap, double turn_deg) {
            // Two lines of `step` along x, the second `gap` beyond the
            // first's end and turned by `turn_deg` about it.
            const double t = turn_deg * M_PI / 180.0;
            const glm::dvec3 dir(std::cos(t), std::sin(t), 0.0);
            const glm::dvec3 start = glm::dvec3(2.0 * step, 0.0, 0.0) + gap * dir;
            std::vector<FeatureLine> lines{line({{0, 0, 0}, {step, 0, 0}, {2.0 * step, 0, 0}}),
                                           line({start, start + step * dir, start + 2.0 * step * dir})};
            engine::link_end_points(lines, 1.0);  // the radius allows every gap here
            return lines.size();
        };
        CHECK(run(0.01, 0.025, 0.0) == 1);  // 2.5 steps, straight on
        CHECK(run(0.01, 0.025, 20.0) == 1); // ... or 20° off
        CHECK(run(0.01, 0.035, 0.0) == 2);  // 3.5 steps: the features are smaller than the gap
        CHECK(run(0.1, 0.25, 0.0) == 1);    // the same gap between coarser lines
        CHECK(run(0.01, 0.012, 30.0) == 1); // within 1.5 steps an end may head 60° off the gap
        CHECK(run(0.01, 0.025, 30.0) == 2); // beyond, within 25°
    }
    SECTION("ends that pass each other on opposite ways are joined only where one lies on the other line") {
        // Two stretches of one line that overlap: the second's end lies on
        // the first, its points behind the first's end are left out.
        std::vector<FeatureLine> overlap{line({{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}}),
                                         line({{0.4, 0, 0}, {0.3, 0, 0}, {0.18, 0.001, 0}, {0.15, 0.001, 0}})};
        engine::link_end_points(overlap, 0.3);
        REQUIRE(overlap.size() == 1);
        CHECK(overlap[0].points.size() == 5);
        for (std::size_t k = 1; k < overlap[0].points.size(); ++k)
            CHECK(overlap[0].points[k].x > overlap[0].points[k - 1].x);  // no turning back
        // Two balls' silhouettes ending on the crease between them, as on a
        // union of 150 balls (seed 7): the second ends 0.03 beside the
        // first's end, 0.075 from it in depth and a little behind it, and
        // runs back the other way. Joined, the line would lose that end
        // (behind the join) and hook back.
        const glm::dvec3 end(0.0), junction(0.0268, 0.0135, 0.0751);
        const glm::dvec3 u = glm::normalize(glm::dvec3(-0.0119, -0.00905, 0.0031));
        std::vector<FeatureLine> corner{line({{0, 0.2, 0}, {0, 0.1, 0}, end}),
                                        line({junction, junction + 0.08 * u, junction + 0.16 * u})};
        engine::link_end_points(corner, 0.3);
        REQUIRE(corner.size() == 2);
        CHECK(corner[0].points.back() == end);
        CHECK(corner[1].points.front() == junction);
    }
    SECTION("of the three lines ending on one junction point, only two that continue each other are joined") {
        // Three creases meeting at a triple junction end on the same point:
        // joined there, a line would turn by 120° and the join would leave
        // out the next line's points behind the turn.
        const glm::dvec3 j(0.0, 0.0, 0.0);
        auto arm = [&](double deg) {
            const double t = deg * M_PI / 180.0;
            const glm::dvec3 d(std::cos(t), std::sin(t), 0.0);
            return line({j, 0.1 * d, 0.2 * d, 0.3 * d}, FeatureKind::crease);
        };
        std::vector<FeatureLine> y{arm(0.0), arm(120.0), arm(240.0)};
        engine::link_end_points(y, 0.1);
        CHECK(y.size() == 3);
        std::size_t points = 0;
        for (const FeatureLine& l : y) points += l.points.size();
        CHECK(points == 12);
        // Two arms straight through the point are one line.
        std::vector<FeatureLine> t{arm(0.0), arm(180.0), arm(90.0)};
        engine::link_end_points(t, 0.1);
        CHECK(t.size() == 2);
    }
}

TEST_CASE("overlapping_pairs finds every pair of boxes that meet, in order, as a test of every pair does") {
    // Random boxes, some thin, some empty, some touching exactly (a common
    // box of no volume is not empty), for three seeds; and the sweep must
    // not stop at a box that ends before a later one starts.
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(0.0, 10.0), w(0.0, 1.5);
        std::vector<field::Box> boxes;
        for (int i = 0; i < 400; ++i) {
            const glm::dvec3 lo(u(rng), u(rng), u(rng));
            glm::dvec3 hi = lo + glm::dvec3(w(rng), w(rng), w(rng));
            if (i % 37 == 0) hi.y = lo.y - 0.1;  // empty
            boxes.push_back({lo, hi});
        }
        boxes.push_back({boxes[5].hi, boxes[5].hi + 1.0});  // touches box 5 at a corner
        boxes.push_back({{0.0, 0.0, 0.0}, {10.0, 0.1, 0.1}});  // long in x, starts first
        std::vector<std::pair<std::uint32_t, std::uint32_t>> every;
        for (std::uint32_t i = 0; i < boxes.size(); ++i)
            for (std::uint32_t j = i + 1; j < boxes.size(); ++j)
                if (!field::Box{glm::max(boxes[i].lo, boxes[j].lo), glm::min(boxes[i].hi, boxes[j].hi)}.empty())
                    every.push_back({i, j});
        const auto swept = engine::overlapping_pairs(boxes);
        CAPTURE(every.size(), swept.size());
        CHECK(every.size() > 150);
        CHECK(swept == every);
    }
}

TEST_CASE("drop_stubs drops open lines of fewer than three points") {
    std::vector<FeatureLine> lines{line({{0, 0, 0}, {1, 0, 0}}), line({{0, 1, 0}, {1, 1, 0}, {2, 1, 0}}),
                                   line({{5, 0, 0}}, FeatureKind::crease), line({{0, 2, 0}, {1, 2, 0}})};
    lines[3].closed = true;  // a closed line is kept, however short
    engine::drop_stubs(lines);
    REQUIRE(lines.size() == 2);
    CHECK(lines[0].points.size() == 3);
    CHECK(lines[1].closed);
}

TEST_CASE("choose_batch skips candidates a committed line covers and keeps one task per neighbourhood") {
    const agents::BehaviourRegistry& reg = agents::builtin_behaviours();
    const agents::BehaviourInfo& sil = reg.at("silhouette");
    engine::TaskList list(1.0);
    list.add(sil, {0, 0, 0});      // on a traced line
    list.add(sil, {0.1, 0, 0});    // crowded by the next one's task? no: covered too
    list.add(sil, {5, 0, 0});      // free
    list.add(sil, {5.5, 0, 0});    // free, but within the exclusion radius of the one before
    list.add(sil, {20, 0, 0});     // free
    blackboard::Blackboard board(field::Box{{-1, -1, -1}, {30, 1, 1}}, {64, 10});
    list.refresh(board);
    agents::TracedIndex traced(1.0);
    traced.add(FeatureKind::silhouette, std::vector<glm::dvec3>{{-1, 0, 0}, {0, 0, 0}, {1, 0, 0}});
    engine::BatchRules rules{128, 1, 2.0, 0.25, [](FeatureKind) { return 0.5; }, {}, {}};
    const std::vector<engine::Task> batch = engine::choose_batch(list, traced, rules, 100);
    std::vector<double> xs;
    for (const engine::Task& t : batch) xs.push_back(t.seed.x);
    CHECK(xs == std::vector<double>{5.0, 20.0});
    CHECK(list[0].done);
    CHECK(list[1].done);
    CHECK(!list[3].done);  // crowded out of this batch, left for the next
}

TEST_CASE("TracedIndex::near_line measures to a line's segments, near to its points") {
    // A crease traced with points 0.2 apart along x, and another one 0.06
    // beside it along the same direction: a team on the first between two
    // of its points is 0.1 from the nearest but on the line; the second is
    // not the first.
    agents::TracedIndex traced(1.0);
    std::vector<glm::dvec3> line;
    for (int i = 0; i <= 10; ++i) line.push_back({0.2 * i, 0.0, 0.0});
    traced.add(FeatureKind::crease, line);
    const glm::dvec3 along(1, 0, 0);
    const glm::dvec3 between(0.5, 0.001, 0.0);
    CHECK(traced.near_line(FeatureKind::crease, between, 0.03, along));
    CHECK_FALSE(traced.near(FeatureKind::crease, between, 0.03, along));
    CHECK_FALSE(traced.near_line(FeatureKind::crease, {0.5, 0.06, 0.0}, 0.03, along));
    CHECK_FALSE(traced.near_line(FeatureKind::crease, between, 0.03, {0, 1, 0}));  // crossing it
    CHECK_FALSE(traced.near_line(FeatureKind::silhouette, between, 0.03, along));  // another kind
    CHECK_FALSE(traced.near_line(FeatureKind::crease, {2.1, 0.0, 0.0}, 0.03, along));  // past its end
    CHECK(traced.near_line(FeatureKind::crease, {2.02, 0.0, 0.0}, 0.03, along));
}

TEST_CASE("TracedIndex tells silhouettes of two parts running side by side apart") {
    // Part 7's silhouette along x; part 9's runs beside it 0.06 away. A
    // query on part 9 sees part 7's line only within other_radius; points
    // added without parts count for every query.
    agents::TracedIndex traced(1.0);
    std::vector<glm::dvec3> line;
    for (int i = 0; i <= 10; ++i) line.push_back({0.2 * i, 0.0, 0.0});
    const std::vector<agents::LineParts> parts(line.size(), {7, 7});
    traced.add(FeatureKind::silhouette, line, parts);
    const glm::dvec3 along(1, 0, 0), beside(0.5, 0.06, 0.0);
    CHECK(traced.near_line(FeatureKind::silhouette, beside, 0.1, along));
    CHECK(traced.near_line(FeatureKind::silhouette, beside, 0.1, along, agents::OnPart{7, 0.03}));
    CHECK_FALSE(traced.near_line(FeatureKind::silhouette, beside, 0.1, along, agents::OnPart{9, 0.03}));
    CHECK(traced.near_line(FeatureKind::silhouette, {0.5, 0.02, 0.0}, 0.1, along, agents::OnPart{9, 0.03}));
    CHECK_FALSE(traced.near(FeatureKind::silhouette, {0.4, 0.06, 0.0}, 0.1, {}, agents::OnPart{9, 0.03}));
    CHECK(traced.near(FeatureKind::silhouette, {0.4, 0.06, 0.0}, 0.1, {}, agents::OnPart{7, 0.03}));
    traced.add(FeatureKind::silhouette, std::vector<glm::dvec3>{{5, 0, 0}, {5.2, 0, 0}});
    CHECK(traced.near_line(FeatureKind::silhouette, {5.1, 0.06, 0.0}, 0.1, along, agents::OnPart{9, 0.03}));
    // A crease lies on the two parts that meet there: a query on either
    // sees it, one on a third part (another pair's crease beside it) not.
    traced.add(FeatureKind::crease, line, std::vector<agents::LineParts>(line.size(), {3, 4}));
    CHECK(traced.near_line(FeatureKind::crease, beside, 0.1, along, agents::OnPart{3, 0.03}));
    CHECK(traced.near_line(FeatureKind::crease, beside, 0.1, along, agents::OnPart{4, 0.03}));
    CHECK_FALSE(traced.near_line(FeatureKind::crease, beside, 0.1, along, agents::OnPart{5, 0.03}));
}

TEST_CASE("TracedIndex::near with past_end does not count a line's points for a point beyond its open end") {
    // An open line along x from 0 to 2 (points 0.2 apart), added with an
    // end reach of 0.5: with past_end 0.05, a point within 0.25 of its
    // points is near unless it lies more than 0.05 beyond either end
    // (x < −0.05 or x > 2.05); without past_end, or on a line added
    // without an end reach (a closed one), every point within 0.25 is.
    // Random points around the line, 3 seeds.
    std::vector<glm::dvec3> line;
    for (int i = 0; i <= 10; ++i) line.push_back({0.2 * i, 0.0, 0.0});
    agents::TracedIndex open(1.0), closed(1.0);
    open.add(FeatureKind::silhouette, line, {}, 0.5);
    closed.add(FeatureKind::silhouette, line);
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> ux(-0.5, 2.5), uy(-0.25, 0.25);
        std::size_t failures = 0, beyond = 0;
        for (int k = 0; k < 20000; ++k) {
            const glm::dvec3 q(ux(rng), uy(rng), uy(rng));
            double d = 1e9;
            for (const glm::dvec3& p : line) d = std::min(d, glm::length(q - p));
            const bool within = d <= 0.25, past = q.x < -0.05 || q.x > 2.05;
            beyond += within && past;
            failures += open.near(FeatureKind::silhouette, q, 0.25, {}, std::nullopt, 0.05) != (within && !past);
            failures += open.near(FeatureKind::silhouette, q, 0.25) != within;
            failures += closed.near(FeatureKind::silhouette, q, 0.25, {}, std::nullopt, 0.05) != within;
            failures += open.near(FeatureKind::crease, q, 0.25, {}, std::nullopt, 0.05);
        }
        CHECK(beyond > 1000);
        CHECK(failures == 0);
    }
}

TEST_CASE("line stamps hold every place within reach of a line of the kind, and not the other kinds' or far places") {
    // A box stamped for silhouettes at epoch 5, with cells of 0.25 and a
    // reach of 0.5: every point within the reach of the box reads 5 for
    // silhouettes; creases read nothing; a point more than reach + a cell
    // beyond the box along an axis reads nothing either (with cells as
    // wide as the reach, the coarser grid, points up to 1.0 beyond would).
    const field::Box bounds{glm::dvec3(0.0), glm::dvec3(10.0)};
    const field::Box box{{4.0, 4.0, 4.0}, {5.0, 4.5, 6.0}};
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(0.0, 10.0);
        engine::LineStamps stamps(bounds, 0.25, 0.5);
        stamps.stamp(FeatureKind::silhouette, box, 5);
        std::size_t within = 0, far = 0;
        for (int i = 0; i < 20000; ++i) {
            const glm::dvec3 p{u(rng), u(rng), u(rng)};
            const glm::dvec3 out = glm::max(glm::max(box.lo - p, p - box.hi), glm::dvec3(0.0));
            CHECK(stamps.at(FeatureKind::crease, p) == 0);
            if (glm::length(out) <= 0.5) {
                ++within;
                CHECK(stamps.at(FeatureKind::silhouette, p) == 5);
            } else if (std::max({out.x, out.y, out.z}) > 0.5 + 0.25) {
                ++far;
                CHECK(stamps.at(FeatureKind::silhouette, p) == 0);
            }
        }
        CHECK(within > 100);
        CHECK(far > 10000);
    }
    // Off: every place always changed.
    engine::LineStamps off(bounds, 0.001, 0.5, 1000);
    CHECK(off.at(FeatureKind::silhouette, glm::dvec3(1.0)) == ~std::uint64_t{0});
}

TEST_CASE("choose_batch with line stamps checks again only near new lines of each kind, and chooses as without them") {
    // Two lists of the same random candidates, silhouettes and creases;
    // over a dozen iterations, random short lines of both kinds are
    // committed (and stamped) between choices, each a batch of at most 8
    // tasks. With the stamps a candidate found not covered is checked
    // again only where a line of its kind came near since: the batches and
    // the candidates done are the same, with fewer checks.
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(0.0, 10.0);
        const agents::BehaviourInfo& sil = agents::builtin_behaviours().at("silhouette");
        const agents::BehaviourInfo& crease = agents::builtin_behaviours().at("crease");
        engine::TaskList plain(1.0), stamped(1.0);
        for (int i = 0; i < 400; ++i) {
            const glm::dvec3 p{u(rng), u(rng), u(rng)};
            plain.add(i % 2 ? crease : sil, p);
            stamped.add(i % 2 ? crease : sil, p);
        }
        blackboard::Blackboard board(field::Box{{0, 0, 0}, {10, 10, 10}}, {64, 10});
        const field::Box bounds{glm::dvec3(0.0), glm::dvec3(10.0)};
        engine::LineStamps stamps(bounds, 0.5, 1.0);
        agents::TracedIndex traced(1.0);
        // Counted from choose_batch's parallel checks.
        std::atomic<std::size_t> checks_plain{0}, checks_stamped{0};
        auto rules = [&](std::atomic<std::size_t>& checks, const engine::LineStamps* with, std::uint64_t epoch) {
            return engine::BatchRules{8, 1, 1.5, 0.5,
                                      [&checks](FeatureKind) {
                                          ++checks;
                                          return 0.6;
                                      },
                                      {}, {}, with, epoch};
        };
        for (std::uint64_t it = 1; it <= 12; ++it) {
            CAPTURE(it);
            plain.refresh(board);
            stamped.refresh(board);
            const std::vector<engine::Task> a = engine::choose_batch(plain, traced, rules(checks_plain, nullptr, 0), 100);
            const std::vector<engine::Task> b = engine::choose_batch(stamped, traced, rules(checks_stamped, &stamps, it), 100);
            REQUIRE(a.size() == b.size());
            for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i].seed == b[i].seed);
            for (std::size_t i = 0; i < plain.size(); ++i) CHECK(plain[i].done == stamped[i].done);
            // This iteration's lines: one beside each task's seed, of its
            // kind, and a few anywhere, of either.
            std::vector<std::pair<glm::dvec3, FeatureKind>> starts;
            for (const engine::Task& t : a) starts.push_back({t.seed, t.behaviour->kind});
            for (int k = 0; k < 4; ++k)
                starts.push_back({{u(rng), u(rng), u(rng)}, k % 2 ? FeatureKind::crease : FeatureKind::silhouette});
            for (const auto& [p0, kind] : starts) {
                std::vector<glm::dvec3> line;
                field::Box box;
                const glm::dvec3 d = glm::normalize(glm::dvec3(u(rng) - 5.0, u(rng) - 5.0, u(rng) - 5.0));
                for (int k = 0; k < 10; ++k) {
                    line.push_back(p0 + 0.2 * k * d);
                    box.extend(line.back());
                }
                traced.add(kind, line);
                stamps.stamp(kind, box, it);
            }
        }
        CAPTURE(checks_plain.load(), checks_stamped.load());
        CHECK(checks_stamped.load() < checks_plain.load());
    }
}

TEST_CASE("choose_batch counts a line of another part as covering a candidate only close by") {
    // Two balls' silhouettes side by side: the traced one of part 1 along
    // y = 0, candidates at y = 0.3 of part 2 (not covered) and of part 1
    // (covered), and one of part 2 at y = 0.01 (on the line: covered).
    // Creases: the traced one of parts 3 and 4 along y = 0, z = 0.5; a
    // candidate of parts 3 and 5 beside it (another pair's crease: not
    // covered), one of parts 4 and 3 (covered).
    const agents::BehaviourRegistry& reg = agents::builtin_behaviours();
    const agents::BehaviourInfo& sil = reg.at("silhouette");
    const agents::BehaviourInfo& crease = reg.at("crease");
    engine::TaskList list(1.0);
    list.add(sil, {0.0, 0.3, 0});
    list.add(sil, {5.0, 0.3, 0});
    list.add(sil, {10.0, 0.01, 0});
    list.add(crease, {0.0, 0.3, 0.5});
    list.add(crease, {5.0, 0.3, 0.5});
    blackboard::Blackboard board(field::Box{{-1, -1, -1}, {30, 1, 1}}, {64, 10});
    list.refresh(board);
    agents::TracedIndex traced(1.0);
    std::vector<glm::dvec3> line, crease_line;
    for (int i = -2; i <= 22; ++i) {
        line.push_back({0.5 * i, 0.0, 0.0});
        crease_line.push_back({0.5 * i, 0.0, 0.5});
    }
    traced.add(FeatureKind::silhouette, line, std::vector<agents::LineParts>(line.size(), {1, 1}));
    traced.add(FeatureKind::crease, crease_line, std::vector<agents::LineParts>(line.size(), {3, 4}));
    std::size_t asked = 0;
    engine::BatchRules rules{128, 1, 2.0, 0.25, [](FeatureKind) { return 0.5; },
                             [](FeatureKind) { return std::optional<double>(0.05); },
                             [&](FeatureKind k, const glm::dvec3& p) {
                                 ++asked;
                                 if (k == FeatureKind::crease)
                                     return p.x == 5.0 ? agents::LineParts{4, 3} : agents::LineParts{3, 5};
                                 return p.x == 5.0 ? agents::LineParts{1, 1} : agents::LineParts{2, 2};
                             }};
    const std::vector<engine::Task> batch = engine::choose_batch(list, traced, rules, 100);
    REQUIRE(batch.size() == 2);
    CHECK(batch[0].seed == glm::dvec3(0.0, 0.3, 0.0));
    CHECK(batch[1].seed == glm::dvec3(0.0, 0.3, 0.5));
    CHECK(asked == 5);
    CHECK(list[1].done);
    CHECK(list[2].done);
    CHECK(list[4].done);
}

TEST_CASE("a task that failed marks the candidates around its seed done, a point identified on its line or a smaller feature's candidate only close by") {
    // A failed seed at the origin: rough candidates within the radius are
    // done; a point identified on its line (covered within 0.1) 0.3 away is
    // not, one 0.05 away is; one of another behaviour is not.
    const agents::BehaviourRegistry& reg = agents::builtin_behaviours();
    const agents::BehaviourInfo& sil = reg.at("silhouette");
    const agents::BehaviourInfo& crease = reg.at("crease");
    engine::TaskList list(1.0);
    list.add(sil, {0.3, 0, 0});
    list.add(sil, {0.3, 0.1, 0}, 0.0, agents::LineParts{1, 1}, 0.1);
    list.add(sil, {0.05, 0, 0}, 0.0, agents::LineParts{1, 1}, 0.1);
    list.add(crease, {0.1, 0, 0});
    list.mark_around(&sil, {0, 0, 0}, 0.5);
    CHECK(list[0].done);
    CHECK_FALSE(list[1].done);
    CHECK(list[2].done);
    CHECK_FALSE(list[3].done);

    // Candidates of a small feature (scale 0.02: a wheel's rim beside the
    // hub) are their own where a task at the run's step, or at a larger
    // feature's, failed: done only within their own step (0.04); where a
    // task of their size or smaller failed, within the radius.
    engine::TaskList small(1.0);
    small.add(sil, {0.3, 0, 0}, 0.02);
    small.add(sil, {0.03, 0, 0}, 0.02);
    small.add(sil, {0, 0.3, 0}, 0.02);
    small.add(sil, {0, 0, 0.3}, 0.02);
    small.mark_around(&sil, {0, 0, 0}, 0.5);
    CHECK_FALSE(small[0].done);
    CHECK(small[1].done);
    small.mark_around(&sil, {0, 0, 0}, 0.5, 0.05);
    CHECK_FALSE(small[2].done);
    small.mark_around(&sil, {0, 0, 0}, 0.5, 0.02);
    CHECK(small[2].done);
    CHECK(small[3].done);
}

TEST_CASE("new_parts keeps a silhouette of another part beside one traced before") {
    // A line traced before, of part 1, along y = 0; a new line 0.05 beside
    // it: cut away as traced twice when its points are of part 1, kept
    // whole when they are of part 2, and cut again where it comes within
    // the other part's radius.
    agents::TracedIndex traced(1.0);
    std::vector<glm::dvec3> line;
    for (int i = 0; i <= 10; ++i) line.push_back({0.1 * i, 0.0, 0.0});
    traced.add(FeatureKind::silhouette, line, std::vector<agents::LineParts>(line.size(), {1, 1}));
    auto beside = [](std::uint64_t part, double y) {
        agents::TraceOutcome o;
        for (int i = 0; i <= 10; ++i) o.points.push_back({{0.1 * i, y, 0.0}, 0.0, {0, 1, 0}, part});
        return o;
    };
    CHECK(engine::new_parts(beside(1, 0.05), FeatureKind::silhouette, traced, 0.1, 0.02).empty());
    const std::vector<engine::NewPart> kept = engine::new_parts(beside(2, 0.05), FeatureKind::silhouette, traced, 0.1, 0.02);
    REQUIRE(kept.size() == 1);
    CHECK(kept[0].line.points.size() == 11);
    CHECK(kept[0].surface_parts == std::vector<agents::LineParts>(11, {2, 2}));
    CHECK(engine::new_parts(beside(2, 0.01), FeatureKind::silhouette, traced, 0.1, 0.02).empty());
    CHECK(engine::new_parts(beside(2, 0.05), FeatureKind::silhouette, traced, 0.1).empty());  // parts not told apart
}

TEST_CASE("new_parts against two indices in turn is new_parts against their union") {
    // The commit asks the lines committed before a batch in parallel and
    // the batch's own lines after, in task order: a point runs along a
    // line of either. Random lines (several seeds) against random lines
    // split between two indices give the same parts as against one index
    // of all of them.
    for (const unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        agents::TracedIndex both(0.5), first(0.5), second(0.5);
        auto wiggle = [&](glm::dvec3 p, glm::dvec3 d, int n, double jitter) {
            std::vector<glm::dvec3> pts;
            for (int i = 0; i < n; ++i) pts.push_back(p + 0.05 * i * d + jitter * glm::dvec3(u(rng), u(rng), 0.0));
            return pts;
        };
        for (int l = 0; l < 8; ++l) {
            const glm::dvec3 d = glm::normalize(glm::dvec3(u(rng), u(rng), 0.0));
            const std::vector<glm::dvec3> pts = wiggle({u(rng), u(rng), 0.0}, d, 20, 0.005);
            const std::vector<agents::LineParts> parts(pts.size(), {static_cast<std::uint64_t>(l % 3), static_cast<std::uint64_t>(l % 3)});
            both.add(FeatureKind::silhouette, pts, parts);
            (l % 2 ? first : second).add(FeatureKind::silhouette, pts, parts);
        }
        std::size_t cut = 0;
        for (int k = 0; k < 20; ++k) {
            agents::TraceOutcome o;
            const glm::dvec3 d = glm::normalize(glm::dvec3(u(rng), u(rng), 0.0));
            for (const glm::dvec3& p : wiggle({u(rng), u(rng), 0.0}, d, 30, 0.02))
                o.points.push_back({p, 0.0, {0, 0, 1}, static_cast<std::uint64_t>(k % 3)});
            for (const std::optional<double> other : {std::optional<double>{}, std::optional<double>{0.01}}) {
                const std::vector<engine::NewPart> whole = engine::new_parts(o, FeatureKind::silhouette, both, 0.06, other);
                std::vector<char> along;
                engine::mark_running_along(o, FeatureKind::silhouette, first, 0.06, other, along);
                engine::mark_running_along(o, FeatureKind::silhouette, second, 0.06, other, along);
                const std::vector<engine::NewPart> halves = engine::new_parts(o, FeatureKind::silhouette, along);
                REQUIRE(whole.size() == halves.size());
                for (std::size_t i = 0; i < whole.size(); ++i) {
                    CHECK(whole[i].line.points == halves[i].line.points);
                    CHECK(whole[i].surface_parts == halves[i].surface_parts);
                }
                cut += whole.size() != 1 || whole[0].line.points.size() != o.points.size();
            }
        }
        CHECK(cut > 0);  // some lines do run along the others
    }
}

TEST_CASE("priorities follow the work: a voxel worked on falls back in the task list (§3.5.4)") {
    // Two neighbouring voxels, the first with more workload (ψᶜ 1 against 0.75).
    blackboard::Blackboard board(field::Box{{0, 0, 0}, {10, 10, 10}}, {64, 10});
    const blackboard::VoxelKey a{2, 2, 2}, b{3, 2, 2};
    for (const auto& voxel : {std::pair{a, 4}, std::pair{b, 3}})
        board.update(voxel.first, [&](blackboard::Voxel& v) {
            v.corners_inside = voxel.second;
            v.priority.theta = 0.5;
        });
    const std::vector<blackboard::VoxelKey> keys = board.keys();
    blackboard::update_priorities(board, keys, 3);
    const agents::BehaviourInfo& sil = agents::builtin_behaviours().at("silhouette");
    engine::TaskList list(1.0);
    list.add(sil, board.voxel_origin(a) + 0.5);
    list.add(sil, board.voxel_origin(b) + 0.5);
    list.refresh(board);
    REQUIRE(list.order() == std::vector<std::size_t>{0, 1});
    CHECK(list[0].priority > list[1].priority);

    // A smarticle's path samples the first voxel; the commit folds its
    // inbox in and the priorities are updated: the second comes first.
    blackboard::PathSegment seg;
    seg.smarticle = 7;
    seg.steps.assign(5, blackboard::SamplePoint{board.voxel_origin(a) + 0.5, 0.5, {0, 0, -1}, 0.0, 0.0});
    board.update(a, [&](blackboard::Voxel& v) { v.inbox.segments.push_back({agents::inbox_order(0, 0), seg}); });
    const engine::Committed committed = engine::commit_inboxes(board, {a});
    CHECK(committed.voxels == std::vector<blackboard::VoxelKey>{a});
    blackboard::update_priorities(board, board.keys(), 3);
    list.refresh(board);
    CHECK(list.order() == std::vector<std::size_t>{1, 0});
    CHECK(list[0].priority == 0.0);  // Φ = ψ′ − ψ′σ with σ = 1
    CHECK(list[0].first_priority > list[1].priority);
}

TEST_CASE("the task list's refresh keeps the list sorted as a full sort would, over many refreshes") {
    // Candidates of two behaviours in 64 voxels; between refreshes some
    // voxels' Φ change (some to the value of another, so ties are broken by
    // age), candidates are added and some are done. After each refresh the
    // order is the strict total order (rank, then Φ descending, then age)
    // of the open candidates: the unchanged ones merged with the moved.
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        blackboard::Blackboard board(field::Box{{0, 0, 0}, {4, 4, 4}}, {4, 8});
        std::vector<blackboard::VoxelKey> voxels;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                for (int k = 0; k < 4; ++k) voxels.push_back({i, j, k});
        auto set_phi = [&](const blackboard::VoxelKey& key, double phi) {
            board.update(key, [&](blackboard::Voxel& v) { v.priority.phi = phi; });
        };
        for (const auto& key : voxels) set_phi(key, std::floor(8.0 * u(rng)) / 8.0);
        const agents::BehaviourRegistry& reg = agents::builtin_behaviours();
        const agents::BehaviourInfo* kinds[2] = {&reg.at("silhouette"), &reg.at("crease")};
        engine::TaskList list(1.0);
        auto add = [&](int n) {
            for (int i = 0; i < n; ++i)
                list.add(*kinds[rng() % 2], {4.0 * u(rng), 4.0 * u(rng), 4.0 * u(rng)});
        };
        add(300);
        for (int round = 0; round < 12; ++round) {
            CAPTURE(round);
            list.refresh(board);
            std::vector<std::size_t> expect;
            for (std::size_t i = 0; i < list.size(); ++i)
                if (!list[i].done) expect.push_back(i);
            std::sort(expect.begin(), expect.end(), [&](std::size_t a, std::size_t b) {
                const engine::Candidate &x = list[a], &y = list[b];
                if (x.behaviour->rank != y.behaviour->rank) return x.behaviour->rank < y.behaviour->rank;
                if (x.priority != y.priority) return x.priority > y.priority;
                return a < b;
            });
            REQUIRE(list.order() == expect);
            for (const std::size_t i : expect) {
                const blackboard::VoxelKey key = board.key_of(list[i].point);
                board.read(key, [&](const blackboard::Voxel& v) { CHECK(list[i].priority == v.priority.phi); });
            }
            // Work in a few voxels: their Φ change.
            for (int c = 0; c < 6; ++c) set_phi(voxels[rng() % voxels.size()], std::floor(8.0 * u(rng)) / 8.0);
            for (int d = 0; d < 15; ++d) list.mark_done(rng() % list.size());
            add(20);
        }
    }
}

TEST_CASE("the commit puts concurrent inbox writes in key order: the same blackboard for any interleaving") {
    // 64 writers (tasks) write segments and feature points into 20 shared
    // voxels at once, in a shuffled order, on 1 or 4 threads.
    auto run = [](unsigned shuffle, int threads) {
        blackboard::Blackboard board(field::Box{{0, 0, 0}, {1, 1, 1}}, {8, 10});
        std::vector<int> order(64);
        for (int i = 0; i < 64; ++i) order[i] = i;
        std::shuffle(order.begin(), order.end(), std::mt19937(shuffle));
        std::vector<std::vector<blackboard::VoxelKey>> touched(64);
        tbb::task_arena arena(threads);
        arena.execute([&] {
            tbb::parallel_for(0, 64, [&](int q) {
                const int task = order[q];
                std::mt19937 rng(static_cast<unsigned>(task));
                std::uniform_real_distribution<double> u(0.0, 1.0);
                for (std::uint64_t s = 0; s < 30; ++s) {
                    const blackboard::VoxelKey k{static_cast<std::int32_t>(rng() % 5), static_cast<std::int32_t>(rng() % 4), 0};
                    blackboard::PathSegment seg;
                    seg.smarticle = static_cast<std::uint64_t>(task);
                    for (int st = 0; st < 3; ++st)
                        seg.steps.push_back({{u(rng), u(rng), u(rng)}, u(rng), {u(rng), u(rng), 1.0}, u(rng) - 0.5, 0.0});
                    const std::uint64_t key = agents::inbox_order(static_cast<std::uint64_t>(task), 0) | s;
                    board.update(k, [&](blackboard::Voxel& v) {
                        v.inbox.segments.push_back({key, seg});
                        v.inbox.points.push_back({key, {{u(rng), 0.0, 0.0}, FeatureKind::crease}});
                    });
                    touched[static_cast<std::size_t>(task)].push_back(k);
                }
            });
        });
        std::vector<blackboard::VoxelKey> all;
        for (const auto& t : touched) all.insert(all.end(), t.begin(), t.end());
        std::ostringstream out;
        out.precision(17);
        const engine::Committed c = engine::commit_inboxes(board, all);
        for (const auto& fp : c.points) out << fp.position.x << ' ';
        for (const blackboard::VoxelKey& k : board.keys())
            board.read(k, [&](const blackboard::Voxel& v) {
                out << '\n' << v.path_stats.value.count << ' ' << v.path_stats.value.mean << ' ' << v.path_stats.value.m2 << ' '
                    << v.path_stats.mean_curvature.mean
                    << ' ' << v.tallies.samples << ' ' << v.gradient_directions.size() << ':';
                for (const auto& seg : v.segments) out << seg.smarticle << ',' << seg.steps.front().value << ' ';
                CHECK(v.inbox.empty());
            });
        return out.str();
    };
    const std::string first = run(1, 1);
    REQUIRE(first.size() > 1000);
    for (unsigned shuffle : {2u, 3u, 4u}) CHECK(run(shuffle, 4) == first);
}

TEST_CASE("hidden line removal finds an occluder a grazing ray crosses between two steps") {
    // A point on top of a sphere, seen from above; a small sphere beside the
    // ray cuts a chord of 0.154 out of it, shorter than the march step 0.2,
    // centred between two steps.
    const double step = 0.2, rho = 0.3;
    const double top = kIsoRadius * 2.0;
    const double tc = 1e-3 * step + 5.5 * step;  // the march samples at tc ± step / 2
    auto scene = [&](double h) {
        test::TreeBuilder b;
        b.op(field::NodeKind::union_, {b.point({0, 0, 0}, 2.0), b.point({h, 0, top + tc}, rho / kIsoRadius)});
        field::Model m = b.model();
        m.camera.eye = {0, 0, 10};
        m.camera.target = {0, 0, 0};
        return m;
    };
    for (const auto& [h, seen] : {std::pair{0.29, false}, std::pair{0.35, true}}) {
        const field::Model m = scene(h);
        const field::Field f(m);
        field::Evaluator ev(f, field::Restriction::full);
        const engine::Visibility vis(f, m.camera, step);
        const glm::dvec3 p(0, 0, top);
        REQUIRE(std::abs(ev.value(p) - f.iso()) < 1e-9);
        bool brute = true;
        for (double t = 1e-3; t < 9.0; t += 1e-3) brute = brute && ev.value(p + glm::dvec3(0, 0, t)) <= f.iso();
        CAPTURE(h);
        REQUIRE(brute == seen);
        CHECK(vis.visible(ev, p) == seen);
    }
}

TEST_CASE("each run counts its own evaluations, also beside another run on the same Field") {
    const field::Model m = two_spheres();
    const field::Field f(m);
    const std::uint64_t before = f.evaluations();
    const std::uint64_t alone = engine::run(m, f).stats.field_evals;
    REQUIRE(alone > 10000);
    CHECK(alone == f.evaluations() - before);  // alone, the run's count is all the Field counted
    std::uint64_t a = 0, b = 0;
    std::thread ta([&] { a = engine::run(m, f).stats.field_evals; });
    std::thread tb([&] { b = engine::run(m, f).stats.field_evals; });
    ta.join();
    tb.join();
    CHECK(a == alone);
    CHECK(b == alone);
}

TEST_CASE("a run's smarticles decide every action of §4.2, and the order of work follows the priorities") {
    // Forty spheres: enough features that many tasks start beside work
    // done in earlier iterations (each task traces its stretch at once).
    const field::Model m = test::sphere_cluster(40, 5);
    const field::Field f(m);
    engine::EngineOptions opt;
    opt.batch = 4;  // many iterations: the later tasks are chosen after work was done
    const engine::RunResult r = engine::run(m, f, opt);
    using agents::Action;
    for (const Action a : {Action::move, Action::stop, Action::report, Action::communicate, Action::identify_feature}) {
        CAPTURE(agents::to_string(a));
        CHECK(r.stats.actions[static_cast<std::size_t>(a)] > 0);
    }
    // Tasks chosen after the first iteration see priorities that the work
    // done before them changed; within a rank the list hands out the
    // highest Φ first.
    REQUIRE(r.stats.iterations >= 2);
    std::size_t changed = 0;
    for (const engine::TaskRecord& t : r.tasks) changed += t.priority != t.first_priority;
    CAPTURE(r.tasks.size(), changed);
    CHECK(changed > 0);
}

TEST_CASE("exploration finds creases the rough polygonisation missed") {
    // A sphere with twelve bumps of a third of a voxel: the rough mesh sees
    // few of their crease circles; explorers sent to the under-sampled
    // voxels cross more of them and identify crease points for teams to
    // trace. Four layouts of the bumps.
    long total_with = 0, total_without = 0;
    for (const double phase : {0.0, 0.37, 0.71, 0.9}) {
        const double Rb = 3.0 * kIsoRadius, rb = 0.1;
        test::TreeBuilder b;
        std::vector<std::uint32_t> kids{b.point({0, 0, 0}, 3.0)};
        std::vector<glm::dvec3> bumps;
        for (int i = 0; i < 12; ++i) {
            const double th = 0.3 + 0.9 * std::fmod(i * 0.618 + phase, 1.0), ph = i * 2.39996 + phase;
            bumps.push_back(Rb * glm::dvec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
            kids.push_back(b.point(bumps.back(), rb / kIsoRadius));
        }
        b.op(field::NodeKind::union_, kids);
        field::Model m = b.model();
        m.camera.eye = {0.2, 0.3, 8.0};
        m.camera.target = {0, 0, 0};
        const field::Field f(m);
        auto bumps_traced = [&](bool explore) {
            engine::EngineOptions opt;
            opt.explore = explore;
            // Exploration alone: no seeds from the bumps' skeletons or from
            // the union's crease search (which finds all 48 circles), and no
            // budget that would cut the explorers short.
            opt.primitive_seeds = false;
            opt.crease_seeds = false;
            opt.explore_budget = 1e9;
            const engine::RunResult r = engine::run(m, f, opt);
            std::vector<char> found(bumps.size(), 0);
            for (const auto& l : r.lines) {
                if (l.line.stage != Stage::traced || l.line.kind != FeatureKind::crease) continue;
                for (const glm::dvec3& p : l.line.points)
                    for (std::size_t i = 0; i < bumps.size(); ++i)
                        if (std::abs(glm::length(p) - Rb) < 1e-4 && std::abs(glm::length(p - bumps[i]) - rb) < 1e-4) found[i] = 1;
            }
            return std::count(found.begin(), found.end(), 1);
        };
        const auto with = bumps_traced(true), without = bumps_traced(false);
        CAPTURE(phase, with, without);
        CHECK(with >= without);
        total_with += with;
        total_without += without;
    }
    CAPTURE(total_with, total_without);
    CHECK(total_with >= total_without + 4);  // measured: 33 of 48 against 28
}

TEST_CASE("exploration ends after two batches of explorers in a row notice nothing to trace") {
    // Unions of balls whose outlines the rough polygonisation all finds: with
    // a budget that never runs out, explorers would go to every voxel no path
    // sampled, batch after batch. The batches that noticed something to
    // trace are followed by more; two in a row that noticed nothing end it.
    for (const unsigned seed : {3u, 17u, 29u}) {
        field::Model m = test::sphere_cluster(12, seed, 1.5, 1.0);
        const field::Field f(m);
        m.camera = field::default_camera(f.bounds());
        engine::EngineOptions opt;
        opt.explore_budget = 1e9;
        opt.batch = 32;
        const engine::RunResult r = engine::run(m, f, opt);
        // Explorer batches in order, and whether a task of another behaviour
        // (a line a batch's explorers noticed) ran between one and the next.
        std::vector<std::size_t> batches;
        std::vector<char> traced_after;
        for (const engine::TaskRecord& t : r.tasks) {
            if (t.behaviour == "explore") {
                if (batches.empty() || batches.back() != t.iteration) {
                    batches.push_back(t.iteration);
                    traced_after.push_back(0);
                }
            } else if (!batches.empty()) {
                traced_after.back() = 1;
            }
        }
        CAPTURE(seed, batches.size());
        REQUIRE(batches.size() >= 2);
        // The last two noticed nothing (no task followed them) ...
        CHECK(!traced_after[batches.size() - 1]);
        CHECK(!traced_after[batches.size() - 2]);
        // ... and no two before them in a row did.
        for (std::size_t q = 0; q + 2 < batches.size(); ++q) CHECK((traced_after[q] || traced_after[q + 1]));
        // So the end came before the voxels to explore did: each batch
        // but the last two noticed something.
        const auto noticing = static_cast<std::size_t>(std::count(traced_after.begin(), traced_after.end(), 1));
        CHECK(batches.size() <= noticing + 2);
        // Without the rule, only the voxels left (or the budget) end it:
        // more barren batches follow.
        opt.explore_barren_batches = 0;
        const engine::RunResult all = engine::run(m, f, opt);
        std::size_t explorers = 0, explorers_all = 0;
        for (const engine::TaskRecord& t : r.tasks) explorers += t.behaviour == "explore";
        for (const engine::TaskRecord& t : all.tasks) explorers_all += t.behaviour == "explore";
        CAPTURE(explorers, explorers_all);
        CHECK(explorers_all > explorers + 2 * opt.batch);
    }
}

TEST_CASE("a run links the traced pieces that continue each other") {
    // Two open lines of one kind whose ends lie within 1e-3 of the diagonal
    // and head away from each other along one curve (within 25° of straight
    // on) are one line cut in two; after linking hardly any are left. Ends
    // that meet at a wider angle are different lines meeting at a junction
    // (three creases end on each triple point of a union) and stay apart.
    // Measured over these three clusters: 1 such pair, with or without
    // linking, since tasks stitch their stretches of a line themselves; the
    // joins themselves are tested on link_end_points above.
    std::size_t continuing = 0;
    for (const unsigned seed : {1u, 2u, 3u}) {
        const field::Model m = test::sphere_cluster(40, seed);
        const field::Field f(m);
        const engine::RunResult r = engine::run(m, f);
        struct End {
            glm::dvec3 p, out;
            FeatureKind kind;
        };
        std::vector<End> ends;
        for (const auto& l : r.lines) {
            const auto& P = l.line.points;
            if (l.line.stage != Stage::traced || l.line.closed || P.size() < 2) continue;
            ends.push_back({P.front(), glm::normalize(P[0] - P[1]), l.line.kind});
            ends.push_back({P.back(), glm::normalize(P[P.size() - 1] - P[P.size() - 2]), l.line.kind});
        }
        const double eps = 1e-3 * f.bounds().diagonal();
        for (std::size_t i = 0; i < ends.size(); ++i)
            for (std::size_t j = i + 1; j < ends.size(); ++j)
                continuing += (i ^ 1) != j && ends[i].kind == ends[j].kind && glm::length(ends[i].p - ends[j].p) < eps &&
                              glm::dot(ends[i].out, ends[j].out) < -std::cos(25.0 * M_PI / 180.0);
    }
    CHECK(continuing <= 2);
}

TEST_CASE("the visibility march takes each fine sample once, and skips what the field's slope rules out") {
    // A ray that grazes a ball from a point on its silhouette stays within a
    // step of the surface for several steps: each of those samples marches
    // the step either side of it an eighth as long, and where two of them
    // are neighbours the fine samples between them are taken once. The
    // ball's gradient bound rules out a crossing near a sample whose value
    // is far enough below iso: coarse samples several steps at a time
    // further out, fine ones close to the samples taken. Under a twist of
    // rate 0 (the same ball, but no bound) every sample is taken.
    const double step = 0.05, r = kIsoRadius * 2.0;
    auto grazing_evals = [&](bool bounded) {
        test::TreeBuilder b;
        const auto ball = b.point({0, 0, 0}, 2.0);
        if (!bounded) {
            field::WarpParams w;
            w.axis = field::Axis::z;
            w.rate = 0.0;
            b.warp(field::NodeKind::twist, w, ball);
        }
        field::Model m = b.model();
        m.camera.eye = {0, 0, 10};
        m.camera.target = {0, 0, 0};
        const field::Field f(m);
        const engine::Visibility vis(f, m.camera, step);
        std::uint64_t evals = 0;
        for (const double a : {0.3, 1.4, 2.9}) {
            field::Evaluator ev(f, field::Restriction::full);
            // On the silhouette circle seen from the eye: n·(p − eye) = 0.
            const double z = r * r / 10.0, rho = std::sqrt(r * r - z * z);
            const glm::dvec3 p(rho * std::cos(a), rho * std::sin(a), z);
            CHECK(vis.visible(ev, p));
            evals += ev.evaluations();
        }
        return evals;
    };
    const std::uint64_t bounded = grazing_evals(true), unbounded = grazing_evals(false);
    CAPTURE(bounded, unbounded);
    // Measured 111; 192 without the fine skips, 183 without the coarse ones,
    // 222 when each sample marched its own steps.
    CHECK(bounded <= 150);
    // Measured 264; 390 when each sample marched its own steps.
    CHECK(unbounded <= 290);
}

TEST_CASE("the visibility march samples a ray only inside the primitives' supports") {
    // Two balls 12 apart along x; the ray from the first ball's side toward
    // an eye far along x runs 12 units inside the model's support box. Where
    // the second ball lies on the ray the point is hidden, where it lies
    // beside the ray it is seen: the answers of a brute-force march. Seen,
    // only the ray's stretch inside the first ball's support is sampled.
    const double step = 0.05, r = kIsoRadius * 2.0;
    for (const auto& [y, seen] : {std::pair{0.0, false}, std::pair{5.0, true}}) {
        test::TreeBuilder b;
        b.op(field::NodeKind::union_, {b.point({0, 0, 0}, 2.0), b.point({12, y, 0}, 2.0)});
        field::Model m = b.model();
        m.camera.eye = {100, 0, 0};
        m.camera.target = {0, 0, 0};
        const field::Field f(m);
        const engine::Visibility vis(f, m.camera, step);
        field::Evaluator ev(f, field::Restriction::full);
        const glm::dvec3 p(r, 0, 0);
        REQUIRE(std::abs(ev.value(p) - f.iso()) < 1e-9);
        bool brute = true;
        for (double t = 1e-3; t < 16.0; t += 1e-3) brute = brute && ev.value(p + glm::dvec3(t, 0, 0)) <= f.iso();
        REQUIRE(brute == seen);
        const std::uint64_t before = ev.evaluations();
        CAPTURE(y);
        CHECK(vis.visible(ev, p) == seen);
        const std::uint64_t evals = ev.evaluations() - before;
        CAPTURE(evals);
        // In the first ball's support: (2 − r) / step coarse samples and the
        // first step's fine ones. Without the supports: (14 − r) / step.
        if (seen) CHECK(evals <= static_cast<std::uint64_t>((2.0 - r) / step) + 10);
    }
}

namespace {

// The points of a run's lines, and the step its visibility test marches.
struct DrawnPoints {
    std::vector<glm::dvec3> points;
    double step = 0.0;
};
DrawnPoints drawn_points(const field::Field& f, const engine::RunResult& r) {
    DrawnPoints out;
    for (const auto& l : r.lines) out.points.insert(out.points.end(), l.line.points.begin(), l.line.points.end());
    out.step = 0.2 * blackboard::Blackboard(f.bounds(), {64, engine::EngineOptions{}.resolution}).voxel_size();
    return out;
}

}  // namespace

TEST_CASE("on a union of 150 balls the visibility march's slope bound is the steepest ball's, not the sum") {
    // Inside a dense union a ray is in the supports of many balls at once.
    // The field is their maximum, as steep as the steepest of them: with
    // that bound (Field::slope_bound) a sample far below iso skips several
    // steps where the sum of the balls' bounds would skip hardly any. The
    // answers are the same (only samples the bound shows below iso are
    // left out); the cost per point drawn is what changes. The march alone
    // (no rough mesh to look at first): measured 12.1 and 12.9 evaluations
    // per point, 21.9 and 23.6 with the sum.
    for (const unsigned seed : {1150u, 7u}) {
        CAPTURE(seed);
        const field::Model m = test::dense_cluster(150, seed);
        const field::Field f(m);
        const DrawnPoints d = drawn_points(f, engine::run(m, f));
        const engine::Visibility vis(f, m.camera, d.step);
        field::Evaluator ev(f, field::Restriction::full);
        for (const glm::dvec3& p : d.points) vis.visible(ev, p);
        const double per_point = static_cast<double>(ev.evaluations()) / static_cast<double>(d.points.size());
        CAPTURE(d.points.size(), per_point);
        REQUIRE(d.points.size() > 5000);
        CHECK(per_point <= 16.0);
    }
}

TEST_CASE("the rough mesh's ray casts show where a point's occluder is: one sample proves it hidden") {
    // Most points drawn on a dense union are hidden by balls in front. A ray
    // cast against the rough mesh says where it passes inside: one sample of
    // the field there, above iso, proves the point hidden, where the march
    // would take one sample after another to reach it. The mesh decides
    // nothing: the answers are those of the march alone, point for point,
    // and the cost is what changes. Measured 0.48 and 0.50 of the march's
    // evaluations.
    for (const unsigned seed : {1150u, 7u}) {
        CAPTURE(seed);
        const field::Model m = test::dense_cluster(150, seed);
        const field::Field f(m);
        const DrawnPoints d = drawn_points(f, engine::run(m, f));
        blackboard::Blackboard board(f.bounds(), {64, engine::EngineOptions{}.resolution});
        blackboard::polygonise(f, board);
        const auto mesh = engine::mesh_occluders(board);
        REQUIRE(mesh->size() > 5000);
        const engine::Visibility march(f, m.camera, d.step), looking(f, m.camera, d.step, mesh.get());
        field::Evaluator ev_march(f, field::Restriction::full), ev_looking(f, field::Restriction::full);
        std::size_t same = 0, hidden = 0;
        for (const glm::dvec3& p : d.points) {
            const bool a = march.visible(ev_march, p), b = looking.visible(ev_looking, p);
            same += a == b;
            hidden += !a;
        }
        const double ratio = static_cast<double>(ev_looking.evaluations()) / static_cast<double>(ev_march.evaluations());
        CAPTURE(d.points.size(), hidden, ev_march.evaluations(), ev_looking.evaluations(), ratio);
        CHECK(same == d.points.size());
        CHECK(hidden > d.points.size() / 2);
        CHECK(ratio <= 0.65);
    }
}

TEST_CASE("refine_visibility_changes finds where a silhouette goes behind another from the outline in front") {
    // Ball a in front of ball b; both silhouettes as exact points, 48 to a
    // circle (a segment of b's is then a seventh of its radius), their
    // visibility marched. Where b's goes behind a, the outline of a crosses
    // b's segment's image: the point found from that crossing is within a
    // sixteenth of the segment of the closed-form junction (where b's
    // point's ray to the eye grazes a), for fewer evaluations than
    // bisection needs; without a's line, bisection finds it as closely.
    // Three placements of a.
    for (const glm::dvec3 ca : {glm::dvec3(0.55, 0.3, 1.2), glm::dvec3(-0.6, 0.1, 1.0), glm::dvec3(0.2, -0.65, 1.4)}) {
        CAPTURE(ca);
        const glm::dvec3 cb(0.0);
        const double r = kIsoRadius;
        test::TreeBuilder tb;
        tb.op(field::NodeKind::union_, {tb.point(ca, 1.0), tb.point(cb, 1.0)});
        field::Model m = tb.model();
        m.camera.eye = {0.1, 0.2, 6.0};
        m.camera.target = 0.5 * (ca + cb);
        const field::Field f(m);
        auto silhouette = [&](const glm::dvec3& c, int n) {
            const glm::dvec3 e = m.camera.eye - c;
            const double d = glm::length(e);
            const glm::dvec3 axis = e / d, centre = c + (r * r / (d * d)) * e;
            const double rho = r * std::sqrt(1.0 - r * r / (d * d));
            glm::dvec3 t1 = glm::normalize(glm::cross(axis, glm::dvec3(1.0, 0.0, 0.0))), t2 = glm::cross(axis, t1);
            std::vector<glm::dvec3> out;
            for (int i = 0; i < n; ++i) {
                const double t = 2.0 * std::numbers::pi * (i + 0.37) / n;
                out.push_back(centre + rho * (std::cos(t) * t1 + std::sin(t) * t2));
            }
            return out;
        };
        // The junctions on b's silhouette, fine samples and bisection.
        const std::vector<glm::dvec3> fine = silhouette(cb, 1 << 14);
        auto grazes = [&](const glm::dvec3& p) {
            const glm::dvec3 u = glm::normalize(m.camera.eye - p), q = ca - p;
            const double along = std::clamp(glm::dot(q, u), 0.0, glm::length(m.camera.eye - p));
            return glm::length(q - along * u) < r;
        };
        std::vector<glm::dvec3> junctions;
        for (std::size_t i = 0; i < fine.size(); ++i)
            if (grazes(fine[i]) != grazes(fine[(i + 1) % fine.size()])) junctions.push_back(fine[i]);
        REQUIRE(junctions.size() == 2);

        const engine::Visibility visibility(f, m.camera, 0.02);
        agents::TraceSettings ts;
        ts.step = 0.05;
        ts.precision = 1e-7;
        const agents::ContourTracer tracer(agents::ZeroSet::silhouette, m.camera, ts);
        const engine::FeatureSnap snap = [&](field::Evaluator& ev, FeatureKind, const glm::dvec3& x, const glm::dvec3& along,
                                     double reach) -> std::optional<glm::dvec3> {
            if (const auto q = tracer.snap(ev, x, along, nullptr, reach)) return q->position;
            return std::nullopt;
        };
        struct Run {
            std::size_t evaluations = 0;
            engine::RefineStats how;
            double worst = 0.0;  // the inserted points' distance to the junctions, over their segments
            std::vector<glm::dvec3> points;  // b's line after it
        };
        auto refine = [&](bool with_outline, const field::Camera& camera) {
            FeatureLine la{FeatureKind::silhouette, Stage::traced, true, silhouette(ca, 48)};
            FeatureLine lb{FeatureKind::silhouette, Stage::traced, true, silhouette(cb, 48)};
            field::Evaluator ev(f, field::Restriction::full);
            std::vector<bool> va, vb;
            for (const glm::dvec3& p : la.points) va.push_back(visibility.visible(ev, p));
            for (const glm::dvec3& p : lb.points) vb.push_back(visibility.visible(ev, p));
            const std::vector<glm::dvec3> before = lb.points;
            std::vector<FeatureLine*> lines{&lb};
            std::vector<std::vector<bool>*> flags{&vb};
            if (with_outline) {
                lines.push_back(&la);
                flags.push_back(&va);
            }
            Run run;
            const std::uint64_t e0 = ev.evaluations();
            const std::size_t added = engine::refine_visibility_changes(
                visibility, camera, lines, flags, [&]() -> field::Evaluator& { return ev; }, snap, 5, nullptr, &run.how);
            run.points = lb.points;
            run.evaluations = ev.evaluations() - e0;
            CHECK(added == 2);
            CHECK(lb.points.size() == before.size() + 2);
            const double segment = glm::length(before[1] - before[0]);
            for (const glm::dvec3& p : lb.points) {
                if (std::find(before.begin(), before.end(), p) != before.end()) continue;
                CHECK(std::abs(glm::length(p - cb) - r) < 1e-6);
                double best = 1e300;
                for (const glm::dvec3& j : junctions) best = std::min(best, glm::length(p - j));
                run.worst = std::max(run.worst, best / segment);
            }
            return run;
        };
        const Run outlined = refine(true, m.camera), bisected = refine(false, m.camera);
        CAPTURE(outlined.evaluations, bisected.evaluations, outlined.worst, bisected.worst);
        CHECK(outlined.how.from_outlines == 2);
        CHECK(outlined.how.by_bisection == 0);
        CHECK(bisected.how.by_bisection == 2);
        CHECK(outlined.worst <= 1.0 / 16.0);
        CHECK(bisected.worst <= 1.0 / 16.0);
        CHECK(outlined.evaluations < bisected.evaluations);
        // The outlines' cells are a grid over the image (and half of it
        // again round it); a segment with cells beyond is listed apart. An
        // image one pixel wide (the same projection: its scale is the
        // height's) puts a's outline beyond the grid: the same points.
        field::Camera narrow = m.camera;
        narrow.width = 1;
        const Run beyond = refine(true, narrow);
        CHECK(beyond.how.from_outlines == 2);
        CHECK(beyond.points == outlined.points);
        CHECK(beyond.evaluations == outlined.evaluations);
    }
}

TEST_CASE("a TracedIndex over the model's bounds answers every query as a hashed one does, beyond the bounds too") {
    // Polylines of every kind with random parts, some running beyond the
    // bounds; an index that holds the cells over the bounds in an array, one
    // that hashes every cell, and one whose array would be too large.
    const field::Box bounds{{-3.0, -3.0, -3.0}, {3.0, 3.0, 3.0}};
    const double cell = 0.4;
    for (const unsigned seed : {1u, 2u, 3u, 4u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(-5.0, 5.0), r01(0.0, 1.0);
        agents::TracedIndex arrayed(cell, bounds), hashed(cell), too_large(cell, bounds, 1000);
        std::vector<glm::dvec3> all;
        CHECK(arrayed.dense());
        CHECK_FALSE(hashed.dense());
        CHECK_FALSE(too_large.dense());
        for (int l = 0; l < 60; ++l) {
            const auto kind = static_cast<FeatureKind>(l % 3);
            glm::dvec3 p{u(rng), u(rng), u(rng)};
            const glm::dvec3 dir = agents::unit_or_zero(glm::dvec3{u(rng), u(rng), u(rng)});
            std::vector<glm::dvec3> pts;
            std::vector<blackboard::LineParts> parts;
            for (int i = 0; i < 12; ++i, p += 0.15 * dir) {
                pts.push_back(p);
                parts.push_back({static_cast<std::uint64_t>(l % 5), static_cast<std::uint64_t>(l % 7)});
            }
            all.insert(all.end(), pts.begin(), pts.end());
            for (agents::TracedIndex* ix : {&arrayed, &hashed, &too_large})
                l % 4 == 0 ? ix->add(kind, pts) : ix->add(kind, pts, parts);
        }
        int near = 0, far = 0;
        for (int q = 0; q < 3000; ++q) {
            const auto kind = static_cast<FeatureKind>(q % 3);
            const double radius = cell * r01(rng);
            // Half the queries by a line's point, half anywhere.
            const glm::dvec3 p = q % 2 ? all[static_cast<std::size_t>(r01(rng) * (all.size() - 1))] +
                                             0.1 * glm::dvec3{u(rng), u(rng), u(rng)}
                                       : glm::dvec3{1.2 * u(rng), 1.2 * u(rng), 1.2 * u(rng)};
            const glm::dvec3 dir = q % 2 ? glm::dvec3(0.0) : glm::dvec3{u(rng), u(rng), u(rng)};
            std::optional<agents::OnPart> on;
            if (q % 3 == 1) on = agents::OnPart{static_cast<std::uint64_t>(q % 5), 0.3 * radius};
            const bool a = arrayed.near(kind, p, radius, dir, on);
            CHECK(a == hashed.near(kind, p, radius, dir, on));
            CHECK(a == too_large.near(kind, p, radius, dir, on));
            const bool b = arrayed.near_line(kind, p, radius, dir, on);
            CHECK(b == hashed.near_line(kind, p, radius, dir, on));
            (b ? near : far) += 1;
        }
        CHECK(near > 40);  // the queries meet lines and miss them
        CHECK(far > 100);
    }
}

TEST_CASE("a TaskList over the model's bounds marks and refines the candidates a hashed one does") {
    // The same adds, refinements and failed seeds on two lists: one whose
    // cells over the bounds are an array (points beyond them in its border
    // cells), one that hashes every cell.
    const agents::BehaviourRegistry& reg = agents::builtin_behaviours();
    const agents::BehaviourInfo* kinds[] = {&reg.at("silhouette"), &reg.at("crease")};
    const field::Box bounds{{-2.0, -2.0, -2.0}, {2.0, 2.0, 2.0}};
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(-3.0, 3.0), r01(0.0, 1.0);
        engine::TaskList arrayed(0.5, bounds), hashed(0.5);
        auto point = [&] { return glm::dvec3{u(rng), u(rng), u(rng)}; };
        for (int i = 0; i < 40; ++i) {
            const glm::dvec3 p = point();
            const double radius = 0.5 * r01(rng), scale = 0.05 + 0.1 * r01(rng);
            arrayed.refine_around(kinds[i % 2], p, radius, scale);
            hashed.refine_around(kinds[i % 2], p, radius, scale);
        }
        for (int i = 0; i < 1500; ++i) {
            const glm::dvec3 p = point();
            arrayed.add(*kinds[i % 2], p);
            hashed.add(*kinds[i % 2], p);
        }
        for (int i = 0; i < 150; ++i) {
            const glm::dvec3 p = point();
            const double radius = 0.5 * r01(rng), scale = i % 3 ? 0.0 : 0.1 * r01(rng);
            arrayed.mark_around(kinds[i % 2], p, radius, scale);
            hashed.mark_around(kinds[i % 2], p, radius, scale);
        }
        REQUIRE(arrayed.size() == hashed.size());
        std::size_t refined = 0;
        for (std::size_t i = 0; i < arrayed.size(); ++i) {
            CHECK(arrayed[i].done == hashed[i].done);
            CHECK(arrayed[i].scale == hashed[i].scale);
            refined += arrayed[i].scale > 0.0;
        }
        CHECK(arrayed.done() == hashed.done());
        CHECK(arrayed.done() > 20);  // both rules had candidates to act on
        CHECK(refined > 10);
        CHECK(arrayed.done() < arrayed.size());
    }
}

TEST_CASE("TaskList::add_small_features lists what refining around each point and adding it, in turn, lists") {
    // Rough candidates of three behaviours, a few of them done, then two
    // calls of small-feature seeds (as the manager's primitive and crease
    // seeds): point by point against all at once.
    const agents::BehaviourRegistry& reg = agents::builtin_behaviours();
    const agents::BehaviourInfo* tracers[] = {&reg.at("silhouette"), &reg.at("crease"), &reg.at("curvature")};
    const field::Box bounds{{-2.0, -2.0, -2.0}, {2.0, 2.0, 2.0}};
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(-2.5, 2.5), r01(0.0, 1.0);
        engine::TaskList in_turn(0.5, bounds), at_once(0.5, bounds);
        for (int i = 0; i < 2000; ++i) {
            const glm::dvec3 p{u(rng), u(rng), u(rng)};
            in_turn.add(*tracers[i % 3], p);
            at_once.add(*tracers[i % 3], p);
        }
        for (std::size_t i = 0; i < in_turn.size(); i += 7) {
            in_turn.mark_done(i);
            at_once.mark_done(i);
        }
        for (const int call : {0, 1}) {
            const agents::BehaviourInfo& b = *tracers[call];
            std::vector<glm::dvec3> points;
            std::vector<double> radii, scales;
            for (int q = 0; q < 150; ++q) {
                points.push_back({u(rng), u(rng), u(rng)});
                scales.push_back(0.01 + 0.1 * r01(rng));
                radii.push_back(std::min(0.5, 10.0 * scales.back()));
            }
            for (std::size_t q = 0; q < points.size(); ++q) {
                for (const agents::BehaviourInfo* t : tracers) in_turn.refine_around(t, points[q], radii[q], scales[q]);
                in_turn.add(b, points[q], scales[q]);
            }
            at_once.add_small_features(tracers, b, points, radii, scales);
        }
        REQUIRE(at_once.size() == in_turn.size());
        std::size_t refined = 0;
        for (std::size_t i = 0; i < in_turn.size(); ++i) {
            CHECK(at_once[i].scale == in_turn[i].scale);
            CHECK(at_once[i].behaviour == in_turn[i].behaviour);
            CHECK(at_once[i].point == in_turn[i].point);
            refined += i < 2000 && in_turn[i].scale > 0.0;
        }
        CHECK(refined > 100);  // the rough candidates were reached
        // Later candidates near a seed take its scale too, either way.
        const glm::dvec3 near = in_turn[2000].point + glm::dvec3(0.001, 0.0, 0.0);
        in_turn.add(*tracers[0], near);
        at_once.add(*tracers[0], near);
        CHECK(at_once[at_once.size() - 1].scale == in_turn[in_turn.size() - 1].scale);
        CHECK(in_turn[in_turn.size() - 1].scale > 0.0);
    }
}

TEST_CASE("visibility marched ahead answers as the march does, with each point's evaluations, and only for the points given") {
    // Points on a random union of 40 balls (random points put onto the
    // surface, many of them behind other balls), queued in three parts with the
    // marching paused and resumed between: after finish() every point is
    // known, with the visibility and the evaluations a march of its own
    // gives; a point one ulp off is not known. With one thread nothing is
    // marched ahead.
    for (const unsigned seed : {1u, 2u, 3u}) {
        CAPTURE(seed);
        field::Model m = test::sphere_cluster(40, seed, 2.0 * 0.5 * std::cbrt(40.0), 1.0);
        const field::Field f(m);
        m.camera = field::default_camera(f.bounds());
        const engine::Visibility vis(f, m.camera, 0.05);
        field::Evaluator ev(f);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        std::vector<glm::dvec3> points;
        const field::Box box = f.bounds();
        for (int i = 0; i < 600 && points.size() < 300; ++i) {
            const glm::dvec3 x = box.lo + glm::dvec3(u(rng), u(rng), u(rng)) * box.extent();
            const glm::dvec3 p = agents::correct_to_surface(ev, x, 12).position;
            if (std::abs(ev.value(p) - f.iso()) < 1e-9) points.push_back(p);
        }
        REQUIRE(points.size() > 200);
        tbb::task_arena arena(2);
        arena.execute([&] {
            engine::VisibilityAhead ahead(vis, f, 2);
            const std::size_t third = points.size() / 3;
            ahead.add(std::span(points).subspan(0, third));
            ahead.resume();
            ahead.add(std::span(points).subspan(third, third));
            ahead.pause();
            ahead.add(std::span(points).subspan(2 * third));
            ahead.resume();
            ahead.finish();
            CHECK(ahead.marched() == points.size());
            std::size_t seen = 0;
            for (const glm::dvec3& p : points) {
                const std::optional<engine::VisibilityAhead::Known> k = ahead.known(p);
                REQUIRE(k);
                const std::uint64_t before = ev.evaluations();
                const bool v = vis.visible(ev, p);
                CHECK(k->visible == v);
                CHECK(k->evaluations == ev.evaluations() - before);
                seen += v;
                const glm::dvec3 off(std::nextafter(p.x, 1e300), p.y, p.z);
                CHECK_FALSE(ahead.known(off));
            }
            CAPTURE(seen);
            CHECK(seen > 0);
            CHECK(seen < points.size());
        });
        engine::VisibilityAhead alone(vis, f, 1);
        alone.add(points);
        alone.resume();
        alone.finish();
        CHECK(alone.marched() == 0);
        CHECK_FALSE(alone.known(points.front()));
    }
}
