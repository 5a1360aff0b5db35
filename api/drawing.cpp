// Drawings of public results, through the render module.

#include "api/detail.hpp"

#include "render/writers.hpp"

#include <string_view>

namespace smarticles {

namespace {

Vec2 to_vec(const glm::dvec2& p) { return {p.x, p.y}; }
glm::dvec2 to_glm(const Vec2& p) { return {p.x, p.y}; }

template <class From, class To, class F>
std::vector<To> map(const std::vector<From>& from, F f) {
    std::vector<To> out;
    out.reserve(from.size());
    for (const From& x : from) out.push_back(f(x));
    return out;
}

std::vector<Vec2> to_public(const std::vector<glm::dvec2>& pl) { return map<glm::dvec2, Vec2>(pl, to_vec); }
std::vector<glm::dvec2> to_render(const std::vector<Vec2>& pl) { return map<Vec2, glm::dvec2>(pl, to_glm); }

render::LineCap cap_from(std::string_view s) {
    return s == "butt" ? render::LineCap::butt : s == "square" ? render::LineCap::square : render::LineCap::round;
}

render::LineJoin join_from(std::string_view s) {
    return s == "miter" ? render::LineJoin::miter : s == "bevel" ? render::LineJoin::bevel : render::LineJoin::round;
}

Drawing to_public(const render::Drawing& d) {
    Drawing out;
    out.width = d.width;
    out.height = d.height;
    out.page = {d.page.width_mm, d.page.height_mm, d.page.x, d.page.y, d.page.width, d.page.height};
    out.background = d.background.value_or("");
    for (const render::Layer& l : d.layers) {
        DrawingLayer layer;
        layer.style = {l.id,          l.style.width, l.style.colour, l.style.dashed, l.style.opacity,
                       std::string(render::to_string(l.style.cap)), std::string(render::to_string(l.style.join))};
        for (const auto& pl : l.polylines) layer.polylines.push_back(to_public(pl));
        layer.width_factors = l.width_factors;
        for (const render::StrokePath& s : l.strokes) {
            DrawingStroke stroke;
            for (const auto& run : s.runs) stroke.runs.push_back(to_public(run));
            for (const render::Bezier& b : s.curves)
                stroke.curves.push_back({to_vec(b[0]), to_vec(b[1]), to_vec(b[2]), to_vec(b[3])});
            layer.strokes.push_back(std::move(stroke));
        }
        for (const render::Dot& dot : l.dots) layer.dots.push_back({to_vec(dot.at), dot.radius});
        for (const render::Polygon& p : l.polygons) layer.polygons.push_back({to_public(p.points), p.fill});
        out.layers.push_back(std::move(layer));
    }
    return out;
}

// The public drawing as the render module's, everything it holds.
render::Drawing to_render(const Drawing& d) {
    render::Drawing out;
    out.width = d.width;
    out.height = d.height;
    out.page = {d.page.width_mm, d.page.height_mm, d.page.x, d.page.y, d.page.width, d.page.height};
    if (!d.background.empty()) out.background = d.background;
    for (const DrawingLayer& l : d.layers) {
        render::Layer layer;
        layer.id = l.style.id;
        layer.style = {l.style.stroke_width, l.style.colour, l.style.dashed, l.style.opacity, cap_from(l.style.linecap),
                       join_from(l.style.linejoin)};
        for (const auto& pl : l.polylines)
            if (pl.size() >= 2) layer.polylines.push_back(to_render(pl));
        layer.width_factors = l.width_factors;
        layer.width_factors.resize(std::min(layer.width_factors.size(), layer.polylines.size()));
        for (const DrawingStroke& s : l.strokes) {
            render::StrokePath stroke;
            for (const auto& run : s.runs)
                if (run.size() >= 2) stroke.runs.push_back(to_render(run));
            for (const auto& b : s.curves) stroke.curves.push_back({to_glm(b[0]), to_glm(b[1]), to_glm(b[2]), to_glm(b[3])});
            layer.strokes.push_back(std::move(stroke));
        }
        for (const DrawingDot& dot : l.dots) layer.dots.push_back({to_glm(dot.at), dot.radius});
        for (const DrawingPolygon& p : l.polygons) layer.polygons.push_back({to_render(p.points), p.fill});
        out.layers.push_back(std::move(layer));
    }
    return out;
}

}  // namespace

Drawing make_drawing(const Result& result, const DrawOptions& options) {
    const engine::RunResult r = api::to_engine(result);
    std::vector<render::LineInput> lines;
    lines.reserve(r.lines.size());
    for (const engine::OutputLine& l : r.lines) lines.push_back({&l.line, &l.visible});
    render::DrawingOptions ro;
    ro.hidden = options.hidden;
    ro.rough = options.rough;
    const render::DrawingStyle look =
        options.style != nullptr ? style::drawing_style(options.style->impl().style) : render::DrawingStyle{};
    return to_public(render::make_drawing(api::to_field(result.camera), lines, r.strokes, r.shading, ro, look));
}

void fit_page(Drawing& drawing, const std::string& page, double margin_mm) {
    const auto size = render::parse_page(page);
    if (!size)
        throw Error(Error::Kind::options, "page \"" + page +
                                              "\": expected A4, A3, A5, Letter or WxHmm (e.g. 210x297mm, 1 to 10000 "
                                              "mm), optionally with a landscape suffix");
    if (!(margin_mm >= 0.0) || 2.0 * margin_mm >= std::min(size->width_mm, size->height_mm))
        throw Error(Error::Kind::options, "margin " + std::to_string(margin_mm) +
                                              " mm: expected from 0 to less than half the page's smaller side");
    if (drawing.width < 1 || drawing.height < 1)
        throw Error(Error::Kind::options, "the drawing has no size (" + std::to_string(drawing.width) + "x" +
                                              std::to_string(drawing.height) + " pixels)");
    render::Drawing d;
    d.width = drawing.width;
    d.height = drawing.height;
    render::fit_page(d, *size, margin_mm);
    drawing.page = {d.page.width_mm, d.page.height_mm, d.page.x, d.page.y, d.page.width, d.page.height};
}

void draw(const Drawing& drawing, DrawingSink& sink) {
    sink.begin(drawing.width, drawing.height);
    for (const DrawingLayer& l : drawing.layers) {
        sink.begin_layer(l.style);
        for (const DrawingPolygon& p : l.polygons) sink.polygon(p);
        for (const auto& pl : l.polylines) sink.polyline(pl);
        for (const DrawingStroke& s : l.strokes) sink.stroke(s);
        for (const DrawingDot& dot : l.dots) sink.dot(dot);
        sink.end_layer();
    }
    sink.end();
}

std::string to_svg(const Drawing& drawing) { return render::svg(to_render(drawing)); }

void write_svg(const Drawing& drawing, const std::string& path) {
    try {
        render::write_svg(to_render(drawing), path);
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

std::string to_png(const Drawing& drawing, const PngOptions& options) {
    const render::Drawing d = to_render(drawing);
    if (const std::string why = render::png_limits(d, options.dpi); !why.empty())
        throw Error(Error::Kind::options, "PNG at " + std::to_string(options.dpi) + " dpi: " + why);
    try {
        return render::png(d, {options.dpi, options.transparent});
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

void write_png(const Drawing& drawing, const std::string& path, const PngOptions& options) {
    const render::Drawing d = to_render(drawing);
    if (const std::string why = render::png_limits(d, options.dpi); !why.empty())
        throw Error(Error::Kind::options, path + ": PNG at " + std::to_string(options.dpi) + " dpi: " + why);
    try {
        render::write_png(d, path, {options.dpi, options.transparent});
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

void write_png(const Drawing& drawing, const std::string& path) { write_png(drawing, path, PngOptions{}); }

std::string to_pdf(const Drawing& drawing) {
    try {
        return render::pdf(to_render(drawing));
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

void write_pdf(const Drawing& drawing, const std::string& path) {
    try {
        render::write_pdf(to_render(drawing), path);
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

}  // namespace smarticles
