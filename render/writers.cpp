#include "render/writers.hpp"

#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <stdexcept>

namespace smarticles::render {

namespace {

void rgb(const std::string& hex, double& r, double& g, double& b) {
    unsigned v = 0;
    if (hex.size() == 7 && hex[0] == '#') std::sscanf(hex.c_str() + 1, "%06x", &v);
    r = ((v >> 16) & 255) / 255.0;
    g = ((v >> 8) & 255) / 255.0;
    b = (v & 255) / 255.0;
}

// A coordinate or length with at most two decimals, no trailing zeros, no "-0".
void number(std::string& out, double v) {
    if (!std::isfinite(v)) v = 0.0;
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    std::string s(buf);
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
    if (s == "-0") s = "0";
    out += s;
}

std::string num(double v) {
    std::string s;
    number(s, v);
    return s;
}

void point(std::string& out, const glm::dvec2& p) {
    number(out, p.x);
    out += ',';
    number(out, p.y);
}

void polyline_data(std::string& out, const std::vector<glm::dvec2>& pl) {
    for (std::size_t i = 0; i < pl.size(); ++i) {
        out += i == 0 ? "M" : i == 1 ? " L" : " ";
        point(out, pl[i]);
    }
}

void bezier_data(std::string& out, const Bezier& b) {
    out += 'M';
    point(out, b[0]);
    out += " C";
    point(out, b[1]);
    out += ' ';
    point(out, b[2]);
    out += ' ';
    point(out, b[3]);
}

/// Pixels: the outline each shading polygon gets in its own colour, which
/// closes the anti-aliasing seams between neighbours.
constexpr double kSeamWidth = 0.6;

std::string opacity_attr(const char* name, double opacity) {
    if (opacity >= 1.0) return "";
    return std::string(" ") + name + "=\"" + num(std::clamp(opacity, 0.0, 1.0)) + '"';
}

}  // namespace

std::string svg(const Drawing& d) {
    const Page page = page_of(d);
    std::string o;
    o.reserve(4096);
    o += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    o += "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\" ";
    o += "width=\"" + num(page.width_mm) + "mm\" height=\"" + num(page.height_mm) + "mm\" viewBox=\"" + num(page.x) +
         ' ' + num(page.y) + ' ' + num(page.width) + ' ' + num(page.height) + "\">\n";
    if (d.background)
        o += "  <rect id=\"background\" x=\"" + num(page.x) + "\" y=\"" + num(page.y) + "\" width=\"" + num(page.width) +
             "\" height=\"" + num(page.height) + "\" fill=\"" + *d.background + "\"/>\n";
    for (const Layer& l : d.layers) {
        const Style& s = l.style;
        o += "  <g id=\"" + l.id + "\" inkscape:groupmode=\"layer\" inkscape:label=\"" + l.id + "\" fill=\"none\" stroke=\"" +
             s.colour + "\" stroke-width=\"" + num(s.width) + "\" stroke-linecap=\"" + std::string(to_string(s.cap)) +
             "\" stroke-linejoin=\"" + std::string(to_string(s.join)) + '"' +
             // Filled polygons (6-shading) take the layer's opacity as a
             // group, once, so that the hairlines closing the seams between
             // them do not darken where neighbours overlap.
             (l.polygons.empty() ? opacity_attr("stroke-opacity", s.opacity) : opacity_attr("opacity", s.opacity));
        if (s.dashed) o += " stroke-dasharray=\"" + num(4.0 * s.width) + ' ' + num(3.0 * s.width) + '"';
        if (l.empty()) {
            o += "/>\n";
            continue;
        }
        o += ">\n";
        for (const Polygon& p : l.polygons) {
            o += "    <path d=\"";
            polyline_data(o, p.points);
            o += " Z\" fill=\"" + p.fill + "\" stroke=\"" + p.fill + "\" stroke-width=\"" + num(kSeamWidth) + "\"/>\n";
        }
        for (std::size_t i = 0; i < l.polylines.size(); ++i) {
            o += "    <path d=\"";
            polyline_data(o, l.polylines[i]);
            o += '"';
            if (i < l.width_factors.size()) o += " stroke-width=\"" + num(s.width * l.width_factors[i]) + '"';
            o += "/>\n";
        }
        for (const StrokePath& sp : l.strokes) {
            o += "    <path d=\"";
            bool first = true;
            for (const auto& run : sp.runs) {
                if (!first) o += ' ';
                polyline_data(o, run);
                first = false;
            }
            for (const Bezier& b : sp.curves) {
                if (!first) o += ' ';
                bezier_data(o, b);
                first = false;
            }
            o += "\"/>\n";
        }
        for (const Dot& dot : l.dots) {
            o += "    <circle cx=\"" + num(dot.at.x) + "\" cy=\"" + num(dot.at.y) + "\" r=\"" + num(dot.radius) +
                 "\" fill=\"" + s.colour + "\" stroke=\"none\"" + opacity_attr("fill-opacity", s.opacity) + "/>\n";
        }
        o += "  </g>\n";
    }
    o += "</svg>\n";
    return o;
}

std::uint32_t png_crc(const unsigned char* data, std::size_t size, std::uint32_t crc) {
    static const std::array<std::uint32_t, 256> table = [] {
        std::array<std::uint32_t, 256> t{};
        for (std::uint32_t n = 0; n < 256; ++n) {
            std::uint32_t c = n;
            for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
            t[n] = c;
        }
        return t;
    }();
    crc = ~crc;
    for (std::size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xff] ^ (crc >> 8);
    return ~crc;
}

PixelSize png_size(const Drawing& d, int dpi) {
    const Page page = page_of(d);
    return {std::lround(page.width_mm / 25.4 * dpi), std::lround(page.height_mm / 25.4 * dpi)};
}

std::string png_limits(const Drawing& d, int dpi) {
    if (dpi < kMinDpi || dpi > kMaxDpi)
        return "the resolution must be from " + std::to_string(kMinDpi) + " to " + std::to_string(kMaxDpi) + " dpi";
    const PixelSize s = png_size(d, dpi);
    if (s.width < 1 || s.height < 1 || s.width > kMaxPngSide || s.height > kMaxPngSide ||
        static_cast<long long>(s.width) * s.height > kMaxPngPixels)
        return "the PNG would be " + std::to_string(s.width) + "x" + std::to_string(s.height) +
               " pixels, more than the limit of " + std::to_string(kMaxPngSide) + " pixels a side and " +
               std::to_string(kMaxPngPixels >> 20) + " Mpx";
    return "";
}

namespace {

// Cairo's stream callback (PNG, PDF): appends to a std::string.
cairo_status_t append_bytes(void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
}

void write_bytes(std::ostream& out, const std::string& bytes, const char* what) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error(std::string("writing the ") + what + " failed");
}

void write_file(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot open for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();  // the last buffer is written here: check it too
    if (!out) throw std::runtime_error(path + ": write failed");
}

// The reproducible-builds convention: SOURCE_DATE_EPOCH (seconds since
// 1970, UTC) is the creation date of what is written, so that the same run
// writes the same bytes; "" when it is unset or not a number (Cairo then
// writes the current time).
std::string source_date() {
    const char* epoch = std::getenv("SOURCE_DATE_EPOCH");
    if (epoch == nullptr || *epoch == '\0') return "";
    char* end = nullptr;
    errno = 0;
    const long long seconds = std::strtoll(epoch, &end, 10);
    if (errno != 0 || *end != '\0' || seconds < 0) return "";
    const std::time_t t = static_cast<std::time_t>(seconds);
    std::tm tm{};
    if (gmtime_r(&t, &tm) == nullptr) return "";
    char buf[32];
    if (std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm) == 0) return "";
    return buf;
}

