#pragma once
/// @file
/// @brief Drawings of a result: layered SVG, PNG, PDF, or the caller's own sink.
///
/// A drawing is in image space (the camera's pixels), printed on a page in
/// millimetres, and has eight numbered layers, bottom to top: `6-shading`,
/// `8-rough`, `7-hidden`, `5-stipples`, `4-strokes`, `3-curvature`,
/// `2-creases`, `1-silhouettes` (all eight always; `7-hidden` and `8-rough`
/// hold something only when asked). The SVG layers and their styles are
/// listed in docs/svg-layers.md.

#include <smarticles/result.hpp>
#include <smarticles/style.hpp>
#include <smarticles/vec.hpp>

#include <array>
#include <span>
#include <string>
#include <vector>

namespace smarticles {

/// @brief What a drawing holds besides the visible traced lines.
struct DrawOptions {
    bool hidden = false;  ///< the hidden parts of lines, in the dashed layer `7-hidden`
    bool rough = false;   ///< the rough lines, in the layer `8-rough`
    /// How the layers look (widths, colours, opacity, caps and joins, dot
    /// radii, curved strokes' bend, background); null: the defaults. The
    /// style a run was made with draws its strokes as it meant them.
    const Style* style = nullptr;
};

/// @brief A layer of a drawing: its name and stroke style.
struct LayerStyle {
    std::string id{};            ///< the layer's id and Inkscape label
    double stroke_width = 1.0; ///< in pixels
    std::string colour{};        ///< "#rrggbb"
    bool dashed = false;       ///< drawn dashed (the hidden layer)
    double opacity = 1.0;      ///< 0–1, of the strokes and dots (of the fill in 6-shading)
    std::string linecap = "round";   ///< "butt", "round" or "square"
    std::string linejoin = "round";  ///< "miter", "round" or "bevel"
};

/// @brief A stroke drawn as one path: its visible runs as polylines, or
/// (curved strokes) one cubic Bézier per run: start, two control points, end.
struct DrawingStroke {
    std::vector<std::vector<Vec2>> runs{};        ///< polylines, each at least two points
    std::vector<std::array<Vec2, 4>> curves{};    ///< cubic Béziers (curved strokes)
};

/// @brief A filled dot (a dotted stroke's point, a stipple).
struct DrawingDot {
    Vec2 at{};            ///< its centre, pixels
    double radius = 1.0;  ///< pixels
};

/// @brief A filled polygon (a shaded triangle of 6-shading).
struct DrawingPolygon {
    std::vector<Vec2> points{};  ///< its corners, pixels
    std::string fill{};  ///< "#rrggbb"
};

/// @brief A layer with what it draws.
struct DrawingLayer {
    LayerStyle style{};                             ///< name and style
    std::vector<std::vector<Vec2>> polylines{};     ///< each at least two points
    /// Empty, or a factor on the stroke width per polyline (width by depth).
    std::vector<double> width_factors{};
    std::vector<DrawingStroke> strokes{};           ///< 4-strokes
    std::vector<DrawingDot> dots{};                 ///< 4-strokes (dotted), 5-stipples
    std::vector<DrawingPolygon> polygons{};         ///< 6-shading
};

/// @brief The sheet a drawing is printed on: its size in millimetres and
/// the rectangle of image pixels it shows (the SVG's viewBox). All zero:
/// the image at 96 dpi (1 px = 25.4 / 96 mm), viewBox the image.
struct DrawingPage {
    double width_mm = 0.0;   ///< the page's width, millimetres
    double height_mm = 0.0;  ///< the page's height, millimetres
    double x = 0.0;          ///< the viewBox's left edge, pixels of the image
    double y = 0.0;          ///< the viewBox's top edge, pixels
    double width = 0.0;      ///< the viewBox's width, pixels
    double height = 0.0;     ///< the viewBox's height, pixels
};

/// @brief A drawing as values: image size, page and layers, bottom to top.
struct Drawing {
    int width = 800;                   ///< pixels (the camera's width)
    int height = 800;                  ///< pixels (the camera's height)
    std::vector<DrawingLayer> layers{};  ///< bottom to top
    DrawingPage page{};                ///< see DrawingPage
    /// "#rrggbb" painted under the layers (a `<rect>` in the SVG, the PDF's
    /// page, the PNG's fill), or "" for none (the PNG is then white).
    std::string background{};
};

/// @brief The PNG's resolution and background.
struct PngOptions {
    int dpi = 96;              ///< pixels per inch of the page, 10–2400 (96: the camera's pixels)
    bool transparent = false;  ///< no fill: alpha 0 outside the ink
};

/// @brief The receiver of a drawing, for a host that renders it its own way
/// (a plotter, a GUI canvas, another vector format).
///
/// draw() calls begin(), then for each layer bottom to top begin_layer(),
/// polygon() for each of its polygons, polyline() for each of its
/// polylines, stroke() for each stroke, dot() for each dot and end_layer(),
/// then end().
class DrawingSink {
public:
    virtual ~DrawingSink() = default;
    /// @brief The drawing starts; its size in pixels.
    virtual void begin(int width, int height) { (void)width, (void)height; }
    /// @brief A layer starts.
    virtual void begin_layer(const LayerStyle& style) = 0;
    /// @brief A polyline of the current layer, in pixels.
    virtual void polyline(std::span<const Vec2> points) = 0;
    /// @brief A stroke of the current layer (after its polylines).
    virtual void stroke(const DrawingStroke& stroke) { (void)stroke; }
    /// @brief A dot of the current layer (after its strokes).
    virtual void dot(const DrawingDot& dot) { (void)dot; }
    /// @brief A filled polygon of the current layer (before its polylines).
    virtual void polygon(const DrawingPolygon& polygon) { (void)polygon; }
    /// @brief The current layer ends.
    virtual void end_layer() {}
    /// @brief The drawing ends.
    virtual void end() {}
};

/// @brief The drawing of a result: visible runs of traced lines in their
/// kind's layer, hidden runs in `7-hidden` when asked, rough lines in
/// `8-rough` when asked, projected with the result's camera; all eight
/// layers, in the default style, on the image's own page (96 dpi).
Drawing make_drawing(const Result& result, const DrawOptions& options = {});

/// @brief Puts the drawing on a page: "A4", "A3", "A5", "Letter" or
/// "WxHmm" (e.g. "210x297mm"), portrait, with an optional "landscape"
/// suffix; the image fitted into it, centred, aspect kept, `margin_mm` on
/// every side (the viewBox grows to the page's aspect).
/// @throw Error (Kind::options) naming the page or margin and what was expected
void fit_page(Drawing& drawing, const std::string& page, double margin_mm = 10.0);

/// @brief Hands a drawing to a sink, in the order DrawingSink describes.
void draw(const Drawing& drawing, DrawingSink& sink);

/// @brief The drawing as SVG text with one Inkscape layer per drawing layer.
std::string to_svg(const Drawing& drawing);

/// @brief Writes the drawing as SVG.
/// @throw Error (Kind::io) naming the path when it cannot be written
void write_svg(const Drawing& drawing, const std::string& path);

/// @brief Writes the drawing as PNG (Cairo) at 96 dpi of its page, filled
/// with its background (white without one), with a pHYs chunk of the dpi.
/// @throw Error (Kind::io) naming the path when it cannot be written
void write_png(const Drawing& drawing, const std::string& path);

/// @brief Writes the drawing as PNG at the options' dpi (and transparency).
/// @throw Error (Kind::options) for a dpi out of range or an image too
/// large; Error (Kind::io) naming the path when it cannot be written
void write_png(const Drawing& drawing, const std::string& path, const PngOptions& options);

/// @brief The drawing as PNG bytes, as write_png().
/// @throw as write_png()
std::string to_png(const Drawing& drawing, const PngOptions& options = {});

/// @brief The drawing as PDF bytes (Cairo): one page of the drawing's page
/// size in points (mm × 72 / 25.4; without a page, 0.75 point a pixel), its
/// background only when it has one, the layers as vector paths.
/// The document's creation date is the environment's SOURCE_DATE_EPOCH
/// when set (the same drawing then gives the same bytes), else now.
/// @throw Error (Kind::io) when Cairo cannot make the document
std::string to_pdf(const Drawing& drawing);

/// @brief Writes the drawing as PDF, as to_pdf().
/// @throw Error (Kind::io) naming the path when it cannot be written
void write_pdf(const Drawing& drawing, const std::string& path);

}  // namespace smarticles
