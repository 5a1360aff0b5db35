// Colour accents on the pear's rough mesh (resolution 30): wall time and
// field evaluations of one engine::shade call.
// - Line: a shade round a wavy polyline across the front of 10 to 10 000
//   points at the same length and neighbourhood (3 voxels): the voxel
//   neighbourhood keeps the cost near constant as the skeleton gets denser,
//   where a scan of every skeleton segment for every corner would grow
//   linearly with it.
// - Primitive: the "top" primitive, blended, and every label in its palette
//   colour (solid).
//
//   bench_shading --benchmark_filter=Line

#include "blackboard/mesh.hpp"
#include "blackboard/polygoniser.hpp"
#include "engine/shading.hpp"
#include "field/loader.hpp"

#include <benchmark/benchmark.h>
#include <tbb/enumerable_thread_specific.h>

#include <cmath>
#include <memory>

using namespace smarticles;

namespace {

struct Pear {
    field::Model model = field::load_model_file(SMARTICLES_SOURCE_DIR "/models/pear.json").model;
    field::Field field{model};
    blackboard::Blackboard board{field.bounds(), {64, 30}};
    blackboard::Mesh mesh;
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators;
    std::unique_ptr<engine::Visibility> visibility;

    Pear() {
        blackboard::polygonise(field, board);
        mesh = blackboard::collect_mesh(board);
        visibility = std::make_unique<engine::Visibility>(field, model.camera, 0.2 * board.voxel_size());
    }
    field::Evaluator& evaluator() {
        auto& ev = evaluators.local();
        if (!ev) ev = std::make_unique<field::Evaluator>(field);
        return *ev;
    }
};

Pear& pear() {
    static Pear p;
    return p;
}

void run(benchmark::State& state, const engine::ShadingRequest& r) {
    Pear& p = pear();
    std::size_t triangles = 0;
    std::uint64_t evals = 0;
    for (auto _ : state) {
        const std::uint64_t before = p.field.evaluations();
        const auto out = engine::shade(p.field, p.model.camera, p.mesh, glm::dvec3(p.board.voxel_size()), r,
                                       [&]() -> field::Evaluator& { return p.evaluator(); }, *p.visibility);
        evals = p.field.evaluations() - before;
        triangles = out.size();
        benchmark::DoNotOptimize(out.data());
    }
    state.counters["field_evals"] = static_cast<double>(evals);
    state.counters["triangles"] = static_cast<double>(triangles);
    state.counters["mesh_triangles"] = static_cast<double>(p.mesh.triangles.size());
}

void BM_ShadeLine(benchmark::State& state) {
    const auto n = static_cast<int>(state.range(0));
    engine::ShadingRequest r;
    engine::LineShade l;
    for (int i = 0; i < n; ++i) {
        const double t = n > 1 ? i / double(n - 1) : 0.5;
        l.skeleton.push_back({-0.9 + 1.2 * t, -0.6 + 0.3 * std::sin(6.0 * t), 1.2});
    }
    r.lines.push_back(l);
    run(state, r);
}

void BM_ShadePrimitive(benchmark::State& state) {
    engine::ShadingRequest r;
    r.primitives.push_back({std::nullopt, "top", {0.4, 0.6, 1.0}, true});
    run(state, r);
}

void BM_ShadeEveryLabel(benchmark::State& state) {
    engine::ShadingRequest r;
    const auto labels = engine::labels(pear().model);
    for (std::size_t i = 0; i < labels.size(); ++i)
        r.primitives.push_back({std::nullopt, labels[i], engine::palette_colour(i), false});
    run(state, r);
}

}  // namespace

BENCHMARK(BM_ShadeLine)->Arg(10)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ShadePrimitive)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ShadeEveryLabel)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
