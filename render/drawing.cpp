#include "render/drawing.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace smarticles::render {

Projection::Projection(const field::Camera& camera) : cam_(camera) {
    forward_ = glm::normalize(camera.target - camera.eye);
    right_ = glm::normalize(glm::cross(forward_, camera.up));
    up_ = glm::cross(right_, forward_);
    focal_ = 0.5 * camera.height / std::tan(0.5 * glm::radians(camera.fov_deg));
}

std::optional<glm::dvec2> Projection::project(const glm::dvec3& p) const {
    const glm::dvec3 d = p - cam_.eye;
    const double x = glm::dot(d, right_), y = glm::dot(d, up_), z = glm::dot(d, forward_);
    if (cam_.orthographic) {
        const double s = cam_.height / cam_.ortho_height;
        return glm::dvec2(0.5 * cam_.width + s * x, 0.5 * cam_.height - s * y);
    }
    if (z <= 1e-9) return std::nullopt;
    return glm::dvec2(0.5 * cam_.width + focal_ * x / z, 0.5 * cam_.height - focal_ * y / z);
}

double Projection::depth(const glm::dvec3& p) const { return glm::dot(p - cam_.eye, forward_); }

std::string_view layer_name(LayerId id) {
    switch (id) {
    case LayerId::silhouettes: return "1-silhouettes";
    case LayerId::creases: return "2-creases";
    case LayerId::curvature: return "3-curvature";
    case LayerId::strokes: return "4-strokes";
    case LayerId::stipples: return "5-stipples";
    case LayerId::shading: return "6-shading";
    case LayerId::hidden: return "7-hidden";
    case LayerId::rough: return "8-rough";
    }
    return "?";
}

std::string_view to_string(LineCap cap) {
    switch (cap) {
    case LineCap::butt: return "butt";
    case LineCap::round: return "round";
    case LineCap::square: return "square";
    }
    return "round";
}

std::string_view to_string(LineJoin join) {
    switch (join) {
    case LineJoin::miter: return "miter";
    case LineJoin::round: return "round";
    case LineJoin::bevel: return "bevel";
    }
    return "round";
}

Page page_of(const Drawing& d) {
    if (d.page.width_mm > 0.0 && d.page.height_mm > 0.0 && d.page.width > 0.0 && d.page.height > 0.0) return d.page;
    Page p;
    p.width_mm = d.width * kMillimetresPerPixel;
    p.height_mm = d.height * kMillimetresPerPixel;
    p.width = d.width;
    p.height = d.height;
    return p;
}

namespace {

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

bool parse_number(std::string_view s, double& v) {
    if (s.empty()) return false;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(v);
}

}  // namespace

std::optional<PageSize> parse_page(std::string_view text) {
    std::string s = lower(text);
    bool landscape = false;
    for (const char* suffix : {" landscape", "-landscape", ":landscape", "landscape"}) {
        const std::string_view sv(suffix);
        if (s.size() > sv.size() && s.compare(s.size() - sv.size(), sv.size(), sv) == 0) {
            s.resize(s.size() - sv.size());
            landscape = true;
            break;
        }
    }
    std::optional<PageSize> size;
    if (s == "a4") size = PageSize{210.0, 297.0};
    else if (s == "a3") size = PageSize{297.0, 420.0};
    else if (s == "a5") size = PageSize{148.0, 210.0};
    else if (s == "letter") size = PageSize{215.9, 279.4};
    else if (s.size() > 2 && s.compare(s.size() - 2, 2, "mm") == 0) {
        const std::string_view body = std::string_view(s).substr(0, s.size() - 2);
        const std::size_t x = body.find('x');
        double w = 0.0, h = 0.0;
        if (x != std::string_view::npos && parse_number(body.substr(0, x), w) && parse_number(body.substr(x + 1), h) &&
            w >= 1.0 && h >= 1.0 && w <= 10000.0 && h <= 10000.0)
            size = PageSize{w, h};
    }
    if (size && landscape) {
        // Landscape: the longer side across.
        const double a = std::max(size->width_mm, size->height_mm), b = std::min(size->width_mm, size->height_mm);
        size = PageSize{a, b};
    }
    return size;
}