void source(cairo_t* cr, const std::string& colour, double opacity) {
    double r, g, b;
    rgb(colour, r, g, b);
    cairo_set_source_rgba(cr, r, g, b, std::clamp(opacity, 0.0, 1.0));
}

cairo_line_cap_t cairo_cap(LineCap c) {
    switch (c) {
    case LineCap::butt: return CAIRO_LINE_CAP_BUTT;
    case LineCap::square: return CAIRO_LINE_CAP_SQUARE;
    default: return CAIRO_LINE_CAP_ROUND;
    }
}

cairo_line_join_t cairo_join(LineJoin j) {
    switch (j) {
    case LineJoin::miter: return CAIRO_LINE_JOIN_MITER;
    case LineJoin::bevel: return CAIRO_LINE_JOIN_BEVEL;
    default: return CAIRO_LINE_JOIN_ROUND;
    }
}

void trace(cairo_t* cr, const std::vector<glm::dvec2>& pl) {
    cairo_move_to(cr, pl[0].x, pl[0].y);
    for (std::size_t i = 1; i < pl.size(); ++i) cairo_line_to(cr, pl[i].x, pl[i].y);
}

// The drawing onto a Cairo surface whose user space is `units_per_mm` a
// millimetre of the page: the background (`fill`, when set), then the
// layers bottom to top. PNG and PDF share it, so they draw the same.
void paint(cairo_t* cr, const Drawing& d, double units_per_mm, const std::optional<std::string>& fill) {
    const Page page = page_of(d);
    if (fill) {
        source(cr, *fill, 1.0);
        cairo_paint(cr);
    }
    cairo_scale(cr, units_per_mm * page.width_mm / page.width, units_per_mm * page.height_mm / page.height);
    cairo_translate(cr, -page.x, -page.y);
    for (const Layer& l : d.layers) {
        const Style& s = l.style;
        cairo_set_line_cap(cr, cairo_cap(s.cap));
        cairo_set_line_join(cr, cairo_join(s.join));
        const double dash[2] = {4.0 * s.width, 3.0 * s.width};
        cairo_set_dash(cr, dash, s.dashed && s.width > 0.0 ? 2 : 0, 0.0);
        if (!l.polygons.empty()) {
            // Opaque polygons with hairlines over their seams, then the
            // whole layer at its opacity, as in the SVG.
            cairo_push_group(cr);
            cairo_set_line_width(cr, kSeamWidth);
            for (const Polygon& p : l.polygons) {
                if (p.points.size() < 3) continue;
                source(cr, p.fill, 1.0);
                trace(cr, p.points);
                cairo_close_path(cr);
                cairo_fill_preserve(cr);
                cairo_stroke(cr);
            }
            cairo_pop_group_to_source(cr);
            cairo_paint_with_alpha(cr, std::clamp(s.opacity, 0.0, 1.0));
        }
        source(cr, s.colour, s.opacity);
        for (std::size_t i = 0; i < l.polylines.size(); ++i) {
            cairo_set_line_width(cr, s.width * (i < l.width_factors.size() ? l.width_factors[i] : 1.0));
            trace(cr, l.polylines[i]);
            cairo_stroke(cr);
        }
        cairo_set_line_width(cr, s.width);
        for (const StrokePath& sp : l.strokes) {
            for (const auto& run : sp.runs) trace(cr, run);
            for (const Bezier& b : sp.curves) {
                cairo_move_to(cr, b[0].x, b[0].y);
                cairo_curve_to(cr, b[1].x, b[1].y, b[2].x, b[2].y, b[3].x, b[3].y);
            }
            cairo_stroke(cr);
        }
        for (const Dot& dot : l.dots) {
            cairo_new_sub_path(cr);
            cairo_arc(cr, dot.at.x, dot.at.y, dot.radius, 0.0, 2.0 * M_PI);
        }
        if (!l.dots.empty()) cairo_fill(cr);
    }
}

