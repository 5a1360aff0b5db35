#pragma once
// What the render tests share: an orthographic camera whose pixels are
// easy to compute (x_px = 400 + 400 x, y_px = 400 − 400 y), lines and
// strokes built from such points, and the points of an SVG path's `d`.

#include "render/drawing.hpp"
#include "render/writers.hpp"

#include "tests/render/xml_check.hpp"

#include <sstream>
#include <string>
#include <vector>

namespace smarticles::test {

inline field::Camera ortho_camera() {
    field::Camera c;
    c.eye = {0.0, 0.0, 6.0};
    c.target = {0.0, 0.0, 0.0};
    c.orthographic = true;
    c.ortho_height = 2.0;
    return c;
}

/// The object-space point at a pixel of ortho_camera() (z = 0).
inline glm::dvec3 at_pixel(double x, double y) { return {(x - 400.0) / 400.0, (400.0 - y) / 400.0, 0.0}; }

struct OwnedLine {
    blackboard::FeatureLine line;
    std::vector<bool> visible;
};

inline OwnedLine line_of(blackboard::FeatureKind kind, std::vector<glm::dvec3> points, std::vector<bool> visible = {},
                         blackboard::Stage stage = blackboard::Stage::traced) {
    OwnedLine l;
    l.line.kind = kind;
    l.line.stage = stage;
    l.line.points = std::move(points);
    l.visible = visible.empty() ? std::vector<bool>(l.line.points.size(), true) : std::move(visible);
    return l;
}

inline std::vector<render::LineInput> inputs(const std::vector<OwnedLine>& lines) {
    std::vector<render::LineInput> out;
    for (const OwnedLine& l : lines) out.push_back({&l.line, &l.visible});
    return out;
}

inline blackboard::Stroke stroke_of(blackboard::StrokeStyle style, std::vector<glm::dvec3> points,
                                    std::vector<bool> visible = {}) {
    blackboard::Stroke s;
    s.style = style;
    s.points = std::move(points);
    s.normals.assign(s.points.size(), glm::dvec3(0.0, 0.0, 1.0));
    s.visible = visible.empty() ? std::vector<bool>(s.points.size(), true) : std::move(visible);
    return s;
}

/// The commands and numbers of a path's `d`: each subpath as its command
/// letters and points ("M" then "L" or "C" points).
struct PathData {
    std::string commands;  ///< e.g. "MLMC"
    std::vector<std::vector<glm::dvec2>> subpaths;
    bool closed = false;
};

inline PathData path_data(const std::string& d) {
    PathData out;
    std::istringstream in(d);
    std::string token;
    while (in >> token) {
        if (std::isalpha(static_cast<unsigned char>(token[0]))) {
            const char c = token[0];
            if (c == 'Z') {
                out.closed = true;
                out.commands += 'Z';
                continue;
            }
            out.commands += c;
            if (c == 'M') out.subpaths.emplace_back();
            token = token.substr(1);
            if (token.empty()) continue;
        }
        const std::size_t comma = token.find(',');
        if (comma == std::string::npos || out.subpaths.empty()) throw std::runtime_error("bad path token " + token);
        out.subpaths.back().emplace_back(std::stod(token.substr(0, comma)), std::stod(token.substr(comma + 1)));
    }
    return out;
}

/// The elements named `name` in a layer of an SVG document.
inline std::vector<const XmlElement*> in_layer(const XmlElement& svg, const std::string& layer, const std::string& name) {
    const XmlElement* g = svg_layer(svg, layer);
    if (g == nullptr) throw std::runtime_error("no layer " + layer);
    std::vector<const XmlElement*> out;
    for (const XmlElement& c : g->children)
        if (c.name == name) out.push_back(&c);
    return out;
}

}  // namespace smarticles::test
