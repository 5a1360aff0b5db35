#pragma once
/// @file
/// @brief Drawings of a result: layered SVG, PNG, PDF, or the caller's own sink.
///
/// A drawing is in image space (the camera's pixels) and has one layer per
/// element type, bottom to top: `hidden` (when asked), `rough` (when
/// asked), `curvature`, `creases`, `silhouettes`. The SVG layers and their
/// styles are listed in docs/svg-layers.md.

#include <smarticles/result.hpp>
#include <smarticles/vec.hpp>

#include <span>
#include <string>
#include <vector>

namespace smarticles {

/// @brief What a drawing holds besides the visible traced lines.
struct DrawOptions {
    bool hidden = false;  ///< the hidden parts of lines, as a dashed layer `hidden`
    bool rough = false;   ///< the rough lines, as a layer `rough`
};

/// @brief A layer of a drawing: its name and stroke style.
struct LayerStyle {
    std::string id{};            ///< the layer's id and Inkscape label
    double stroke_width = 1.0; ///< in pixels
    std::string colour{};        ///< "#rrggbb"
    bool dashed = false;       ///< drawn dashed (the hidden layer)
};

/// @brief A layer with its polylines.
struct DrawingLayer {
    LayerStyle style{};                             ///< name and style
    std::vector<std::vector<Vec2>> polylines{};     ///< each at least two points
};

/// @brief A drawing as values: image size and layers, bottom to top.
struct Drawing {
    int width = 800;                   ///< pixels (the camera's width)
    int height = 800;                  ///< pixels (the camera's height)
    std::vector<DrawingLayer> layers{};  ///< bottom to top
};

/// @brief The receiver of a drawing, for a host that renders it its own way
/// (a plotter, a GUI canvas, another vector format).
///
/// draw() calls begin(), then for each layer bottom to top begin_layer(),
/// polyline() for each of its polylines and end_layer(), then end().
class DrawingSink {
public:
    virtual ~DrawingSink() = default;
    /// @brief The drawing starts; its size in pixels.
    virtual void begin(int width, int height) { (void)width, (void)height; }
    /// @brief A layer starts.
    virtual void begin_layer(const LayerStyle& style) = 0;
    /// @brief A polyline of the current layer, in pixels.
    virtual void polyline(std::span<const Vec2> points) = 0;
    /// @brief The current layer ends.
    virtual void end_layer() {}
    /// @brief The drawing ends.
    virtual void end() {}
};

/// @brief The drawing of a result: visible runs of traced lines in their
/// kind's layer, hidden runs in `hidden` when asked, rough lines in `rough`
/// when asked, projected with the result's camera.
Drawing make_drawing(const Result& result, const DrawOptions& options = {});

/// @brief Hands a drawing to a sink, in the order DrawingSink describes.
void draw(const Drawing& drawing, DrawingSink& sink);

/// @brief The drawing as SVG text with one Inkscape layer per drawing layer.
std::string to_svg(const Drawing& drawing);

/// @brief Writes the drawing as SVG.
/// @throw Error (Kind::io) naming the path when it cannot be written
void write_svg(const Drawing& drawing, const std::string& path);

/// @brief Writes the drawing as PNG (Cairo, white background).
/// @throw Error (Kind::io) naming the path when it cannot be written
void write_png(const Drawing& drawing, const std::string& path);

/// @brief The drawing as PDF bytes (Cairo): one page of width × height
/// points (a pixel of the drawing is a point, so the page has the SVG's size
/// in the same numbers), white background, the layers as vector strokes.
/// The document's creation date is the environment's SOURCE_DATE_EPOCH
/// when set (the same drawing then gives the same bytes), else now.
/// @throw Error (Kind::io) when Cairo cannot make the document
std::string to_pdf(const Drawing& drawing);

/// @brief Writes the drawing as PDF, as to_pdf().
/// @throw Error (Kind::io) naming the path when it cannot be written
void write_pdf(const Drawing& drawing, const std::string& path);

}  // namespace smarticles
