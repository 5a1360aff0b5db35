// `smarticles render MODEL.json [-o out.svg] [--png out.png] [--pdf out.pdf]
// [--features out.json] [--threads N] [--seed S] [--res R] [--lod L] [--hidden] [--rough]
// [--max-evals N] [--time-limit S] [--max-memory MiB] [--page SIZE] [--margin MM]
// [--background [COLOUR]] [--dpi N] [--transparent]`: the whole system,
// automatic mode (§3.3). These flags are the contract other tools call
// (docs/cli.md).
//
// The order is the guarantee: every output is checked, the model read and
// the run's memory estimated before the work; the outputs are written only
// after it, all or none (OutputFiles).

#include "cli/commands.hpp"

#include "cli/interrupt.hpp"
#include "cli/numbers.hpp"
#include "cli/output_files.hpp"
#include "cli/resources.hpp"
#include "cli/terminal.hpp"

#include "engine/features_json.hpp"
#include "field/evaluator.hpp"
#include "engine/manager.hpp"
#include "render/writers.hpp"
#include "style/style.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <memory>
#include <optional>

namespace smarticles::cli {

namespace {

struct RenderOptions {
    ModelInput input;
    std::string svg, features, png, pdf;
    int threads = 0;
    std::uint64_t seed = 1;
    int resolution = 20;
    int lod = 5;
    bool hidden = false;
    bool rough = false;
    std::string style = "outline";  // a preset or a style file (docs/styles.md)
    // The page and the pictures (docs/svg-layers.md).
    std::optional<render::PageSize> page;
    double margin_mm = 10.0;
    std::optional<std::string> background;  // "#rrggbb" with --background
    int dpi = 96;
    bool transparent = false;
    std::uint64_t max_evals = 0;
    double time_limit = 0.0;
    std::uint64_t max_memory_mib = default_memory_limit();
};

std::string signal_name(int sig) { return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : fmt::format("signal {}", sig); }

std::string stop_cause(const engine::RunResult& r, const RenderOptions& o, int sig) {
    if (r.stop_reason == "max_evals") return fmt::format("the budget of --max-evals {} field evaluations was reached", o.max_evals);
    if (r.stop_reason == "time_limit") return fmt::format("the --time-limit of {} s was reached", o.time_limit);
    if (sig != 0) return "interrupted by " + signal_name(sig);
    return "stopped";
}

// Why the drawing is empty, or "" when it is not: no surface, nothing
// traced, the lines out of the camera's view, or all of them hidden.
std::string explain_empty(const render::Drawing& drawing, const engine::RunResult& r, const field::Model& model,
                          const field::Field& field, const RenderOptions& o, int sig) {
    for (const render::Layer& l : drawing.layers)
        if (l.id != render::layer_name(render::LayerId::hidden) && l.id != render::layer_name(render::LayerId::rough) &&
            !l.empty())
            return "";
    const field::Camera& c = model.camera;
    if (!c.orthographic) {
        field::Evaluator ev(field);
        if (const double at_eye = ev.value(c.eye); at_eye > model.iso)
            return fmt::format("the drawing is empty: the camera is inside the surface (the field at camera.eye is {:.6g}, "
                               "above iso {}); move camera.eye out of the model",
                               at_eye, model.iso);
    }
    std::size_t traced = 0, points = 0, in_view = 0, visible = 0;
    const render::Projection projection(model.camera);
    for (const engine::OutputLine& l : r.lines) {
        if (l.line.stage != blackboard::Stage::traced) continue;
        ++traced;
        for (std::size_t i = 0; i < l.line.points.size(); ++i) {
            ++points;
            const auto px = projection.project(l.line.points[i]);
            const bool inside = px && px->x >= 0.0 && px->x <= c.width && px->y >= 0.0 && px->y <= c.height;
            in_view += inside;
            visible += inside && l.visible[i];
        }
    }
    if (traced == 0) {
        if (r.partial)
            return fmt::format("the drawing is empty: the run stopped ({}) before any line was traced", stop_cause(r, o, sig));
        if (r.stats.voxels == 0)
            return fmt::format("the drawing is empty: no surface at iso {} was found (the polygonisation at --res {} met "
                               "no voxel where the field crosses iso; a surface thinner than a voxel needs a higher --res)",
                               model.iso, o.resolution);
        return fmt::format("the drawing is empty: no feature line was found on the surface at iso {} ({} voxels at --res {})",
                           model.iso, r.stats.voxels, o.resolution);
    }
    if (in_view == 0)
        return fmt::format("the drawing is empty: the surface is out of the camera's view (none of the {} points of the {} "
                           "traced lines projects into the {}x{} image; see camera.eye, camera.target and camera.fov_deg)",
                           points, traced, c.width, c.height);
    if (visible == 0)
        return fmt::format("the drawing is empty: every point of the {} traced lines in view is hidden by the surface "
                           "(is the camera inside the model?){}",
                           traced, o.hidden ? "" : "; --hidden draws hidden parts dashed");
    return fmt::format("the drawing is empty: the {} traced lines in view have no visible piece of two points or more",
                       traced);
}

// The drawing of a run: its lines, strokes and shading on the page the
// flags ask for. Every output (SVG, PNG, PDF) renders this one Drawing.
render::Drawing make_render_drawing(const field::Camera& camera, const engine::RunResult& r, const RenderOptions& o,
                                    const style::Style& look) {
    std::vector<render::LineInput> lines;
    for (const auto& l : r.lines) lines.push_back({&l.line, &l.visible});
    render::DrawingOptions dopt;
    dopt.hidden = o.hidden;
    dopt.rough = o.rough;
    render::DrawingStyle style = style::drawing_style(look);
    if (o.background) style.background = *o.background;
    render::Drawing drawing = render::make_drawing(camera, lines, r.strokes, r.shading, dopt, style);
    if (o.page) render::fit_page(drawing, *o.page, o.margin_mm);
    if (o.background) drawing.background = style.background;
    return drawing;
}

int run_render(const RenderOptions& o) {
    if (o.svg.empty() && o.png.empty() && o.pdf.empty() && o.features.empty())
        throw InputError("render: nothing to write: give -o FILE.svg, --png FILE.png, --pdf FILE.pdf or --features "
                         "FILE.json (- for stdout)");
    if (o.page && 2.0 * o.margin_mm >= std::min(o.page->width_mm, o.page->height_mm))
        throw InputError(fmt::format("--margin {}: expected less than half the page's smaller side ({} mm for --page "
                                     "{}x{}mm)",
                                     o.margin_mm, 0.5 * std::min(o.page->width_mm, o.page->height_mm), o.page->width_mm,
                                     o.page->height_mm));
    // Before the work: every output path, the model, the resources.
    OutputFiles outputs;
    const std::string& model_path = o.input.path;
    const std::size_t no_output = static_cast<std::size_t>(-1);
    const std::size_t svg_out = o.svg.empty() ? no_output : outputs.add("-o", o.svg, model_path, {".svg"});
    const std::size_t png_out = o.png.empty() ? no_output : outputs.add("--png", o.png, model_path, {".png"});
    const std::size_t pdf_out = o.pdf.empty() ? no_output : outputs.add("--pdf", o.pdf, model_path, {".pdf"});
    const std::size_t json_out = o.features.empty() ? no_output : outputs.add("--features", o.features, model_path, {".json"});

    style::Style look;
    try {
        look = style::load_style(o.style);
    } catch (const style::StyleError& e) {
        throw InputError(std::string("--style ") + e.what());
    }
    const field::LoadResult loaded = load_model(o.input);
    const field::Model& model = loaded.model;
    if (png_out != no_output) {
        // The PNG's size is known before the work: the page at --dpi.
        render::Drawing page;
        page.width = model.camera.width;
        page.height = model.camera.height;
        if (o.page) render::fit_page(page, *o.page, o.margin_mm);
        if (const std::string why = render::png_limits(page, o.dpi); !why.empty())
            throw InputError(fmt::format("--dpi {}: {}; lower --dpi or use a smaller --page", o.dpi, why));
    }
    const auto threads = limit_threads(o.threads);
    const field::Field f(model);
    if (f.bounds().empty())
        throw InputError(o.input.display_name() + ": the model has no surface (its field is never positive)");
    // Without a limit, only -v shows the estimate: the bound is enough.
    const ResourceEstimate need = o.max_memory_mib > 0
                                      ? estimate_run(f, model.tree.nodes.size(), o.resolution, o.max_memory_mib << 20)
                                      : bound_run(f, model.tree.nodes.size(), o.resolution);
    spdlog::debug("estimate: {}{} voxels, {} at --res {}", need.whole_grid ? "at most " : "", need.voxels,
                  format_bytes(need.bytes), o.resolution);
    if (o.max_memory_mib > 0 && need.bytes > (o.max_memory_mib << 20))
        throw InputError(fmt::format("render: --res {} needs about {} ({} blackboard voxels, {} BlobTree nodes), more "
                                     "than the limit of {} MiB: lower --res or raise --max-memory",
                                     o.resolution, format_bytes(need.bytes), need.voxels, model.tree.nodes.size(),
                                     o.max_memory_mib));

    engine::EngineOptions eo;
    eo.resolution = o.resolution;
    eo.lod = o.lod;
    eo.seed = o.seed;
    eo.max_evals = o.max_evals;
    eo.time_limit = o.time_limit;
    eo.illustration = look.illustration;
    // Shading fades into the page's colour.
    if (o.background) eo.illustration.shading.background = style::rgb(*o.background);
    const InterruptScope interrupts;  // over the run and the writes
    eo.stop = &InterruptScope::stop_flag();
    Terminal& term = Terminal::instance();
    eo.progress = [&](double fraction, const std::string& stage) {
        term.progress(fraction, stage);
        return true;
    };
    engine::RunResult r;
    try {
        r = engine::run(model, f, eo);
    } catch (const engine::IllustrationError& e) {
        term.end_progress();
        throw InputError("--style " + o.style + ": " + e.what());
    } catch (const std::invalid_argument& e) {
        term.end_progress();
        throw InputError(std::string("render: ") + e.what());
    } catch (const std::length_error& e) {
        term.end_progress();
        throw InputError(fmt::format("render: {} (lower --res)", e.what()));
    }
    term.end_progress();
    const int sig = InterruptScope::signal_caught();
    const auto t_outputs = std::chrono::steady_clock::now();

    const render::Drawing drawing = make_render_drawing(model.camera, r, o, look);
    if (svg_out != no_output) outputs.set(svg_out, render::svg(drawing));
    if (png_out != no_output) outputs.set(png_out, render::png(drawing, {o.dpi, o.transparent}));
    if (pdf_out != no_output) outputs.set(pdf_out, render::pdf(drawing));
    if (json_out != no_output) outputs.set(json_out, engine::features_json(model, r));

    std::size_t traced = 0;
    for (const auto& l : r.lines) traced += l.line.stage == blackboard::Stage::traced;
    if (r.partial)
        spdlog::warn("the run stopped early ({}): the outputs hold the {} lines traced until then{}", stop_cause(r, o, sig),
                     traced, json_out != no_output ? ", marked \"partial\": true in features.json" : "");
    if (const std::string why = explain_empty(drawing, r, model, f, o, sig); !why.empty()) spdlog::warn("{}", why);

    outputs.commit();
    spdlog::debug("outputs: drawn and written in {:.3f} s",
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t_outputs).count());