std::optional<std::string> parse_colour(std::string_view text) {
    static constexpr std::pair<std::string_view, std::string_view> kNames[] = {
        {"white", "#ffffff"}, {"black", "#000000"}, {"grey", "#808080"},  {"gray", "#808080"},
        {"red", "#ff0000"},   {"green", "#008000"}, {"blue", "#0000ff"},  {"yellow", "#ffff00"},
        {"cyan", "#00ffff"},  {"magenta", "#ff00ff"}, {"orange", "#ffa500"}};
    const std::string s = lower(text);
    for (const auto& [name, hex] : kNames)
        if (s == name) return std::string(hex);
    if ((s.size() != 7 && s.size() != 4) || s[0] != '#') return std::nullopt;
    for (std::size_t i = 1; i < s.size(); ++i)
        if (!std::isxdigit(static_cast<unsigned char>(s[i]))) return std::nullopt;
    if (s.size() == 7) return s;
    return std::string{'#', s[1], s[1], s[2], s[2], s[3], s[3]};
}

void fit_page(Drawing& d, const PageSize& size, double margin_mm) {
    const double margin = std::clamp(margin_mm, 0.0, 0.5 * std::min(size.width_mm, size.height_mm) - 0.5);
    const double room_w = size.width_mm - 2.0 * margin, room_h = size.height_mm - 2.0 * margin;
    const double mm_per_px = std::min(room_w / d.width, room_h / d.height);
    Page p;
    p.width_mm = size.width_mm;
    p.height_mm = size.height_mm;
    p.width = size.width_mm / mm_per_px;
    p.height = size.height_mm / mm_per_px;
    p.x = -0.5 * (p.width - d.width);
    p.y = -0.5 * (p.height - d.height);
    d.page = p;
}

DrawingStyle::DrawingStyle() {
    (*this)[LayerId::silhouettes] = {2.6, "#000000", false, 1.0, LineCap::round, LineJoin::round};
    (*this)[LayerId::creases] = {2.0, "#000000", false, 1.0, LineCap::round, LineJoin::round};
    (*this)[LayerId::curvature] = {1.2, "#303030", false, 1.0, LineCap::round, LineJoin::round};
    (*this)[LayerId::strokes] = {0.9, "#202020", false, 1.0, LineCap::round, LineJoin::round};
    (*this)[LayerId::stipples] = {0.0, "#000000", false, 1.0, LineCap::round, LineJoin::round};
    (*this)[LayerId::shading] = {0.0, "#000000", false, 1.0, LineCap::round, LineJoin::round};
    (*this)[LayerId::hidden] = {0.8, "#808080", true, 1.0, LineCap::round, LineJoin::round};
    (*this)[LayerId::rough] = {0.8, "#c04040", false, 1.0, LineCap::round, LineJoin::round};
}

std::vector<glm::dvec2> clean_polyline(const std::vector<glm::dvec2>& points) {
    std::vector<glm::dvec2> out;
    out.reserve(points.size());
    for (const glm::dvec2& p : points) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
        if (out.empty() || glm::distance(out.back(), p) >= kMinSegment) out.push_back(p);
    }
    // The last point is the line's end: a short last segment moves the
    // last kept point there instead of being dropped.
    if (!points.empty() && out.size() >= 2 && out.back() != points.back() && std::isfinite(points.back().x) &&
        std::isfinite(points.back().y))
        out.back() = points.back();
    double length = 0.0;
    for (std::size_t i = 1; i < out.size(); ++i) length += glm::distance(out[i - 1], out[i]);
    if (out.size() < 2 || length < kMinPolyline) out.clear();
    return out;
}

std::array<glm::dvec3, 4> curved_stroke(const glm::dvec3& g0, const glm::dvec3& g1, const glm::dvec3& normal,
                                        double curvature, double scalar) {
    const double chord = glm::distance(g0, g1);
    const double scl = chord * scalar;
    // The bulge (1.5 |d|) at most a quarter of the chord: past that, on a
    // part thinner than the stroke is long (a stalk, a spoke), the curve
    // would loop round it instead of bending with it.
    const double bend = std::clamp(scl * curvature, -chord / 6.0, chord / 6.0);
    const glm::dvec3 d = normal * bend;
    // Eqs 2.8, 2.10, 2.11, 2.9 with ∇f read as the outward normal: the ends
    // sink below the inner control points, as a sphere's surface falls away
    // from its tangent line ...
    const std::array<glm::dvec3, 4> c = {g0 - d, g0 + d, g1 + d, g1 - d};
    // ... and the curve is moved by d to start at g0 and end at g1.
    return {c[0] + d, c[1] + d, c[2] + d, c[3] + d};
}

