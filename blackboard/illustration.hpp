#pragma once
// The illustration's elements in object space (§5.4–5.5, chapter 6): strokes
// laid by smarticles along steering and flocking paths, and the colour
// accents of the rough mesh's triangles. The engine makes them; render/
// projects and draws them.

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace smarticles::blackboard {

/// How a stroke is drawn (§6.2).
enum class StrokeStyle : std::uint8_t {
    long_,    ///< a polyline through every point
    dotted,   ///< a small dot at every point
    stipple,  ///< a stipple at every point (wander paths)
    short_,   ///< a short polyline (a subset of a path, or a centroid stroke)
    curved,   ///< a cubic Bézier from the first to the last point, bent by the curvature (eqs 2.8–2.11)
};
inline constexpr std::size_t kStrokeStyles = 5;

/// What steered the path a stroke comes from (§5.4).
enum class StrokeDirection : std::uint8_t {
    principal1,  ///< first principal direction of curvature (of the larger curvature)
    principal2,  ///< second principal direction
    contour,     ///< the contour direction: tangent, perpendicular to the view vector
    horizontal,  ///< the plane through the start, horizontal in the view
    vertical,    ///< ... vertical in the view
    diagonal,    ///< ... diagonal in the view
    wander,      ///< truncated random steering
    seek,        ///< from a start towards a target point
    between,     ///< a seek stroke between two other strokes
    centroid,    ///< a short stroke at a rough triangle's centroid along a principal direction
};
inline constexpr std::size_t kStrokeDirections = 10;

inline std::string_view to_string(StrokeStyle s) {
    switch (s) {
    case StrokeStyle::long_: return "long";
    case StrokeStyle::dotted: return "dotted";
    case StrokeStyle::stipple: return "stipple";
    case StrokeStyle::short_: return "short";
    case StrokeStyle::curved: return "curved";
    }
    return "?";
}

inline std::string_view to_string(StrokeDirection d) {
    switch (d) {
    case StrokeDirection::principal1: return "principal1";
    case StrokeDirection::principal2: return "principal2";
    case StrokeDirection::contour: return "contour";
    case StrokeDirection::horizontal: return "horizontal";
    case StrokeDirection::vertical: return "vertical";
    case StrokeDirection::diagonal: return "diagonal";
    case StrokeDirection::wander: return "wander";
    case StrokeDirection::seek: return "seek";
    case StrokeDirection::between: return "between";
    case StrokeDirection::centroid: return "centroid";
    }
    return "?";
}

inline std::optional<StrokeStyle> stroke_style_from(std::string_view s) {
    for (std::size_t i = 0; i < kStrokeStyles; ++i)
        if (to_string(static_cast<StrokeStyle>(i)) == s) return static_cast<StrokeStyle>(i);
    return std::nullopt;
}

inline std::optional<StrokeDirection> stroke_direction_from(std::string_view s) {
    for (std::size_t i = 0; i < kStrokeDirections; ++i)
        if (to_string(static_cast<StrokeDirection>(i)) == s) return static_cast<StrokeDirection>(i);
    return std::nullopt;
}

/// A stroke: points on the surface in order along it.
struct Stroke {
    std::uint32_t id = 0;
    StrokeStyle style = StrokeStyle::long_;
    StrokeDirection direction = StrokeDirection::principal1;
    std::vector<glm::dvec3> points;
    std::vector<glm::dvec3> normals;  ///< unit outward normal (−∇f/|∇f|) at each point
    std::vector<bool> visible;        ///< per point, from hidden line removal (filled by the engine)
    /// Normal curvature of the surface along the stroke at its middle point
    /// (1/length; positive where the surface bends away from its outward
    /// normal, as on a sphere): how much a curved stroke bends.
    double curvature = 0.0;
    /// n·l at the stroke's middle point (the lighting that chose it), for
    /// a width or tone by light; 0 when no light was consulted.
    double light = 0.0;
};

/// A triangle of the rough mesh with a colour accent (§6.3): an RGB colour
/// (components 0–1) at each corner, blended towards the background.
struct ShadedTriangle {
    std::array<glm::dvec3, 3> corners{};
    std::array<glm::dvec3, 3> colours{};
    /// How much of the accent each corner keeps (1: the user's colour, 0:
    /// the background), so that a drawing may fade it instead of mixing.
    std::array<double, 3> weights{};
};

}  // namespace smarticles::blackboard
