#pragma once
// Settings and results shared by the tracing behaviours.

#include "agents/smarticle.hpp"
#include "field/model.hpp"

#include <optional>
#include <vector>

namespace smarticles::agents {

struct TraceSettings {
    double step = 0.05;            ///< κ_step, from the LOD
    double crease_angle = 0.5236;  ///< straddle threshold of the rough stage (radians), 30°
    /// Straddle threshold between consecutive steps of a path: a smaller
    /// angle than the rough stage's, since steps are short; every hit is
    /// confirmed by bisection.
    double step_straddle_angle = 0.1309;  ///< 7.5°
    double confirm_angle = 0.0524;        ///< 3°: a discontinuity still there at the bisection's precision
    double precision = 1e-6;       ///< bracket length at which a discontinuity is located
    double zero_tolerance = 1e-6;  ///< |n·V| (or |H| scaled) the correctors aim for
    /// Curvature below which a part counts as flat (|H| and √|K|, 1/length):
    /// the sign of H there means nothing. A curvature line starts only where
    /// |H| half a step to either side of it is at least this, with opposite
    /// signs, and goes on while it is at least `flat_hysteresis` times this.
    double flat_curvature = 0.0;
    double flat_hysteresis = 0.5;
    int surface_steps = 12;        ///< cap on Newton steps per surface correction
    int corrector_steps = 16;      ///< cap on corrector iterations per step
    double explore_length = 0.1;   ///< how far an explorer walks each way
    /// How far a silhouette's first snap may move from its seed (0: as far
    /// as its iterations go). A seed is a rough point a voxel from its line
    /// at most; a snap that goes further has found another line.
    double seed_reach = 0.0;
    Criteria criteria;             ///< termination criteria (max steps, loop, traced, bounds)
    /// criteria.traced_radius for the teams on creases (0: the same).
    double crease_traced_radius = 0.0;
    /// For the teams on silhouettes: a committed silhouette of another part
    /// (SurfacePoint::part) stops them only within this (0: every part
    /// within criteria.traced_radius). Two balls' silhouettes run side by
    /// side closer than half a step.
    double silhouette_other_part_radius = 0.0;
};

/// The discontinuity between two surface points a tracer found either side
/// of one, located as every tracer locates the creases it meets:
/// find_discontinuity at the settings' confirmation angle and precision,
/// closing in with the two ends' tangent planes once the bracket has halved.
inline std::optional<Discontinuity> locate_crease(field::Evaluator& ev, const SurfacePoint& a, const SurfacePoint& b,
                                                  const TraceSettings& s) {
    return find_discontinuity(ev, a, b, s.confirm_angle, s.precision, s.surface_steps, 40, true);
}

/// A traced outline: points on the surface along the feature.
struct TraceOutcome {
    std::vector<SurfacePoint> points;
    bool closed = false;
    Termination forward = Termination::none;
    Termination backward = Termination::none;
};

}  // namespace smarticles::agents
