// Polygonisation (§3.6.4) of the pear and a 150-sphere cluster at
// resolutions 10, 20 and 40: wall time and field evaluations per run.
//
//   bench_blackboard --benchmark_filter=Polygonise

#include "blackboard/polygoniser.hpp"
#include "field/loader.hpp"
#include "tests/util/random_models.hpp"

#include <benchmark/benchmark.h>

#include <memory>

using namespace smarticles;

namespace {

const field::Field& pear() {
    static const field::Model m = field::load_model_file(SMARTICLES_SOURCE_DIR "/models/pear.json").model;
    static const field::Field f(m);
    return f;
}

const field::Field& cluster150() {
    static const field::Model m = test::sphere_cluster(150, 150, 6.0, 1.0);
    static const field::Field f(m);
    return f;
}

void run(benchmark::State& state, const field::Field& f) {
    const int res = static_cast<int>(state.range(0));
    blackboard::PolygonisationStats st;
    for (auto _ : state) {
        blackboard::Blackboard board(f.bounds(), {64, res});
        st = blackboard::polygonise(f, board);
        benchmark::DoNotOptimize(st.triangles);
    }
    state.counters["field_evals"] = static_cast<double>(st.field_evaluations);
    state.counters["voxels"] = static_cast<double>(st.voxels);
    state.counters["triangles"] = static_cast<double>(st.triangles);
}

void BM_PolygonisePear(benchmark::State& s) { run(s, pear()); }
void BM_PolygoniseCluster150(benchmark::State& s) { run(s, cluster150()); }

}  // namespace

BENCHMARK(BM_PolygonisePear)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PolygoniseCluster150)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond)->UseRealTime();
