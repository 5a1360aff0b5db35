// End-to-end `render` work (everything but writing files) on sphere
// clusters of 12, 40, 150, 500 and 2000 spheres and on the pear: wall time, field
// evaluations, smarticle steps per second, and thread scaling 1..N with the
// parallel efficiency T1 / (N · TN). Each configuration runs `--repeat`
// times (default 3) and the fastest run counts. The evaluations and seconds
// of each stage and the points traced and kept are printed too.
//
//   bench_engine [--threads N] [--repeat K] [--csv out.csv] [--cold] [--case NAME]...
//
// --case runs only the named configurations (cluster12 ... cluster2000, pear).
// --cold gives every run a field of its own, as one `smarticles render` has:
// the regions' pruned tapes are built during the run. Without it the runs
// share one field, and all but the first find its regions built.

#include "engine/manager.hpp"
#include "field/loader.hpp"
#include "tests/util/random_models.hpp"

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <thread>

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
        out << "model,threads,wall_s,field_evals,steps,steps_per_s,lines,efficiency\n";
    }
    std::printf("%-11s %7s %9s %12s %9s %12s %6s %10s\n", "model", "threads", "wall s", "field evals", "steps",
                "steps/s", "lines", "efficiency");
    for (const Case& c : cases) {
        const field::Field f(c.model);
        double t1 = 0.0;
        for (int threads = 1; threads <= max_threads; threads *= 2) {
            tbb::task_arena arena(threads);
            engine::RunResult best;
            best.stats.wall_seconds = 1e300;
            for (int k = 0; k < repeat; ++k) {
                engine::RunResult r;
                std::optional<field::Field> own;
                if (cold) own.emplace(c.model);
                arena.execute([&] { r = engine::run(c.model, cold ? *own : f); });
                if (r.stats.wall_seconds < best.stats.wall_seconds) best = std::move(r);
            }
            std::size_t traced = 0;
            for (const auto& l : best.lines) traced += l.line.stage == blackboard::Stage::traced;
            const double wall = best.stats.wall_seconds;
            if (threads == 1) t1 = wall;
            const double eff = t1 / (threads * wall);
            std::printf("%-11s %7d %9.3f %12llu %9llu %12.0f %6zu %10.2f\n", c.name.c_str(), threads, wall,
                        static_cast<unsigned long long>(best.stats.field_evals),
                        static_cast<unsigned long long>(best.stats.steps), best.stats.steps / wall, traced, eff);
            if (out) out << c.name << ',' << threads << ',' << wall << ',' << best.stats.field_evals << ','
                         << best.stats.steps << ',' << best.stats.steps / wall << ',' << traced << ',' << eff << '\n';
            {
                // Where the evaluations and the time went, and the tracing's waste.
                std::printf("%-11s stages (evaluations, seconds):", "");
                for (std::size_t s = 0; s < engine::kRunStages; ++s)
                    std::printf(" %s %llu %.3f", std::string(engine::to_string(static_cast<engine::RunStage>(s))).c_str(),
                                static_cast<unsigned long long>(best.stats.stages[s].field_evals),
                                best.stats.stages[s].seconds);
                std::printf("; points traced %llu, kept %llu\n",
                            static_cast<unsigned long long>(best.stats.points_traced),
                            static_cast<unsigned long long>(best.stats.points_kept));
            }
            if (threads * 2 > max_threads && threads != max_threads) threads = max_threads / 2;  // end on max
        }
    }
    return 0;
}
