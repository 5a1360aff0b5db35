// `smarticles render MODEL.json -o out.svg [--features out.json] [--png
// out.png] [--threads N] [--seed S] [--res R] [--lod L] [--quiet]
// [--hidden]`: the whole system, automatic mode (§3.3). These flags are the
// contract other tools call.

#include "cli/commands.hpp"

#include "engine/features_json.hpp"
#include "engine/manager.hpp"
#include "render/writers.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>

namespace smarticles::cli {

namespace {

struct RenderOptions {
    ModelInput input;
    std::string svg, features, png;
    int threads = 0;
    std::uint64_t seed = 1;
    int resolution = 20;
    int lod = 5;
    bool quiet = false;
    bool hidden = false;
    bool rough = false;
};

// A progress bar on stderr, only when stderr is a terminal.
class ProgressBar {
public:
    explicit ProgressBar(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO)) {}
    ~ProgressBar() {
        if (enabled_ && drawn_) std::cerr << "\r\033[K" << std::flush;
    }
    void operator()(double f, const std::string& stage) {
        if (!enabled_) return;
        constexpr int kWidth = 30;
        const int n = static_cast<int>(f * kWidth + 0.5);
        std::cerr << "\r[" << std::string(n, '#') << std::string(kWidth - n, ' ') << "] " << static_cast<int>(100 * f)
                  << "% " << stage << "\033[K" << std::flush;
        drawn_ = true;
    }

private:
    bool enabled_;
    bool drawn_ = false;
};

void check_extension(const std::string& path, const char* ext, const char* flag) {
    if (!path.empty() && std::filesystem::path(path).extension() != ext)
        throw InputError(std::string(flag) + ": expected a " + ext + " file name, got " + path);
}

int run_render(const RenderOptions& o) {
    check_extension(o.svg, ".svg", "-o");
    check_extension(o.png, ".png", "--png");
    check_extension(o.features, ".json", "--features");
    const field::LoadResult loaded = load_model(o.input);
    const auto threads = limit_threads(o.threads);
    const field::Field f(loaded.model);
    if (f.bounds().empty()) throw InputError(o.input.path + ": the model has no surface (its field is never positive)");
    engine::EngineOptions eo;
    eo.resolution = o.resolution;
    eo.lod = o.lod;
    eo.seed = o.seed;
    ProgressBar bar(!o.quiet);
    eo.progress = [&](double fr, const std::string& stage) {
        bar(fr, stage);
        return true;
    };
    const engine::RunResult r = engine::run(loaded.model, f, eo);

    std::vector<render::LineInput> lines;
    for (const auto& l : r.lines) lines.push_back({&l.line, &l.visible});
    render::DrawingOptions dopt;
    dopt.hidden = o.hidden;
    dopt.rough = o.rough;
    const render::Drawing drawing = render::make_drawing(loaded.model.camera, lines, dopt);
    try {
        render::write_svg(drawing, o.svg);
        if (!o.png.empty()) render::write_png(drawing, o.png);
        if (!o.features.empty()) engine::write_features_json(o.features, loaded.model, r);
    } catch (const std::runtime_error& e) {
        throw InputError(e.what());
    }
    std::size_t traced = 0;
    for (const auto& l : r.lines) traced += l.line.stage == blackboard::Stage::traced;
    if (!o.quiet)
        spdlog::info("{}: {} traced lines ({} rough), {} smarticles, {} steps, {} field evaluations, {:.3f} s, threads: {}",
                     o.svg, traced, r.lines.size() - traced, r.stats.smarticles, r.stats.steps, r.stats.field_evals,
                     r.stats.wall_seconds, r.stats.threads);
    return 0;
}

}  // namespace

Action add_render_command(CLI::App& app) {
    auto o = std::make_shared<RenderOptions>();
    CLI::App* cmd = app.add_subcommand("render", "Trace the model's feature outlines and draw them (SVG, PNG, features.json)");
    add_model_options(*cmd, o->input);
    cmd->add_option("-o,--output", o->svg, "Output drawing (.svg)")->required();
    cmd->add_option("--features", o->features, "Also write the lines as data (features.json)");
    cmd->add_option("--png", o->png, "Also write the drawing as PNG");
    add_threads_option(*cmd, o->threads);
    cmd->add_option("--seed", o->seed, "Random seed; the output depends on it, not on --threads")->capture_default_str();
    cmd->add_option("--res", o->resolution, "Blackboard voxels along the longest axis")->capture_default_str()->check(CLI::Range(1, 1024));
    cmd->add_option("--lod", o->lod, "Level of detail, 1 (coarse) to 10 (fine)")->capture_default_str()->check(CLI::Range(1, 10));
    cmd->add_flag("--quiet", o->quiet, "No progress bar and no summary");
    cmd->add_flag("--hidden", o->hidden, "Draw hidden parts of lines as a dashed layer");
    cmd->add_flag("--rough", o->rough, "Draw the rough (polygon-processing) lines as a layer too");
    return [o] { return run_render(*o); };
}

}  // namespace smarticles::cli
