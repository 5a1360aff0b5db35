#include "render/writers.hpp"

#include <cairo-pdf.h>
#include <cairo.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace smarticles::render {

namespace {
void rgb(const std::string& hex, double& r, double& g, double& b) {
    unsigned v = 0;
    std::sscanf(hex.c_str() + 1, "%06x", &v);
    r = ((v >> 16) & 255) / 255.0;
    g = ((v >> 8) & 255) / 255.0;
    b = (v & 255) / 255.0;
}
}  // namespace

std::string svg(const Drawing& d) {
    std::ostringstream o;
    o.precision(6);
    o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\" "
      << "width=\"" << d.width << "\" height=\"" << d.height << "\" viewBox=\"0 0 " << d.width << ' ' << d.height
      << "\">\n";
    o << "  <g id=\"background\" inkscape:groupmode=\"layer\" inkscape:label=\"background\">\n"
      << "    <rect width=\"" << d.width << "\" height=\"" << d.height << "\" fill=\"#ffffff\"/>\n  </g>\n";
    for (const Layer& l : d.layers) {
        o << "  <g id=\"" << l.id << "\" inkscape:groupmode=\"layer\" inkscape:label=\"" << l.id << "\" fill=\"none\" "
          << "stroke=\"" << l.style.colour << "\" stroke-width=\"" << l.style.width
          << "\" stroke-linecap=\"round\" stroke-linejoin=\"round\"";
        if (l.style.dashed) o << " stroke-dasharray=\"" << 4.0 * l.style.width << ' ' << 3.0 * l.style.width << '"';
        o << ">\n";
        for (const auto& pl : l.polylines) {
            o << "    <polyline points=\"";
            for (std::size_t i = 0; i < pl.size(); ++i) o << (i ? " " : "") << pl[i].x << ',' << pl[i].y;
            o << "\"/>\n";
        }
        o << "  </g>\n";
    }
    o << "</svg>\n";
    return o.str();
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

// The drawing onto a Cairo surface of its size: a white background, then
// the layers bottom to top. PNG and PDF share it, so they draw the same.
void paint(cairo_t* cr, const Drawing& d) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (const Layer& l : d.layers) {
        double r, g, b;
        rgb(l.style.colour, r, g, b);
        cairo_set_source_rgb(cr, r, g, b);
        cairo_set_line_width(cr, l.style.width);
        const double dash[2] = {4.0 * l.style.width, 3.0 * l.style.width};
        cairo_set_dash(cr, dash, l.style.dashed ? 2 : 0, 0.0);
        for (const auto& pl : l.polylines) {
            cairo_move_to(cr, pl[0].x, pl[0].y);
            for (std::size_t i = 1; i < pl.size(); ++i) cairo_line_to(cr, pl[i].x, pl[i].y);
            cairo_stroke(cr);
        }
    }
}

}  // namespace

std::string png(const Drawing& d) {
    cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, d.width, d.height);
    cairo_t* cr = cairo_create(surface);
    paint(cr, d);
    cairo_destroy(cr);
    std::string bytes;
    const cairo_status_t st = cairo_surface_write_to_png_stream(surface, append_bytes, &bytes);
    cairo_surface_destroy(surface);
    if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(std::string("PNG: ") + cairo_status_to_string(st));
    return bytes;
}

std::string pdf(const Drawing& d) {
    // One page of width × height points: a pixel of the SVG is a point here,
    // so the page has the SVG's size in the same numbers.
    std::string bytes;
    cairo_surface_t* surface = cairo_pdf_surface_create_for_stream(append_bytes, &bytes, d.width, d.height);
    cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR, "smarticles");
    if (const std::string date = source_date(); !date.empty())
        cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATE_DATE, date.c_str());
    cairo_t* cr = cairo_create(surface);
    paint(cr, d);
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

void write_png(const Drawing& d, const std::string& path) {
    std::string bytes;
    try {
        bytes = png(d);
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(path + ": " + e.what());
    }
    write_file(path, bytes);
}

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
