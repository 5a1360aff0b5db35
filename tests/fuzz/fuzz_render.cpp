// libFuzzer harness for one short render of a fuzzed model: a model the
// loader accepts runs through engine::run at a tiny resolution under a small
// evaluation and task budget, and its result holds no NaN and no traced
// point off the surface.

#include "engine/manager.hpp"
#include "field/evaluator.hpp"
#include "field/loader.hpp"

#include <tbb/global_control.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace {

bool finite(const glm::dvec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace smarticles;
    // One thread: runs are reproducible and the fuzzer's coverage stable.
    static tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    field::LoadLimits limits;
    limits.max_nodes = 64;
    limits.max_depth = 16;
    field::LoadResult loaded;
    try {
        loaded = field::parse_model(text, limits);
    } catch (const field::ModelError&) {
        return 0;
    }
    const field::Field f(loaded.model);
    engine::EngineOptions opt;
    opt.resolution = 6;
    opt.max_evals = 200'000;
    opt.max_tasks = 32;
    opt.batch = 16;
    const engine::RunResult r = engine::run(loaded.model, f, opt);
    field::Evaluator ev(f);
    for (const auto& l : r.lines) {
        if (l.visible.size() != l.line.points.size()) {
            std::fprintf(stderr, "visibility of %zu points for %zu\n", l.visible.size(), l.line.points.size());
            std::abort();
        }
        for (const glm::dvec3& p : l.line.points) {
            if (!finite(p)) {
                std::fprintf(stderr, "a line point is not finite\n");
                std::abort();
            }
            if (l.line.stage == blackboard::Stage::traced) {
                const double d = std::abs(ev.value(p) - f.iso());
                if (!(d <= 1e-4)) {
                    std::fprintf(stderr, "a traced point off the surface: |f - iso| = %g\n", d);
                    std::abort();
                }
            }
        }
    }
    return 0;
}
