// End-to-end `render` work (everything but writing files) on sphere
// clusters of 12, 40, 150, 500 and 2000 spheres and on the pear: wall time, field
// evaluations, smarticle steps per second, and thread scaling 1..N with the
// parallel efficiency T1 / (N · TN) with the Karp–Flatt serial fraction
// it implies. Each configuration runs `--repeat` times (default 3), the
// repeats going round the thread counts, and the fastest run counts. The
// evaluations and seconds of each stage and the points traced and kept are
// printed too.
//
// After each configuration a `field only` row runs the same number of
// field evaluations as the engine's run, at points along its lines, in a
// parallel loop with nothing shared but the field: the speed-up this machine
// gives the engine's evaluations without any serial part, the floor the
// engine's serial fraction is read against (a machine whose second core is
// busy elsewhere shows it here too).
//
//   bench_engine [--threads N] [--repeat K] [--csv out.csv] [--cold] [--case NAME]...
//
// --case runs only the named configurations (cluster12 ... cluster2000, pear).
// --cold gives every run a field of its own, as one `smarticles render` has:
// the regions' pruned tapes are built during the run. Without it the runs
// share one field, and all but the first find its regions built.

#include "engine/manager.hpp"
#include "field/evaluator.hpp"
#include "field/loader.hpp"
#include "tests/util/random_models.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

using namespace smarticles;

namespace {

struct Case {
    std::string name;
    field::Model model;
};

field::Model cluster(int n) {
    // Neighbouring spheres overlap, as in the engine tests.
    field::Model m = test::sphere_cluster(n, 1000 + static_cast<unsigned>(n), 2.0 * 0.5 * std::cbrt(double(n)), 1.0);
    const field::Field f(m);
    m.camera = field::default_camera(f.bounds());
    return m;
}

// The run's traced points, to evaluate around.
std::vector<glm::dvec3> traced_points(const engine::RunResult& r) {
    std::vector<glm::dvec3> on;
    for (const engine::OutputLine& l : r.lines)
        if (l.line.stage == blackboard::Stage::traced) on.insert(on.end(), l.line.points.begin(), l.line.points.end());
    return on;
}

// Value and gradient at `count` points along the run's lines (line after
// line and round again, each moved off its point by up to `jitter` in
// every coordinate, a fixed sequence), chunk by chunk in parallel, with one
// evaluator per thread as the engine's stages have: no serial part, nothing
// shared but the field. A chunk lies in a few of the field's regions, as a
// path's points do. The points are made and the samples summed a chunk at
// a time: a loop that streamed arrays of millions of points and samples
// would measure the memory rather than the cores.
double evaluate_along(const field::Field& f, const std::vector<glm::dvec3>& on, std::size_t count, double jitter) {
    if (on.empty()) return 0.0;
    constexpr std::size_t kChunk = 512;
    const auto t0 = std::chrono::steady_clock::now();
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators;
    tbb::enumerable_thread_specific<double> sums(0.0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (count + kChunk - 1) / kChunk),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          std::unique_ptr<field::Evaluator>& ev = evaluators.local();
                          if (!ev) ev = std::make_unique<field::Evaluator>(f);
                          std::array<glm::dvec3, kChunk> points;
                          std::array<field::Sample, kChunk> out;
                          double& sum = sums.local();
                          for (std::size_t c = r.begin(); c != r.end(); ++c) {
                              const std::size_t first = c * kChunk, n = std::min(kChunk, count - first);
                              std::mt19937_64 rng(first);
                              std::uniform_real_distribution<double> u(-jitter, jitter);
                              for (std::size_t i = 0; i < n; ++i)
                                  points[i] = on[(first + i) % on.size()] + glm::dvec3(u(rng), u(rng), u(rng));
                              ev->evaluate(std::span(points).first(n), std::span(out).first(n));
                              for (std::size_t i = 0; i < n; ++i) sum += out[i].value;
                          }
                      });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!std::isfinite(sums.combine(std::plus<>()))) std::fprintf(stderr, "bench_engine: a sample not a number\n");
    return seconds;
}

double karp_flatt(double t1, double tn, int threads) {
    const double speedup = t1 / tn;
    return (1.0 / speedup - 1.0 / threads) / (1.0 - 1.0 / threads);
}

}  // namespace

