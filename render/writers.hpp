#pragma once
// Drawings to bytes: layered SVG for Inkscape (SPEC §5.2), PNG and PDF
// through Cairo. All render the same Drawing. The stream and string forms let a
// caller choose where the bytes go (a temporary file renamed when a run
// succeeded, stdout, memory); the path forms write a file directly.

#include "render/drawing.hpp"

#include <ostream>
#include <string>

namespace smarticles::render {

/// SVG text: one Inkscape layer (`<g inkscape:groupmode="layer">`) per
/// Drawing layer, with its id and label, over a white background layer.
std::string svg(const Drawing& drawing);

/// PNG bytes of the drawing (Cairo, ARGB32, white background).
/// @throw std::runtime_error when Cairo fails (e.g. out of memory)
std::string png(const Drawing& drawing);

/// PDF bytes of the drawing (Cairo): one page of width × height points, a
/// pixel of the drawing being a point, white background, vector strokes.
/// Its creation date is SOURCE_DATE_EPOCH when that is set (the same
/// drawing then gives the same bytes), else the time of writing.
/// @throw std::runtime_error when Cairo fails
std::string pdf(const Drawing& drawing);

/// Writes svg() / png() / pdf() to a stream.
/// @throw std::runtime_error when the stream fails
void write_svg(const Drawing& drawing, std::ostream& out);
void write_png(const Drawing& drawing, std::ostream& out);
void write_pdf(const Drawing& drawing, std::ostream& out);

/// Writes a file, flushed and closed before it returns.
/// @throw std::runtime_error naming the path when it cannot be written
void write_svg(const Drawing& drawing, const std::string& path);
void write_png(const Drawing& drawing, const std::string& path);
void write_pdf(const Drawing& drawing, const std::string& path);

}  // namespace smarticles::render