void put_u32(std::string& s, std::uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) s.push_back(static_cast<char>((v >> shift) & 0xff));
}

// The pHYs chunk (pixels per metre, unit 1 = metre) inserted right after
// IHDR, which PNG requires to come first (8-byte signature, then IHDR of
// 13 data bytes: 8 + 4 + 4 + 13 + 4 = 33).
void add_phys(std::string& bytes, int dpi) {
    const std::uint32_t ppm = static_cast<std::uint32_t>(std::lround(dpi / 0.0254));
    std::string chunk;
    put_u32(chunk, 9);
    chunk += "pHYs";
    put_u32(chunk, ppm);
    put_u32(chunk, ppm);
    chunk.push_back('\x01');
    put_u32(chunk, png_crc(reinterpret_cast<const unsigned char*>(chunk.data()) + 4, chunk.size() - 4));
    constexpr std::size_t kAfterIhdr = 33;
    if (bytes.size() < kAfterIhdr || bytes.compare(12, 4, "IHDR") != 0)
        throw std::runtime_error("PNG: Cairo wrote no IHDR chunk first");
    bytes.insert(kAfterIhdr, chunk);
}

}  // namespace

std::string png(const Drawing& d, const PngOptions& options) {
    if (const std::string why = png_limits(d, options.dpi); !why.empty()) throw std::runtime_error("PNG: " + why);
    const PixelSize size = png_size(d, options.dpi);
    cairo_surface_t* surface =
        cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(size.width), static_cast<int>(size.height));
    cairo_t* cr = cairo_create(surface);
    std::optional<std::string> fill;
    if (!options.transparent) fill = d.background ? *d.background : std::string("#ffffff");
    paint(cr, d, options.dpi / 25.4, fill);
    cairo_destroy(cr);
    std::string bytes;
    const cairo_status_t st = cairo_surface_write_to_png_stream(surface, append_bytes, &bytes);
    cairo_surface_destroy(surface);
    if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(std::string("PNG: ") + cairo_status_to_string(st));
    add_phys(bytes, options.dpi);
    return bytes;
}

