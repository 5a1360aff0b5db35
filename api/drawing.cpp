// Drawings of public results, through the render module.

#include "api/detail.hpp"

#include "render/writers.hpp"

namespace smarticles {

Drawing make_drawing(const Result& result, const DrawOptions& options) {
    const engine::RunResult r = api::to_engine(result);
    std::vector<render::LineInput> lines;
    lines.reserve(r.lines.size());
    for (const engine::OutputLine& l : r.lines) lines.push_back({&l.line, &l.visible});
    render::DrawingOptions ro;
    ro.hidden = options.hidden;
    ro.rough = options.rough;
    const render::Drawing d = render::make_drawing(api::to_field(result.camera), lines, ro);

    Drawing out;
    out.width = d.width;
    out.height = d.height;
    for (const render::Layer& l : d.layers) {
        DrawingLayer layer;
        layer.style = {l.id, l.style.width, l.style.colour, l.style.dashed};
        for (const auto& pl : l.polylines) {
            std::vector<Vec2> points;
            points.reserve(pl.size());
            for (const glm::dvec2& p : pl) points.push_back({p.x, p.y});
            layer.polylines.push_back(std::move(points));
        }
        out.layers.push_back(std::move(layer));
    }
    return out;
}

void draw(const Drawing& drawing, DrawingSink& sink) {
    sink.begin(drawing.width, drawing.height);
    for (const DrawingLayer& l : drawing.layers) {
        sink.begin_layer(l.style);
        for (const auto& pl : l.polylines) sink.polyline(pl);
        sink.end_layer();
    }
    sink.end();
}

std::string to_svg(const Drawing& drawing) { return render::svg(api::to_render(drawing)); }

void write_svg(const Drawing& drawing, const std::string& path) {
    try {
        render::write_svg(api::to_render(drawing), path);
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

void write_png(const Drawing& drawing, const std::string& path) {
    try {
        render::write_png(api::to_render(drawing), path);
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

std::string to_pdf(const Drawing& drawing) {
    try {
        return render::pdf(api::to_render(drawing));
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

void write_pdf(const Drawing& drawing, const std::string& path) {
    try {
        render::write_pdf(api::to_render(drawing), path);
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

}  // namespace smarticles