namespace {

LayerId layer_of(blackboard::FeatureKind k) {
    switch (k) {
    case blackboard::FeatureKind::curvature: return LayerId::curvature;
    case blackboard::FeatureKind::crease: return LayerId::creases;
    default: return LayerId::silhouettes;
    }
}

class Builder {
public:
    Builder(const field::Camera& camera, const DrawingStyle& style)
        : proj_(camera), style_(style), scale_(camera.height / 800.0) {
        d_.width = camera.width;
        d_.height = camera.height;
        for (const LayerId id : kDocumentOrder) {
            Layer l;
            l.id = std::string(layer_name(id));
            l.style = style[id];
            l.style.width *= scale_;
            d_.layers.push_back(std::move(l));
        }
        for (std::size_t i = 0; i < kLayers; ++i) index_[static_cast<std::size_t>(kDocumentOrder[i])] = i;
    }

    Layer& layer(LayerId id) { return d_.layers[index_[static_cast<std::size_t>(id)]]; }

    void add_line(const LineInput& in, const DrawingOptions& o) {
        const blackboard::FeatureLine& l = *in.line;
        const bool rough = l.stage == blackboard::Stage::rough;
        if (rough && !o.rough) return;
        const std::size_t n = l.points.size();
        if (n < 2) return;
        // Runs of equal visibility; a closed line wraps around.
        const std::size_t segments = l.closed ? n : n - 1;
        std::vector<glm::dvec2> run;
        double depth = 0.0;
        std::optional<LayerId> run_layer;
        auto flush = [&] {
            if (run_layer) add_polyline(*run_layer, run, depth / static_cast<double>(run.size()));
            run.clear();
            depth = 0.0;
        };
        for (std::size_t s = 0; s < segments; ++s) {
            const std::size_t a = s, b = (s + 1) % n;
            const bool visible = (*in.visible)[a] && (*in.visible)[b];
            std::optional<LayerId> layer;
            if (rough) {
                if (visible || o.hidden) layer = LayerId::rough;
            } else if (visible) {
                layer = layer_of(l.kind);
            } else if (o.hidden) {
                layer = LayerId::hidden;
            }
            const auto pa = proj_.project(l.points[a]), pb = proj_.project(l.points[b]);
            if (!pa || !pb) layer.reset();
            if (layer != run_layer) {
                flush();
                run_layer = layer;
            }
            if (!layer) continue;
            if (run.empty()) {
                run.push_back(*pa);
                depth += proj_.depth(l.points[a]);
            }
            run.push_back(*pb);
            depth += proj_.depth(l.points[b]);
        }
        flush();
    }

    void add_stroke(const blackboard::Stroke& s) {
        const std::size_t n = s.points.size();
        auto shown = [&](std::size_t i) { return i < s.visible.size() && s.visible[i]; };
        if (s.style == blackboard::StrokeStyle::dotted || s.style == blackboard::StrokeStyle::stipple) {
            const bool stipple = s.style == blackboard::StrokeStyle::stipple;
            Layer& l = layer(stipple ? LayerId::stipples : LayerId::strokes);
            const double r = (stipple ? style_.stipple_radius : style_.dot_radius) * scale_;
            for (std::size_t i = 0; i < n; ++i) {
                if (!shown(i)) continue;
                const auto p = proj_.project(s.points[i]);
                if (!p) continue;
                // A repeated dot is one dot.
                if (!l.dots.empty() && glm::distance(l.dots.back().at, *p) < kMinSegment) continue;
                l.dots.push_back({*p, r});
            }
            return;
        }
        // Visible runs: maximal ranges of visible points in front of the eye.
        StrokePath path;
        std::size_t i = 0;
        while (i < n) {
            while (i < n && !(shown(i) && proj_.project(s.points[i]))) ++i;
            const std::size_t first = i;
            while (i < n && shown(i) && proj_.project(s.points[i])) ++i;
            if (i - first < 2) continue;
            if (s.style == blackboard::StrokeStyle::curved) {
                add_curve(path, s, first, i - 1);
            } else {
                std::vector<glm::dvec2> run;
                for (std::size_t k = first; k < i; ++k) run.push_back(*proj_.project(s.points[k]));
                if (auto clean = clean_polyline(run); !clean.empty()) path.runs.push_back(std::move(clean));
            }
        }
        if (!path.runs.empty() || !path.curves.empty()) layer(LayerId::strokes).strokes.push_back(std::move(path));
    }

