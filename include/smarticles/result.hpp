#pragma once
/// @file
/// @brief What a run returns: lines with per-point visibility, statistics,
/// and whether the run was stopped early.

#include <smarticles/camera.hpp>
#include <smarticles/vec.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles {

/// @brief The kind of feature a line follows.
enum class LineKind : std::uint8_t {
    silhouette,  ///< where the surface turns away from the eye (n·V = 0)
    crease,      ///< a discontinuity of the gradient (a sharp CSG junction)
    curvature,   ///< a sign change of the mean curvature
    user,        ///< a line a request asked for
};

/// @brief How a line was found.
enum class Stage : std::uint8_t {
    rough,   ///< an approximation from the rough polygonisation
    traced,  ///< traced by smarticles on the surface
};

/// @brief "silhouette", "crease", "curvature" or "user", as in features.json.
std::string_view to_string(LineKind kind);
/// @brief "rough" or "traced", as in features.json.
std::string_view to_string(Stage stage);

/// @brief A point of a line.
struct LinePoint {
    Vec3 position{};       ///< on the surface and on the feature (traced lines)
    bool visible = true;   ///< not hidden by the surface from the camera
};

/// @brief A polyline along a feature.
struct Line {
    std::size_t id = 0;                ///< index in Result::lines (in events: the event's ordinal)
    LineKind kind = LineKind::silhouette;  ///< what the line follows
    Stage stage = Stage::traced;       ///< rough or traced
    bool closed = false;               ///< the last point joins the first
    std::vector<LinePoint> points{};     ///< in order along the line
};

/// What one stage of a run cost.
struct StageCost {
    std::uint64_t field_evals = 0;  ///< field evaluations in the stage
    double seconds = 0.0;           ///< wall-clock time of the stage
};

/// The stages of a run, in the order of Stats::stages (and their names in
/// features.json's `stats.stages`).
inline constexpr std::array<const char*, 6> kStageNames{"polygonise", "polygon_processing", "tracing", "exploration",
                                                       "visibility", "illustration"};

/// @brief The cost and size of a run.
struct Stats {
    std::uint64_t field_evals = 0;  ///< field evaluations of this run (the thesis's cost measure)
    double wall_seconds = 0.0;      ///< wall-clock time of the run
    int threads = 1;                ///< threads the run was allowed
    std::uint64_t seed = 1;         ///< the run's seed
    std::uint64_t smarticles = 0;   ///< distinct smarticles created
    std::uint64_t steps = 0;        ///< smarticle steps
    std::size_t voxels = 0;         ///< blackboard voxels
    std::size_t tasks = 0;          ///< smarticle tasks run
    std::size_t iterations = 0;     ///< system iterations
    /// Points on the paths of every line-tracing task (before what lines
    /// traced earlier cover is cut away), and points of the traced lines
    /// returned: their ratio is what tracing wasted.
    std::uint64_t points_traced = 0;
    std::uint64_t points_kept = 0;    ///< points of the traced lines returned
    /// Cost by stage (kStageNames); the stages' field_evals add up to field_evals.
    std::array<StageCost, 6> stages{};
};

/// @brief How a stroke is drawn.
enum class StrokeStyle : std::uint8_t {
    long_,    ///< a polyline through every point
    dotted,   ///< a dot at every point
    stipple,  ///< a stipple at every point
    short_,   ///< a short polyline
    curved,   ///< a cubic Bézier from the first to the last point, bent by the surface's curvature
};

/// @brief What steered the path a stroke comes from.
enum class StrokeDirection : std::uint8_t {
    principal1,  ///< the first principal direction of curvature
    principal2,  ///< the second principal direction
    contour,     ///< across the view vector
    horizontal,  ///< a plane through the start, horizontal in the view
    vertical,    ///< ... vertical in the view
    diagonal,    ///< ... diagonal in the view
    wander,      ///< a smoothly random heading
    seek,        ///< towards a target point
    between,     ///< a seek stroke between two seek paths
    centroid,    ///< a short stroke along a principal direction at a mesh point
};

/// @brief "long", "dotted", "stipple", "short" or "curved", as in features.json.
std::string_view to_string(StrokeStyle style);
/// @brief "principal1", …, "centroid", as in features.json.
std::string_view to_string(StrokeDirection direction);

/// @brief A stroke or a run of stipples the illustration laid on the surface.
struct Stroke {
    std::size_t id = 0;                 ///< index in Result::strokes
    StrokeStyle style = StrokeStyle::long_;                   ///< how it is drawn
    StrokeDirection direction = StrokeDirection::principal1;  ///< what steered its path
    std::vector<LinePoint> points{};    ///< on the surface, in order, with visibility
    std::vector<Vec3> normals{};        ///< the outward unit normal at each point
    double curvature = 0.0;             ///< normal curvature along the stroke at its middle (curved strokes)
    double light = 0.0;                 ///< n·l at its middle point (1 without lights)
};

/// @brief A triangle of the rough mesh with a colour accent: an RGB colour
/// (0–1) at each corner.
struct ShadedTriangle {
    std::array<Vec3, 3> corners{};      ///< in object space, near the surface
    std::array<Vec3, 3> colours{};      ///< RGB 0–1 at each corner
    std::array<double, 3> weights{};    ///< how much of the accent each corner keeps (1: all, 0: background)
};

/// @brief The result of Model::run(): self-contained, so that it can be
/// drawn and written without the model.
struct Result {
    std::string model{};        ///< the model's name
    Camera camera{};            ///< the camera the lines were traced and tested for
    std::vector<Line> lines{};  ///< rough lines first, then traced ones
    /// The illustration's strokes and stipples (RunOptions::style), with visibility.
    std::vector<Stroke> strokes{};
    /// The illustration's colour accents, in painter's order (farthest first).
    std::vector<ShadedTriangle> shading{};
    Stats stats{};              ///< what the run cost
    /// The run stopped before it was done (a budget, the stop flag or a
    /// callback); `lines` hold what was traced until then, with visibility.
    bool partial = false;
    /// Why, when partial: "max_evals", "time_limit" or "stopped".
    std::string stop_reason{};

    /// @brief The number of lines of a kind and stage.
    [[nodiscard]] std::size_t count(LineKind kind, Stage stage = Stage::traced) const;
};

}  // namespace smarticles
