// Embedding smarticles: a model from JSON text, traced on two threads, the
// lines counted by kind and drawn to SVG.
//
//   example_embed [out.svg]

#include <smarticles/smarticles.hpp>

#include <tbb/task_arena.h>

#include <cstdio>
#include <exception>
#include <map>
#include <string>

namespace {

// Two overlapping spheres: one crease where they meet, and an outline of
// two silhouette arcs.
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
    using namespace smarticles;
    try {
        const field::LoadResult loaded = field::parse_model(kModel);
        const field::Field field(loaded.model);

        engine::EngineOptions options;
        options.seed = 7;
        engine::RunResult result;
        tbb::task_arena arena(2);
        arena.execute([&] { result = engine::run(loaded.model, field, options); });

        std::map<std::string, int> traced, closed;
        for (const engine::OutputLine& l : result.lines) {
            if (l.line.stage != blackboard::Stage::traced) continue;
            ++traced[std::string(blackboard::to_string(l.line.kind))];
            closed[std::string(blackboard::to_string(l.line.kind))] += l.line.closed;
        }
        for (const auto& [kind, n] : traced) std::printf("%s: %d traced, %d closed\n", kind.c_str(), n, closed[kind]);
        std::printf("%llu field evaluations, %llu smarticle steps, %.3f s\n",
                    static_cast<unsigned long long>(result.stats.field_evals),
                    static_cast<unsigned long long>(result.stats.steps), result.stats.wall_seconds);

        if (argc > 1) {
            std::vector<render::LineInput> lines;
            for (const engine::OutputLine& l : result.lines) lines.push_back({&l.line, &l.visible});
            render::write_svg(render::make_drawing(loaded.model.camera, lines, {}), argv[1]);
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "example_embed: %s\n", e.what());
        return 1;
    }
}
