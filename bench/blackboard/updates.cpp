// Blackboard update throughput: the lock-striping payoff. Updates spread
// over 1 000 voxels, with 1 shard (one lock for everything) against 64, at 2
// threads and oversubscribed at 8.
//
//   bench_blackboard --benchmark_filter=Updates

#include "blackboard/blackboard.hpp"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <random>

using namespace smarticles;
using namespace smarticles::blackboard;

namespace {

constexpr int kOps = 1 << 18;

void BM_Updates(benchmark::State& state) {
    const auto shards = static_cast<std::uint32_t>(state.range(0));
    const int threads = static_cast<int>(state.range(1));
    tbb::global_control allow(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    tbb::task_arena arena(threads);
    Blackboard board(field::Box{glm::dvec3(-1.0), glm::dvec3(1.0)}, {shards, 20});
    std::vector<VoxelKey> keys(kOps);
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> u(0, 9);
    for (auto& k : keys) k = {u(rng), u(rng), u(rng)};
    for (auto _ : state) {
        arena.execute([&] {
            tbb::parallel_for(tbb::blocked_range<int>(0, kOps, 256), [&](const tbb::blocked_range<int>& r) {
                for (int i = r.begin(); i != r.end(); ++i)
                    board.update(keys[i], [&](Voxel& v) {
                        // What a smarticle's report does: a sample into the statistics.
                        ++v.tallies.samples;
                        v.path_stats.add(0.5 + 1e-3 * i, 1.0);
                    });
            });
        });
    }
    state.SetItemsProcessed(state.iterations() * kOps);
}

}  // namespace

BENCHMARK(BM_Updates)
    ->ArgNames({"shards", "threads"})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({64, 2})
    ->Args({1, 8})
    ->Args({64, 8})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_MAIN();
