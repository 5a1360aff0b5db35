#pragma once
// Drawings to bytes: layered SVG for Inkscape and plotters
// (docs/svg-layers.md), PNG and PDF through Cairo. All render the same
// Drawing on the same page. The stream and string forms let a caller choose
// where the bytes go (a temporary file renamed when a run succeeded,
// stdout, memory); the path forms write a file directly.

#include "render/drawing.hpp"

#include <cstdint>
#include <ostream>
#include <string>

namespace smarticles::render {

/// SVG text: `width`/`height` in millimetres (the page), the viewBox in the
/// image's pixels, the background `<rect>` only when the drawing has a
/// background, then one Inkscape layer (`<g inkscape:groupmode="layer">`)
/// per Drawing layer with its id and label: a `<path>` per polyline and per
/// stroke, a `<circle>` per dot, a filled `<path>` per polygon, every
/// coordinate with at most two decimals.
std::string svg(const Drawing& drawing);

/// The PNG's resolution and background.
struct PngOptions {
    int dpi = 96;              ///< pixels per inch of the page (kMinDpi–kMaxDpi)
    bool transparent = false;  ///< no fill: alpha 0 outside the ink
};
inline constexpr int kMinDpi = 10, kMaxDpi = 2400;
/// Cairo's largest image side, and the largest image smarticles writes.
inline constexpr long kMaxPngSide = 32767;
inline constexpr long long kMaxPngPixels = 256LL << 20;

/// The PNG's size in pixels: the page's size in inches × dpi (the image's
/// pixels at 96 dpi without a page).
struct PixelSize {
    long width = 0, height = 0;
};
PixelSize png_size(const Drawing& drawing, int dpi);

/// "" when a PNG of the drawing at `dpi` can be written, else why not (the
/// dpi out of range, or the image larger than kMaxPngSide or kMaxPngPixels).
std::string png_limits(const Drawing& drawing, int dpi);

/// PNG bytes of the drawing (Cairo, ARGB32) at the options' dpi, with a
/// pHYs chunk that records it; filled with the drawing's background (white
/// without one) unless transparent.
/// @throw std::runtime_error when Cairo fails (e.g. out of memory) or the
/// size is out of png_limits
std::string png(const Drawing& drawing, const PngOptions& options);
std::string png(const Drawing& drawing);

/// PDF bytes of the drawing (Cairo): one page of the drawing's page size
/// in points (mm × 72 / 25.4), the layers as vector paths, the background
/// painted only when the drawing has one. Its creation date is
/// SOURCE_DATE_EPOCH when that is set (the same drawing then gives the same
/// bytes), else the time of writing.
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
void write_png(const Drawing& drawing, const std::string& path, const PngOptions& options);
void write_pdf(const Drawing& drawing, const std::string& path);

/// The CRC-32 of PNG chunks (ISO 3309, as zlib's crc32).
std::uint32_t png_crc(const unsigned char* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace smarticles::render