    void add_triangle(const blackboard::ShadedTriangle& t) {
        Polygon poly;
        for (const glm::dvec3& c : t.corners) {
            const auto p = proj_.project(c);
            if (!p) return;
            poly.points.push_back(*p);
        }
        const glm::dvec3 mean = (t.colours[0] + t.colours[1] + t.colours[2]) / 3.0;
        poly.fill = hex(mean);
        layer(LayerId::shading).polygons.push_back(std::move(poly));
    }

    Drawing finish() {
        if (style_.width_by_depth) weigh_by_depth();
        return std::move(d_);
    }

private:
    void add_polyline(LayerId id, const std::vector<glm::dvec2>& run, double depth) {
        auto clean = clean_polyline(run);
        if (clean.empty()) return;
        layer(id).polylines.push_back(std::move(clean));
        if (id == LayerId::silhouettes || id == LayerId::creases) depths_[id == LayerId::creases].push_back(depth);
    }

    void add_curve(StrokePath& path, const blackboard::Stroke& s, std::size_t first, std::size_t last) {
        const std::size_t mid = (first + last) / 2;
        glm::dvec3 normal = mid < s.normals.size() ? s.normals[mid] : glm::dvec3(0.0);
        if (const double len = glm::length(normal); len > 0.0 && std::isfinite(len)) normal /= len;
        else normal = glm::dvec3(0.0);
        const auto c = curved_stroke(s.points[first], s.points[last], normal, s.curvature, style_.curve_scalar);
        Bezier b;
        for (std::size_t k = 0; k < 4; ++k) {
            const auto p = proj_.project(c[k]);
            if (!p) return;
            b[k] = *p;
        }
        // Sub-pixel curves are left out, as sub-pixel polylines are.
        const double hull = glm::distance(b[0], b[1]) + glm::distance(b[1], b[2]) + glm::distance(b[2], b[3]);
        if (hull < kMinPolyline) return;
        path.curves.push_back(b);
    }

    // Silhouettes and creases: each polyline's width by its mean depth,
    // × 1.5 at the nearest to × 0.5 at the farthest of both layers.
    void weigh_by_depth() {
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (const auto& ds : depths_)
            for (const double z : ds) lo = std::min(lo, z), hi = std::max(hi, z);
        for (const LayerId id : {LayerId::silhouettes, LayerId::creases}) {
            Layer& l = layer(id);
            const auto& ds = depths_[id == LayerId::creases];
            l.width_factors.clear();
            for (const double z : ds) l.width_factors.push_back(hi > lo ? 1.5 - (z - lo) / (hi - lo) : 1.0);
        }
    }

    static std::string hex(const glm::dvec3& c) {
        auto byte = [](double v) { return static_cast<int>(std::lround(std::clamp(std::isfinite(v) ? v : 0.0, 0.0, 1.0) * 255.0)); };
        char buf[8];
        std::snprintf(buf, sizeof buf, "#%02x%02x%02x", byte(c.x), byte(c.y), byte(c.z));
        return buf;
    }

    Projection proj_;
    const DrawingStyle& style_;
    double scale_;
    Drawing d_;
    std::array<std::size_t, kLayers> index_{};
    std::array<std::vector<double>, 2> depths_;  // silhouettes, creases: per polyline
};

}  // namespace

Drawing make_drawing(const field::Camera& camera, const std::vector<LineInput>& lines,
                     std::span<const blackboard::Stroke> strokes, std::span<const blackboard::ShadedTriangle> shading,
                     const DrawingOptions& options, const DrawingStyle& style) {
    Builder b(camera, style);
    for (const blackboard::ShadedTriangle& t : shading) b.add_triangle(t);
    for (const LineInput& in : lines) b.add_line(in, options);
    for (const blackboard::Stroke& s : strokes) b.add_stroke(s);
    return b.finish();
}

Drawing make_drawing(const field::Camera& camera, const std::vector<LineInput>& lines, const DrawingOptions& options) {
    return make_drawing(camera, lines, {}, {}, options, DrawingStyle());
}

}  // namespace smarticles::render