int main(int argc, char** argv) {
    int max_threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    int repeat = 3;
    std::string csv;
    std::vector<std::string> only;
    bool cold = false;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) max_threads = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
        else if (!std::strcmp(argv[i], "--case") && i + 1 < argc) only.emplace_back(argv[++i]);
        else if (!std::strcmp(argv[i], "--cold")) cold = true;
        else {
            std::fprintf(stderr,
                         "usage: bench_engine [--threads N] [--repeat K] [--csv out.csv] [--cold] [--case NAME]...\n");
            return 2;
        }
    }
    auto wanted = [&](const std::string& name) {
        return only.empty() || std::find(only.begin(), only.end(), name) != only.end();
    };
    std::vector<Case> cases;
    for (int n : {12, 40, 150, 500, 2000})
        if (wanted("cluster" + std::to_string(n))) cases.push_back({"cluster" + std::to_string(n), cluster(n)});
    if (wanted("pear")) cases.push_back({"pear", field::load_model_file(SMARTICLES_SOURCE_DIR "/models/pear.json").model});
    if (cases.empty()) {
        std::fprintf(stderr, "bench_engine: no configuration is named so (cluster12, cluster40, cluster150, "
                             "cluster500, cluster2000, pear)\n");
        return 2;
    }

    tbb::global_control allow(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(max_threads));
    std::ofstream out;
    if (!csv.empty()) {
        out.open(csv);
        out << "model,threads,wall_s,field_evals,steps,steps_per_s,lines,efficiency,serial_fraction\n";
    }
    std::printf("%-11s %7s %9s %12s %9s %12s %6s %10s %7s\n", "model", "threads", "wall s", "field evals", "steps",
                "steps/s", "lines", "efficiency", "serial");
    // 1, 2, 4, ... threads, ending on the most.
    std::vector<int> counts;
    for (int threads = 1; threads <= max_threads; threads *= 2) {
        counts.push_back(threads);
        if (threads * 2 > max_threads && threads != max_threads) threads = max_threads / 2;
    }
    std::vector<std::unique_ptr<tbb::task_arena>> arenas;
    for (const int threads : counts) arenas.push_back(std::make_unique<tbb::task_arena>(threads));
    for (const Case& c : cases) {
        const field::Field f(c.model);
        // The repeats go round the thread counts (1, 2, ..., 1, 2, ...), so
        // that a machine whose speed drifts over the minutes gives every
        // count the same spread of states: the ratios are what is compared.
        std::vector<engine::RunResult> best(counts.size());
        for (engine::RunResult& b : best) b.stats.wall_seconds = 1e300;
        for (int k = 0; k < repeat; ++k)
            for (std::size_t n = 0; n < counts.size(); ++n) {
                engine::RunResult r;
                std::optional<field::Field> own;
                if (cold) own.emplace(c.model);
                arenas[n]->execute([&] { r = engine::run(c.model, cold ? *own : f); });
                if (r.stats.wall_seconds < best[n].stats.wall_seconds) best[n] = std::move(r);
            }
        const double t1 = best.front().stats.wall_seconds;
        for (std::size_t n = 0; n < counts.size(); ++n) {
            const engine::RunResult& r = best[n];
            const int threads = counts[n];
            std::size_t traced = 0;
            for (const auto& l : r.lines) traced += l.line.stage == blackboard::Stage::traced;
            const double wall = r.stats.wall_seconds;
            const double eff = t1 / (threads * wall);
            // Karp–Flatt: the serial fraction e that explains the speed-up
            // S = T1 / TN on N threads, 1 / S = e + (1 − e) / N.
            const double serial = threads > 1 ? karp_flatt(t1, wall, threads) : 0.0;
            char serial_text[16] = "-";
            if (threads > 1) std::snprintf(serial_text, sizeof serial_text, "%.3f", serial);
            std::printf("%-11s %7d %9.3f %12llu %9llu %12.0f %6zu %10.2f %7s\n", c.name.c_str(), threads, wall,
                        static_cast<unsigned long long>(r.stats.field_evals),
                        static_cast<unsigned long long>(r.stats.steps), r.stats.steps / wall, traced, eff, serial_text);
            if (out) out << c.name << ',' << threads << ',' << wall << ',' << r.stats.field_evals << ','
                         << r.stats.steps << ',' << r.stats.steps / wall << ',' << traced << ',' << eff << ','
                         << (threads > 1 ? std::to_string(serial) : std::string()) << '\n';
            // Where the evaluations and the time went, and the tracing's waste.
            std::printf("%-11s stages (evaluations, seconds):", "");
            for (std::size_t s = 0; s < engine::kRunStages; ++s)
                std::printf(" %s %llu %.3f", std::string(engine::to_string(static_cast<engine::RunStage>(s))).c_str(),
                            static_cast<unsigned long long>(r.stats.stages[s].field_evals), r.stats.stages[s].seconds);
            std::printf("; points traced %llu, kept %llu\n", static_cast<unsigned long long>(r.stats.points_traced),
                        static_cast<unsigned long long>(r.stats.points_kept));
        }
        // The machine's floor: as many evaluations as the engine made, with
        // no serial part, the repeats going round the thread counts too.
        const std::vector<glm::dvec3> on = traced_points(best.front());
        const std::size_t count = best.front().stats.field_evals;
        const double jitter = 1e-3 * f.bounds().diagonal();
        std::vector<double> floor(counts.size(), 1e300);
        for (int k = 0; k < repeat; ++k)
            for (std::size_t n = 0; n < counts.size(); ++n)
                arenas[n]->execute([&] { floor[n] = std::min(floor[n], evaluate_along(f, on, count, jitter)); });
        for (std::size_t n = 0; n < counts.size(); ++n) {
            const double eff = floor[0] / (counts[n] * floor[n]);
            const double serial = counts[n] > 1 ? karp_flatt(floor[0], floor[n], counts[n]) : 0.0;
            char serial_text[16] = "-";
            if (counts[n] > 1) std::snprintf(serial_text, sizeof serial_text, "%.3f", serial);
            std::printf("%-11s %7d %9.3f %12zu %9s %12s %6s %10.2f %7s  (field only)\n", "", counts[n], floor[n],
                        count, "-", "-", "-", eff, serial_text);
            if (out) out << c.name << "_field_only," << counts[n] << ',' << floor[n] << ',' << count << ",,,," << eff
                         << ',' << (counts[n] > 1 ? std::to_string(serial) : std::string()) << '\n';
        }
    }
    return 0;
}
