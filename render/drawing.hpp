#pragma once
// A drawing in image space: the eight layers of docs/svg-layers.md with
// their polylines, strokes, dots and shaded polygons in pixels of the
// camera's image, and the page the image is printed on, independent of the
// output format (writers.hpp).

#include "blackboard/feature.hpp"
#include "blackboard/illustration.hpp"
#include "field/model.hpp"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles::render {

/// Camera projection to pixels (origin top left, y down).
class Projection {
public:
    explicit Projection(const field::Camera& camera);
    /// Pixel position of p, or nullopt behind the eye.
    [[nodiscard]] std::optional<glm::dvec2> project(const glm::dvec3& p) const;
    /// Distance of p in front of the eye, along the view direction.
    [[nodiscard]] double depth(const glm::dvec3& p) const;

private:
    field::Camera cam_;
    glm::dvec3 right_, up_, forward_;
    double focal_;
};

/// The layers, by number: `1-silhouettes` … `8-rough`.
enum class LayerId : std::uint8_t { silhouettes, creases, curvature, strokes, stipples, shading, hidden, rough };
inline constexpr std::size_t kLayers = 8;

/// "1-silhouettes", "2-creases", … "8-rough": the SVG id and Inkscape label.
std::string_view layer_name(LayerId id);

/// Document (z) order, bottom to top.
inline constexpr std::array<LayerId, kLayers> kDocumentOrder = {
    LayerId::shading, LayerId::rough,     LayerId::hidden, LayerId::stipples,
    LayerId::strokes, LayerId::curvature, LayerId::creases, LayerId::silhouettes};

enum class LineCap : std::uint8_t { butt, round, square };
enum class LineJoin : std::uint8_t { miter, round, bevel };
std::string_view to_string(LineCap cap);
std::string_view to_string(LineJoin join);

/// How a layer is drawn.
struct Style {
    double width = 1.0;  ///< stroke width in pixels of the image
    std::string colour = "#000000";
    bool dashed = false;  ///< dashes of 4 × and gaps of 3 × the width
    double opacity = 1.0;  ///< 0–1: of the strokes, or of the fill in 6-shading
    LineCap cap = LineCap::round;
    LineJoin join = LineJoin::round;
};

/// A cubic Bézier: start, two control points, end.
using Bezier = std::array<glm::dvec2, 4>;

/// One stroke as one path: its visible runs as polylines, or (curved
/// strokes) as one cubic Bézier each.
struct StrokePath {
    std::vector<std::vector<glm::dvec2>> runs;
    std::vector<Bezier> curves;
};

/// A filled dot (dotted strokes, stipples).
struct Dot {
    glm::dvec2 at{0.0};
    double radius = 1.0;  ///< pixels
};

/// A filled polygon of 6-shading.
struct Polygon {
    std::vector<glm::dvec2> points;
    std::string fill = "#000000";
};

struct Layer {
    std::string id;  ///< also its Inkscape label
    Style style;
    std::vector<std::vector<glm::dvec2>> polylines;  ///< each at least two points, one path each
    /// Empty, or one factor per polyline on the style's width (width_by_depth).
    std::vector<double> width_factors;
    std::vector<StrokePath> strokes;
    std::vector<Dot> dots;
    std::vector<Polygon> polygons;

    [[nodiscard]] bool empty() const {
        return polylines.empty() && strokes.empty() && dots.empty() && polygons.empty();
    }
};

/// The sheet the image is printed on: its size in millimetres and the
/// rectangle of image pixels it shows (the SVG's viewBox), the image
/// centred in it.
struct Page {
    double width_mm = 0.0, height_mm = 0.0;  ///< 0: the image at 96 dpi (page_of)
    double x = 0.0, y = 0.0, width = 0.0, height = 0.0;  ///< viewBox, pixels
};

/// Millimetres per pixel at 96 dpi (the SVG's and CSS's pixel).
inline constexpr double kMillimetresPerPixel = 25.4 / 96.0;

struct Drawing {
    int width = 800, height = 800;  ///< the camera's image, pixels
    Page page;                      ///< see page_of()
    /// Painted under the layers when set ("#rrggbb"): a `<rect>` in the
    /// SVG, the PDF's page; the PNG is filled with it, or with white.
    std::optional<std::string> background;
    std::vector<Layer> layers;  ///< bottom to top
};

/// The drawing's page: its `page` when set, else the image at 96 dpi.
Page page_of(const Drawing& drawing);

/// A sheet size in millimetres (portrait unless landscape was asked).
struct PageSize {
    double width_mm = 210.0, height_mm = 297.0;
};

