#pragma once
// Drawings to files: layered SVG for Inkscape (SPEC §5.2) and PNG through
// Cairo. Both render the same Drawing.

#include "render/drawing.hpp"

#include <string>

namespace smarticles::render {

/// SVG text: one Inkscape layer (`<g inkscape:groupmode="layer">`) per
/// Drawing layer, with its id and label, over a white background layer.
std::string svg(const Drawing& drawing);

/// @throw std::runtime_error naming the path when it cannot be written
void write_svg(const Drawing& drawing, const std::string& path);
void write_png(const Drawing& drawing, const std::string& path);

}  // namespace smarticles::render
