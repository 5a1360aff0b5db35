#include "render/writers.hpp"

#include <cairo.h>

#include <cstdio>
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

void write_svg(const Drawing& d, const std::string& path) {
    std::ofstream out(path);
    if (!out) throw std::runtime_error(path + ": cannot open for writing");
    out << svg(d);
    if (!out) throw std::runtime_error(path + ": write failed");
}

void write_png(const Drawing& d, const std::string& path) {
    cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, d.width, d.height);
    cairo_t* cr = cairo_create(surface);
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
    cairo_destroy(cr);
    const cairo_status_t st = cairo_surface_write_to_png(surface, path.c_str());
    cairo_surface_destroy(surface);
    if (st != CAIRO_STATUS_SUCCESS)
        throw std::runtime_error(path + ": cannot write PNG (" + cairo_status_to_string(st) + ")");
}

}  // namespace smarticles::render
