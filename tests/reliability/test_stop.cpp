// Stopping a run in its polygon-processing stage: the roles ask the stop
// predicate between blocks of voxels (agents::kStopBlock), so that a budget,
// the host's flag or the progress callback ends the stage within the blocks
// under way, not at its end.

#include "agents/polygon_processor.hpp"
#include "blackboard/polygoniser.hpp"
#include "engine/manager.hpp"
#include "field/loader.hpp"

#include <catch2/catch.hpp>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>

using namespace smarticles;

namespace {

field::Model pear() {
    return field::load_model_file((std::filesystem::path(SMARTICLES_SOURCE_DIR) / "models" / "pear.json").string()).model;
}

constexpr int kResolution = 40;

// The evaluations the polygon-processing stage takes on a polygonised board.
struct Processing {
    std::uint64_t evaluations = 0;
    agents::RoughFeatures rough;
    std::size_t voxels = 0;
};

Processing process(const field::Field& f, const field::Model& m, std::function<bool()> stop) {
    blackboard::Blackboard board(f.bounds(), {64, kResolution});
    blackboard::polygonise(f, board);
    field::EvaluationCounter counter;
    agents::PolygonProcessingOptions o;
    o.counter = &counter;
    o.stop = std::move(stop);
    Processing p;
    p.voxels = board.size();
    p.rough = agents::process_polygons(f, board, m.camera, o);
    p.evaluations = counter.total();
    return p;
}

int threads() {
    return std::min<int>(tbb::this_task_arena::max_concurrency(),
                         static_cast<int>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
}

}  // namespace

TEST_CASE("agents::process_polygons: the stop predicate ends the scan between blocks of voxels") {
    const field::Model m = pear();
    const field::Field f(m);
    const Processing full = process(f, m, nullptr);
    REQUIRE(!full.rough.stopped);
    REQUIRE(full.rough.crease_points + full.rough.silhouette_points > 0);
    // What one voxel costs a role on average, and the blocks that may be
    // under way when the predicate first says stop: one per role and thread.
    const double per_voxel = static_cast<double>(full.evaluations) / static_cast<double>(full.voxels);
    const double in_flight = 3.0 * threads() * agents::kStopBlock * per_voxel;
    CAPTURE(full.evaluations, full.voxels, per_voxel, threads(), in_flight);

    SECTION("stopped at once: only the blocks under way") {
        const Processing p = process(f, m, [] { return true; });
        CHECK(p.rough.stopped);
        CHECK(p.evaluations == 0);
        CHECK(p.rough.lines.empty());
    }
    SECTION("stopped halfway through its evaluations") {
        field::EvaluationCounter* seen = nullptr;
        std::atomic<std::uint64_t> asked{0};
        const std::uint64_t half = full.evaluations / 2;
        // The predicate reads the stage's own counter, as the run's budget does.
        blackboard::Blackboard board(f.bounds(), {64, kResolution});
        blackboard::polygonise(f, board);
        field::EvaluationCounter counter;
        seen = &counter;
        agents::PolygonProcessingOptions o;
        o.counter = &counter;
        o.stop = [&] {
            ++asked;
            return seen->total() >= half;
        };
        const agents::RoughFeatures rough = agents::process_polygons(f, board, m.camera, o);
        CAPTURE(counter.total(), asked.load());
        CHECK(rough.stopped);
        CHECK(counter.total() >= half);
        CHECK(static_cast<double>(counter.total() - half) <= 4.0 * in_flight);
        CHECK(counter.total() < full.evaluations);
        CHECK(rough.crease_points + rough.silhouette_points + rough.curvature_points <
              full.rough.crease_points + full.rough.silhouette_points + full.rough.curvature_points);
    }
}

TEST_CASE("engine::run: a stop during polygon processing ends the run within a few blocks of voxels") {
    const field::Model m = pear();
    const field::Field reference(m);
    const Processing full = process(reference, m, nullptr);

    // The host's flag, set from the progress callback as the stage begins.
    const field::Field f(m);
    std::atomic<bool> stop{false};
    std::uint64_t at_stop = 0;
    engine::EngineOptions opt;
    opt.resolution = kResolution;
    opt.stop = &stop;
    opt.progress = [&](double, const std::string& stage) {
        if (stage == "polygon processing" && !stop) {
            at_stop = f.evaluations();
            stop = true;
        }
        return true;
    };
    const engine::RunResult r = engine::run(m, f, opt);
    const std::uint64_t after = f.evaluations() - at_stop;
    CAPTURE(at_stop, after, full.evaluations, r.stats.field_evals);
    REQUIRE(at_stop > 0);  // the polygonisation ran
    CHECK(r.partial);
    CHECK(r.stop_reason == "stopped");
    CHECK(r.stats.tasks == 0);
    // Without the check between blocks the whole stage would run after the
    // stop: full.evaluations more.
    CHECK(after * 20 < full.evaluations);

    SECTION("the same through the progress callback's answer") {
        const field::Field g(m);
        std::uint64_t at = 0;
        engine::EngineOptions o2;
        o2.resolution = kResolution;
        o2.progress = [&](double, const std::string& stage) {
            if (stage != "polygon processing") return true;
            at = g.evaluations();
            return false;
        };
        const engine::RunResult r2 = engine::run(m, g, o2);
        CAPTURE(at, g.evaluations());
        CHECK(r2.partial);
        CHECK(r2.stop_reason == "stopped");
        CHECK((g.evaluations() - at) * 20 < full.evaluations);
    }
    SECTION("the same for a budget of evaluations reached during the stage") {
        const field::Field g(m);
        engine::EngineOptions o2;
        o2.resolution = kResolution;
        o2.max_evals = at_stop + full.evaluations / 4;
        const engine::RunResult r2 = engine::run(m, g, o2);
        CAPTURE(o2.max_evals, r2.stats.field_evals);
        CHECK(r2.partial);
        CHECK(r2.stop_reason == "max_evals");
        CHECK(r2.stats.tasks == 0);
        // The stage stopped about a quarter through: fewer rough points than
        // the whole stage finds, and fewer evaluations than the whole stage
        // takes (the budget leaves the rough lines their visibility, whose
        // evaluations come on top).
        std::size_t points = 0, all = 0;
        for (const auto& l : r2.lines) points += l.line.points.size();
        for (const auto& l : full.rough.lines) all += l.points.size();
        CAPTURE(points, all);
        CHECK(points < all);
        CHECK(r2.stats.field_evals < at_stop + full.evaluations);
    }
}