/// "A4", "A3", "A5", "Letter", "WxHmm" (e.g. "210x297mm"), each with an
/// optional " landscape" / "-landscape" / ":landscape" suffix; nullopt when
/// the text is none of these (sizes from 1 to 10000 mm).
std::optional<PageSize> parse_page(std::string_view text);

/// "#rrggbb", "#rgb" or a name (white, black, grey/gray, red, green, blue,
/// yellow, cyan, magenta, orange) as "#rrggbb"; nullopt otherwise.
std::optional<std::string> parse_colour(std::string_view text);

/// Puts the image on a page of that size, centred, aspect kept, with
/// `margin_mm` on every side at least: the viewBox grows to the page's
/// aspect. A margin that leaves no room is clamped to leave 1 mm.
void fit_page(Drawing& drawing, const PageSize& size, double margin_mm);

/// The look of a drawing. Widths and radii are pixels of an 800-pixel-high
/// image, scaled with the camera's height.
struct DrawingStyle {
    std::array<Style, kLayers> layers;  ///< by LayerId
    double dot_radius = 1.0;      ///< dotted strokes (4-strokes)
    double stipple_radius = 0.8;  ///< stipples (5-stipples)
    /// Silhouettes and creases thinner with distance: each polyline's width
    /// is the nominal × 1.5 at the nearest line's depth down to × 0.5 at
    /// the farthest one.
    bool width_by_depth = false;
    /// The user's scalar of eqs 2.8–2.11: scl = |g1 − g0| × curve_scalar.
    double curve_scalar = 0.05;
    std::string background = "#ffffff";  ///< for --background and the PNG's fill

    /// Silhouettes thickest, creases next, curvature and strokes thinner,
    /// stipples small dots; hidden grey dashed, rough red.
    DrawingStyle();
    [[nodiscard]] Style& operator[](LayerId id) { return layers[static_cast<std::size_t>(id)]; }
    [[nodiscard]] const Style& operator[](LayerId id) const { return layers[static_cast<std::size_t>(id)]; }
};

/// A line with per-point visibility, as the engine returns it.
struct LineInput {
    const blackboard::FeatureLine* line;
    const std::vector<bool>* visible;
};

struct DrawingOptions {
    bool hidden = false;  ///< the hidden parts of lines in 7-hidden (dashed)
    bool rough = false;   ///< the rough lines in 8-rough
};

/// Geometry too small to draw: a segment shorter than this is merged into
/// the next one, a polyline shorter than kMinPolyline in total is dropped.
inline constexpr double kMinSegment = 0.05;   ///< pixels
inline constexpr double kMinPolyline = 0.5;   ///< pixels

/// The polyline without repeated points and segments shorter than
/// kMinSegment (the last point is kept); empty when what is left is
/// shorter than kMinPolyline or has fewer than two points.
std::vector<glm::dvec2> clean_polyline(const std::vector<glm::dvec2>& points);

/// The curved stroke of eqs 2.8–2.11 in object space from g0 to g1: the
/// offset d = n × scl × γ (n the outward unit normal, scl = |g1 − g0| ×
/// scalar, γ the curvature along the stroke) gives c1 = g0 − d, c2 = g0 + d,
/// c3 = g1 + d, c4 = g1 − d; the curve is moved by d so that it starts at
/// g0 and ends at g1, and bulges by 1.5 d at its middle: outwards where the
/// surface bends away from its normal (γ > 0, a sphere), inwards where
/// γ < 0, as the surface does; the bulge is at most a quarter of the chord
/// (|d| ≤ |g1 − g0| / 6), so that a stroke longer than the part it lies on
/// is thick bends with it instead of looping round it.
std::array<glm::dvec3, 4> curved_stroke(const glm::dvec3& g0, const glm::dvec3& g1, const glm::dvec3& normal,
                                        double curvature, double scalar);

/// All eight layers in kDocumentOrder. Visible runs of traced lines go to
/// their kind's layer, hidden runs to 7-hidden (when asked), rough lines to
/// 8-rough (when asked); the strokes' visible runs by their style to
/// 4-strokes (long, short, curved, dotted) or 5-stipples; the shaded
/// triangles, in the given order, to 6-shading filled with the mean of
/// their corners' colours.
Drawing make_drawing(const field::Camera& camera, const std::vector<LineInput>& lines,
                     std::span<const blackboard::Stroke> strokes, std::span<const blackboard::ShadedTriangle> shading,
                     const DrawingOptions& options, const DrawingStyle& style);

/// The lines alone, in the default style.
Drawing make_drawing(const field::Camera& camera, const std::vector<LineInput>& lines, const DrawingOptions& options);

}  // namespace smarticles::render
