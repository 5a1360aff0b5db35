// Many renders in one process at once (the embedding case): runs on one
// shared Field and on Fields of their own, built on plain threads, each
// giving the result it gives alone; Fields built and destroyed on many
// threads at once; and 100 repeated runs of a small model giving identical
// output. Run under ThreadSanitizer by the TSan build.

#include "engine/manager.hpp"
#include "field/loader.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

using namespace smarticles;

namespace {

const char* kTwoSpheres = R"({"name": "two", "root": {"op": "union", "children": [
    {"prim": "point", "center": [-0.5, 0, 0], "radius": 1},
    {"prim": "point", "center": [0.5, 0, 0], "radius": 1}]},
  "camera": {"eye": [0.3, 0.4, 4], "target": [0, 0, 0]}})";

const char* kBlendAndBite = R"({"name": "bite", "root": {"op": "difference", "children": [
    {"op": "blend", "children": [
      {"prim": "point", "center": [0, 0, 0], "radius": 1.2},
      {"prim": "line", "a": [0, 0, 0], "b": [0, 1, 0], "radius": 0.6}]},
    {"prim": "point", "center": [0.5, 0.2, 0.4], "radius": 0.8}]},
  "camera": {"eye": [0.5, 0.6, 5], "target": [0, 0.2, 0]}})";

field::Model model(const char* text) { return field::parse_model(text).model; }

engine::EngineOptions small_options() {
    engine::EngineOptions o;
    o.resolution = 12;
    return o;
}

// The whole output: every line's kind, stage, closedness, points (exactly)
// and visibility.
bool same_lines(const engine::RunResult& a, const engine::RunResult& b) {
    if (a.lines.size() != b.lines.size()) return false;
    for (std::size_t i = 0; i < a.lines.size(); ++i) {
        const auto& x = a.lines[i];
        const auto& y = b.lines[i];
        if (x.line.kind != y.line.kind || x.line.stage != y.line.stage || x.line.closed != y.line.closed ||
            x.line.points != y.line.points || x.visible != y.visible)
            return false;
    }
    return true;
}

std::size_t point_count(const engine::RunResult& r) {
    std::size_t n = 0;
    for (const auto& l : r.lines) n += l.line.points.size();
    return n;
}

}  // namespace

TEST_CASE("concurrent runs on one shared Field and on Fields of their own give the results of runs alone") {
    const field::Model models[2] = {model(kTwoSpheres), model(kBlendAndBite)};
    const engine::EngineOptions opt = small_options();

    // Each model alone, on a Field of its own.
    engine::RunResult alone[2];
    for (int m = 0; m < 2; ++m) {
        const field::Field f(models[m]);
        alone[m] = engine::run(models[m], f, opt);
        REQUIRE(point_count(alone[m]) > 0);
        REQUIRE(alone[m].stats.field_evals > 0);
    }

    constexpr int kThreads = 8;  // 2 models x (shared Field, own Field) x 2
    const field::Field shared[2] = {field::Field(models[0]), field::Field(models[1])};
    // The Fields of their own are built (and destroyed) on the threads, while
    // the other threads run: an embedding host does that.
    std::vector<engine::RunResult> results(kThreads);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
        threads.emplace_back([&, t] {
            const int m = t % 2;
            const bool own = (t / 2) % 2 == 1;
            if (own) {
                const field::Field f(models[m]);
                results[t] = engine::run(models[m], f, opt);
            } else {
                results[t] = engine::run(models[m], shared[m], opt);
            }
        });
    }
    for (auto& th : threads) th.join();

    for (int t = 0; t < kThreads; ++t) {
        const int m = t % 2;
        const bool own = (t / 2) % 2 == 1;
        CAPTURE(t, m, own, results[t].stats.field_evals, alone[m].stats.field_evals);
        CHECK_FALSE(results[t].partial);
        CHECK(same_lines(results[t], alone[m]));
        CHECK(results[t].stats.voxels == alone[m].stats.voxels);
        CHECK(results[t].stats.tasks == alone[m].stats.tasks);
        CHECK(results[t].stats.steps == alone[m].stats.steps);
        // Each run counts its own evaluations, on a Field of its own or on
        // one it shares with the other runs.
        CHECK(results[t].stats.field_evals == alone[m].stats.field_evals);
    }
}

TEST_CASE("Fields are built and destroyed on many threads at once, while others query theirs") {
    // Each thread builds and drops Fields of its own (each an Embree BVH on
    // the shared device) over and over, and queries every one it builds: the
    // BVHs built at once answer as one built alone.
    const field::Model models[2] = {model(kTwoSpheres), model(kBlendAndBite)};
    const glm::dvec3 probe{0.1, 0.05, 0.0};
    std::vector<std::vector<std::uint32_t>> expected(2);
    for (int m = 0; m < 2; ++m) {
        const field::Field f(models[m]);
        f.primitives_containing(probe, expected[m]);
        std::sort(expected[m].begin(), expected[m].end());
        REQUIRE(!expected[m].empty());
    }
    auto hammer = [&](const field::Field* kept) {
        constexpr int kThreads = 6, kRounds = 20;
        std::vector<int> wrong(kThreads, 0);
        std::vector<std::thread> threads;
        for (int t = 0; t < kThreads; ++t)
            threads.emplace_back([&, t] {
                for (int i = 0; i < kRounds; ++i) {
                    const int m = (t + i) % 2;
                    const field::Field f(models[m]);
                    for (const field::Field* q : {&f, kept}) {
                        if (!q) continue;
                        std::vector<std::uint32_t> hits;
                        q->primitives_containing(probe, hits);
                        std::sort(hits.begin(), hits.end());
                        if (hits != expected[q == kept ? 0 : m]) ++wrong[t];
                    }
                }
            });
        for (auto& th : threads) th.join();
        for (int t = 0; t < kThreads; ++t) {
            CAPTURE(t);
            CHECK(wrong[t] == 0);
        }
    };
    SECTION("no other Field alive: the device itself is made and released as the threads need it") { hammer(nullptr); }
    SECTION("a Field kept and queried by every thread throughout") {
        const field::Field kept(models[0]);
        hammer(&kept);
    }
}

TEST_CASE("100 runs of a small model give identical output") {
    const field::Model m = model(kTwoSpheres);
    const field::Field f(m);
    const engine::EngineOptions opt = small_options();
    const engine::RunResult first = engine::run(m, f, opt);
    REQUIRE(point_count(first) > 0);
    int different = 0;
    for (int i = 1; i < 100; ++i) {
        const engine::RunResult r = engine::run(m, f, opt);
        if (!same_lines(r, first) || r.stats.tasks != first.stats.tasks || r.stats.steps != first.stats.steps)
            ++different;
    }
    CHECK(different == 0);
}