    std::string names;
    for (std::size_t i = 0; i < outputs.size(); ++i)
        names += (i ? ", " : "") + (outputs.path(i) == "-" ? std::string("stdout") : outputs.path(i));
    spdlog::info("{}: {} traced lines ({} rough), {} strokes, {} smarticles, {} steps, {} field evaluations, {:.3f} s, threads: {}{}",
                 names, traced, r.lines.size() - traced, r.strokes.size(), r.stats.smarticles, r.stats.steps, r.stats.field_evals,
                 r.stats.wall_seconds, r.stats.threads, r.partial ? " (partial)" : "");
    std::string stages;
    for (std::size_t i = 0; i < engine::kRunStages; ++i)
        stages += fmt::format("{}{} {} evaluations, {:.3f} s", i ? "; " : "", engine::to_string(static_cast<engine::RunStage>(i)),
                              r.stats.stages[i].field_evals, r.stats.stages[i].seconds);
    spdlog::debug("stages: {}; points traced {}, kept {}", stages, r.stats.points_traced, r.stats.points_kept);
    return sig != 0 ? 128 + sig : 0;
}

}  // namespace

Action add_render_command(CLI::App& app) {
    auto o = std::make_shared<RenderOptions>();
    CLI::App* cmd = app.add_subcommand("render", "Trace the model's feature outlines, illustrate them in a --style and draw them (SVG, PNG, PDF, features.json)");
    add_model_options(*cmd, o->input);
    cmd->add_option("-o,--output", o->svg, "Output drawing (.svg), - for stdout")->type_name("FILE");
    cmd->add_option("--png", o->png, "Write the drawing as PNG, - for stdout")->type_name("FILE");
    cmd->add_option("--pdf", o->pdf, "Write the drawing as PDF (one page of the SVG's page size), - for stdout")
        ->type_name("FILE");
    cmd->add_option("--features", o->features, "Write the lines and strokes as data (features.json), - for stdout")->type_name("FILE");
    add_threads_option(*cmd, o->threads);
    add_whole_option(*cmd, "--seed", o->seed, 0, UINT64_MAX, "Random seed; the output depends on it, not on --threads");
    add_whole_option(*cmd, "--res", o->resolution, 1, 1024, "Blackboard voxels along the longest axis");
    add_whole_option(*cmd, "--lod", o->lod, 1, 10, "Level of detail, 1 (coarse) to 10 (fine)");
    cmd->add_flag("--hidden", o->hidden, "Draw hidden parts of lines as a dashed layer");
    cmd->add_flag("--rough", o->rough, "Draw the rough (polygon-processing) lines as a layer too");
    std::string presets;
    for (const std::string& p : style::preset_names()) presets += (presets.empty() ? "" : ", ") + p;
    cmd->add_option("--style", o->style,
                    "What the drawing holds and how it looks: a preset (" + presets +
                        ") or a style file (.json, docs/styles.md); default outline")
        ->type_name("NAME|FILE");
    cmd->add_option_function<std::string>(
           "--page",
           [o](const std::string& text) {
               o->page = render::parse_page(text);
               if (!o->page)
                   throw CLI::ValidationError("--page: expected A4, A3, A5, Letter or WxHmm (e.g. 210x297mm, 1 to 10000 "
                                              "mm), optionally with a landscape suffix (A4landscape), got " +
                                              Terminal::printable(text));
           },
           "Page size of the SVG and PDF (and PNG at --dpi): the drawing fitted into it, centred, within --margin "
           "(default: the image at 96 dpi)")
        ->type_name("SIZE");
    add_real_option(*cmd, "--margin", o->margin_mm, 0.0, 1000.0, "Margin on every side of the --page, in millimetres")
        ->type_name("MM");
    cmd->add_option_function<std::string>(
           "--background",
           [o](const std::string& text) {
               o->background = render::parse_colour(text.empty() ? "white" : text);
               if (!o->background)
                   throw CLI::ValidationError("--background: expected a colour #rrggbb, #rgb or a name (white, black, "
                                              "grey, red, green, blue, yellow, cyan, magenta, orange), got " +
                                              Terminal::printable(text));
           },
           "Paint the page under the drawing in this colour (#rrggbb, #rgb or a name); without the flag the SVG and "
           "PDF have no background, the PNG a white one")
        ->type_name("[COLOUR]")
        ->expected(0, 1)
        ->default_str("white");
    add_whole_option(*cmd, "--dpi", o->dpi, render::kMinDpi, render::kMaxDpi,
                     "PNG resolution: pixels per inch of the page (96: the camera's pixels)");
    cmd->add_flag("--transparent", o->transparent, "PNG without a background: alpha 0 outside the ink");
    add_whole_option(*cmd, "--max-evals", o->max_evals, 0, UINT64_MAX,
                     "Budget of field evaluations (0: none); a run over it stops and writes what it traced, marked partial");
    add_real_option(*cmd, "--time-limit", o->time_limit, 0.0, 1e9,
                    "Budget of wall-clock seconds (0: none); as --max-evals");
    add_whole_option(*cmd, "--max-memory", o->max_memory_mib, 0, UINT64_MAX >> 20,
                     "Refuse a run whose estimated peak memory exceeds this many MiB (0: no limit; default: 80 % of the "
                     "physical memory)");
    return [o] { return run_render(*o); };
}

}  // namespace smarticles::cli
