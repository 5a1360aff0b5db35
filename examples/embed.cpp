// Embedding smarticles: a model from JSON text, traced on two threads of the
// caller's own task arena, the lines counted by kind, a progress callback,
// and the drawing written as SVG and the lines as features.json.
//
//   example_embed [out.svg [out.json]]

#include <smarticles/smarticles.hpp>

#include <tbb/task_arena.h>

#include <cstdio>
#include <map>
#include <string>

namespace {

// Two overlapping spheres: one crease where they meet, and an outline of
// two silhouette arcs, one per sphere, that end where they meet it.
constexpr const char* kModel = R"({
  "name": "two_spheres",
  "iso": 0.5,
  "root": { "op": "union", "children": [
    { "prim": "point", "center": [-0.5, 0, 0], "radius": 2 },
    { "prim": "point", "center": [0.5, 0, 0], "radius": 2 } ] },
  "camera": { "eye": [1.5, 1.5, 5], "target": [0, 0, 0] }
})";

}  // namespace

int main(int argc, char** argv) {
    try {
        const smarticles::Model model = smarticles::Model::parse(kModel);

        tbb::task_arena arena(2);  // the host's own pool: the run uses only its threads
        smarticles::RunOptions options;
        options.arena = &arena;
        options.seed = 7;
        double last = -1.0;
        bool forward = true;
        options.on_progress = [&](const smarticles::Progress& p) {
            forward = forward && p.fraction >= last;
            last = p.fraction;
            return true;  // false would stop the run, keeping what it traced
        };
        const smarticles::Result result = model.run(options);

        std::map<std::string, int> traced, closed;
        for (const smarticles::Line& l : result.lines) {
            if (l.stage != smarticles::Stage::traced) continue;
            ++traced[std::string(smarticles::to_string(l.kind))];
            closed[std::string(smarticles::to_string(l.kind))] += l.closed;
        }
        for (const auto& [kind, n] : traced) std::printf("%s: %d traced, %d closed\n", kind.c_str(), n, closed[kind]);
        std::printf("progress: %s, ended at %.0f %%\n", forward ? "forward only" : "went backwards", 100 * last);
        std::printf("%llu field evaluations, %llu smarticle steps, %d threads, %.3f s%s\n",
                    static_cast<unsigned long long>(result.stats.field_evals),
                    static_cast<unsigned long long>(result.stats.steps), result.stats.threads,
                    result.stats.wall_seconds, result.partial ? " (partial)" : "");

        if (argc > 1) smarticles::write_svg(smarticles::make_drawing(result), argv[1]);
        if (argc > 2) smarticles::write_features_json(result, argv[2]);
        return 0;
    } catch (const smarticles::Error& e) {
        std::fprintf(stderr, "example_embed: %s\n", e.what());
        return 2;
    }
}
