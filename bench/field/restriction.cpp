// Value+gradient evaluations per second for N point primitives at constant
// density (each point inside a handful of supports), full-tree against
// Embree-restricted evaluation.
//
//   bench_field --benchmark_filter='Eval'      steady-state costs (blends;
//                                              EvalRegionUnion: a union)
//   bench_field --benchmark_filter='Build'     cost of building regions
//   bench_field --benchmark_filter='Fresh'     a new evaluator per chunk, 1 and 2 threads
//   (curvature samples: bench/field/curvature.cpp)
//
// Query points follow short random walks (as smarticles sample along their
// paths), so that consecutive evaluations share a region; the `Random`
// variants shuffle them to show the cost of incoherent access.

#include "field/evaluator.hpp"
#include "tests/util/tree_builder.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <cmath>
#include <memory>
#include <random>
#include <span>

using namespace smarticles;

namespace {

constexpr double kRadius = 1.0;
constexpr double kSpacing = 0.94;  // density × (4/3)πR³ ≈ 5 supports over each point
constexpr std::size_t kBatch = 8192;

struct Scene {
    std::unique_ptr<field::Field> field;
    std::vector<glm::dvec3> walk;    // coherent queries
    std::vector<glm::dvec3> random;  // the same points shuffled
};

Scene& scene(int n, field::NodeKind op = field::NodeKind::blend) {
    static std::map<std::pair<int, field::NodeKind>, Scene> scenes;
    auto it = scenes.find({n, op});
    if (it != scenes.end()) return it->second;
    Scene s;
    std::mt19937 rng(1234 + n);
    std::uniform_real_distribution<double> jitter(-0.3, 0.3);
    const int side = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(n))));
    test::TreeBuilder b;
    std::vector<std::uint32_t> kids;
    for (int i = 0; i < n; ++i) {
        const glm::dvec3 cell(i % side, (i / side) % side, i / (side * side));
        kids.push_back(b.point(kSpacing * (cell + glm::dvec3{jitter(rng), jitter(rng), jitter(rng)}), kRadius));
    }
    b.op(op, kids);
    s.field = std::make_unique<field::Field>(b.model());
    const field::Box box = s.field->bounds();
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> step(0.0, 0.02 * kRadius);
    while (s.walk.size() < kBatch) {
        glm::dvec3 p = box.lo + glm::dvec3{u(rng), u(rng), u(rng)} * box.extent();
        for (int k = 0; k < 256; ++k) {
            p += glm::dvec3(step(rng), step(rng), step(rng));
            s.walk.push_back(p);
        }
    }
    s.random = s.walk;
    std::shuffle(s.random.begin(), s.random.end(), rng);
    return scenes.emplace(std::pair{n, op}, std::move(s)).first->second;
}

void run(benchmark::State& state, field::Restriction r, bool random_order,
         field::NodeKind op = field::NodeKind::blend) {
    Scene& s = scene(static_cast<int>(state.range(0)), op);
    const auto& pts = random_order ? s.random : s.walk;
    field::Evaluator ev(*s.field, r);
    std::vector<field::Sample> out(pts.size());
    ev.evaluate(pts, out);  // warm-up: regions built, steady state from here
    const auto built = ev.regions_built();
    for (auto _ : state) {
        ev.evaluate(pts, out);
        benchmark::DoNotOptimize(out.data());
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * pts.size()));
    state.counters["ns_per_eval"] = benchmark::Counter(static_cast<double>(state.iterations() * pts.size()),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert,
                                                       benchmark::Counter::kIs1000);
    state.counters["regions"] = static_cast<double>(built);
    if (ev.regions_built() != built) state.SkipWithError("regions were rebuilt in steady state");
}

void BM_EvalFull(benchmark::State& st) { run(st, field::Restriction::full, false); }
void BM_EvalPointQuery(benchmark::State& st) { run(st, field::Restriction::point_query, false); }
void BM_EvalRegion(benchmark::State& st) { run(st, field::Restriction::region, false); }
void BM_EvalRegionRandom(benchmark::State& st) { run(st, field::Restriction::region, true); }
// The same points under a union (the largest point, one point_union block).
void BM_EvalRegionUnion(benchmark::State& st) {
    run(st, field::Restriction::region, false, field::NodeKind::union_);
}

// Building one region: one Embree box query and a pruned tape.
void BM_BuildRegion(benchmark::State& state) {
    Scene& s = scene(static_cast<int>(state.range(0)));
    field::Evaluator ev(*s.field);
    const double size = s.field->region_size();
    std::size_t i = 0, candidates = 0;
    for (auto _ : state) {
        const glm::dvec3 lo = glm::floor(s.walk[i++ % s.walk.size()] / size) * size;
        const field::Region r = ev.make_region(field::Box{lo, lo + size});
        candidates += r.primitives.size();
        benchmark::DoNotOptimize(r.tape.code.data());
    }
    state.counters["candidates"] = static_cast<double>(candidates) / static_cast<double>(state.iterations());
}

// A new evaluator for every 512 points, at shuffled points of 1 000 balls
// whose regions are all built, on one thread and on two at once: every
// region a chunk meets is found in the field's shared cache (which takes no
// lock to find a region built). The throughput per thread should hold at
// two threads.
void BM_EvalFreshEvaluators(benchmark::State& state) {
    static Scene& s = scene(1000);  // a thread-safe static: built once
    static const bool built = [] {
        field::Evaluator ev(*s.field);
        std::vector<field::Sample> out(s.random.size());
        ev.evaluate(s.random, out);
        return true;
    }();
    benchmark::DoNotOptimize(built);
    constexpr std::size_t kChunk = 512;
    const std::vector<glm::dvec3>& pts = s.random;
    std::vector<field::Sample> out(pts.size());
    for (auto _ : state) {
        for (std::size_t b = 0; b < pts.size(); b += kChunk) {
            const std::size_t n = std::min(kChunk, pts.size() - b);
            field::Evaluator ev(*s.field);
            ev.evaluate(std::span(pts).subspan(b, n), std::span(out).subspan(b, n));
        }
        benchmark::DoNotOptimize(out.data());
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * pts.size()));
}

void sizes(benchmark::internal::Benchmark* b) {
    for (int n : {10, 100, 1000, 10000}) b->Arg(n);
    b->Unit(benchmark::kMicrosecond);
}

}  // namespace

BENCHMARK(BM_EvalFull)->Apply(sizes);
BENCHMARK(BM_EvalPointQuery)->Apply(sizes);
BENCHMARK(BM_EvalRegion)->Apply(sizes);
BENCHMARK(BM_EvalRegionRandom)->Apply(sizes);
BENCHMARK(BM_EvalRegionUnion)->Apply(sizes);
BENCHMARK(BM_BuildRegion)->Apply(sizes);
BENCHMARK(BM_EvalFreshEvaluators)->Threads(1)->Threads(2)->UseRealTime()->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
