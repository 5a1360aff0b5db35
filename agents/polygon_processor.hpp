#pragma once
// The first team of smarticles (§3.6.4, §5.3): the registered polygon roles
// (agents/behaviour.hpp; built in, three) scan the rough polygonisation's
// triangles in parallel and write feature points into their voxels:
//   silhouette finder  edges where n·V changes sign (eqs 5.1–5.3, V eq 2.17)
//   curvature finder   edges where the mean curvature changes sign (eq 5.4)
//   crease finder      edges whose end points' gradients differ by more
//                      than a threshold angle (§5.3.3); the crossing is
//                      found by bisection on the surface between them
// Silhouette and curvature crossings on an edge that crosses a crease are
// treated as the crease (§5.3.2). Crossings are chained across neighbouring
// triangles (which share mesh edges) into polylines of stage `rough`.

#include "agents/behaviour.hpp"
#include "blackboard/blackboard.hpp"
#include "blackboard/feature.hpp"
#include "agents/surface_probe.hpp"
#include "field/evaluator.hpp"
#include "field/model.hpp"

#include <cstdint>
#include <functional>
#include <vector>

namespace smarticles::agents {

struct PolygonProcessingOptions {
    double crease_angle_deg = 30.0;  ///< gradient angle above which an edge may cross a discontinuity
    double confirm_angle_deg = 3.0;  ///< ... confirmed when the bisection's final bracket keeps this angle
    int crease_steps = 24;           ///< bisection steps for a crease crossing
    int surface_steps = 8;           ///< cap on Newton steps back to the surface (SPEC §2.4)
    /// Also search the narrow edges (normals less than the crease angle
    /// apart) whose normal does not bend as the vertices' curvature
    /// predicts: shallow creases.
    bool shallow_creases = true;
    /// A vertex is flat (its sign of H means nothing) when |H| is below this
    /// over the model's bounding-box diagonal and |K| below its square; an
    /// edge with a flat end has no sign change. Scaled to the model, so the
    /// same for every --res.
    double flat_curvature_scale = 0.25;
    /// A run's own evaluation counter (null: only the Field's).
    field::EvaluationCounter* counter = nullptr;
    /// Where the roles come from (null: the built-in ones).
    const BehaviourRegistry* behaviours = nullptr;
    /// Asked between blocks of voxels (kStopBlock), from any thread: once it
    /// says true the roles scan no further voxels and the rough features
    /// hold what was found until then (a run's budget or interruption).
    /// Empty: never stop.
    std::function<bool()> stop;
};

/// Voxels a role scans between two questions to PolygonProcessingOptions::stop.
inline constexpr std::size_t kStopBlock = 8;

struct RoughFeatures {
    std::vector<blackboard::FeatureLine> lines;  ///< stage rough, in a deterministic order
    std::size_t silhouette_points = 0;
    std::size_t curvature_points = 0;
    std::size_t crease_points = 0;
    bool stopped = false;  ///< the stop predicate ended the scan before every voxel was scanned
};

/// @brief Runs the three polygon-processing roles over every voxel of the
/// board, or, when options.stop says so, over the voxels scanned until then.
RoughFeatures process_polygons(const field::Field& field, blackboard::Blackboard& board,
                               const field::Camera& camera, const PolygonProcessingOptions& options = {});

}  // namespace smarticles::agents