std::string png(const Drawing& d) { return png(d, PngOptions{}); }

std::string pdf(const Drawing& d) {
    const Page page = page_of(d);
    constexpr double kPointsPerMm = 72.0 / 25.4;
    std::string bytes;
    cairo_surface_t* surface = cairo_pdf_surface_create_for_stream(append_bytes, &bytes, page.width_mm * kPointsPerMm,
                                                                   page.height_mm * kPointsPerMm);
    cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR, "smarticles");
    if (const std::string date = source_date(); !date.empty())
        cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATE_DATE, date.c_str());
    cairo_t* cr = cairo_create(surface);
    paint(cr, d, kPointsPerMm, d.background);
    cairo_show_page(cr);
    cairo_destroy(cr);
    cairo_surface_finish(surface);  // the document is written to the stream here
    const cairo_status_t st = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(std::string("PDF: ") + cairo_status_to_string(st));
    return bytes;
}

void write_svg(const Drawing& d, std::ostream& out) { write_bytes(out, svg(d), "SVG"); }

void write_png(const Drawing& d, std::ostream& out) { write_bytes(out, png(d), "PNG"); }

void write_pdf(const Drawing& d, std::ostream& out) { write_bytes(out, pdf(d), "PDF"); }

void write_svg(const Drawing& d, const std::string& path) { write_file(path, svg(d)); }

void write_png(const Drawing& d, const std::string& path, const PngOptions& options) {
    std::string bytes;
    try {
        bytes = png(d, options);
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(path + ": " + e.what());
    }
    write_file(path, bytes);
}

void write_png(const Drawing& d, const std::string& path) { write_png(d, path, PngOptions{}); }

void write_pdf(const Drawing& d, const std::string& path) {
    std::string bytes;
    try {
        bytes = pdf(d);
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(path + ": " + e.what());
    }
    write_file(path, bytes);
}

}  // namespace smarticles::render
