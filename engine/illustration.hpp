#pragma once
// The illustration stage (§5.4–5.5, chapter 6): after the outlines are
// traced, smarticles lay strokes and stipples on the surface and the rough
// mesh's triangles take colour accents.
//
//   seeds     where paths start: the rough triangles (random barycentric
//             points, eq 6.1–6.3, as many as the family's density asks per
//             unit of area), points along the traced silhouettes a little
//             inside them (Fig 6.6), or seek pairs; only seeds that face the
//             eye and that the eye sees
//   paths     every seed a task on the agent loop: the registered "stroke"
//             behaviour (steering, §5.4) or "flock" (a team, §5.5), in
//             system iterations of a batch each, run as oneTBB tasks; a
//             path ends where the strokes committed by earlier iterations
//             are dense already (the density termination, §5.4.4)
//   strokes   a path drawn whole, as its subsets (every n-th step with m
//             either side, from a per-stroke random start, §6.2.3, §6.2.5),
//             or its points as dots or stipples (§6.2.2)
//   lighting  a stroke stays where n·l < lt, or n·l < rand(lt, ut) with the
//             random number keyed to the stroke (the same on every run and
//             thread count); back-facing points are dropped; near the
//             silhouette (|n·v| small) strokes are pruned with a keyed
//             probability (§6.2.5, §6.2.6)
//   visibility  hidden-line removal on the field, as for the lines (§6.2.7)
//   shading   colour accents on the rough mesh (engine/shading.hpp, §6.3)
//
// Deterministic: seeds, batches and random numbers depend on the run's seed
// and the seeds' order only.

#include "agents/smarticle.hpp"
#include "agents/steering.hpp"
#include "blackboard/blackboard.hpp"
#include "blackboard/feature.hpp"
#include "blackboard/illustration.hpp"
#include "engine/shading.hpp"
#include "engine/visibility.hpp"
#include "field/evaluation_counter.hpp"
#include "field/field.hpp"
#include "field/model.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace smarticles::agents {
class BehaviourRegistry;
}

namespace smarticles::engine {

class SmarticlePool;

/// Where a family's paths start.
enum class StrokeSeeds : std::uint8_t {
    mesh,        ///< random points of the rough mesh's triangles, by area
    silhouette,  ///< along the traced silhouettes, a little inside
    seek,        ///< from `start` to `target` (one stroke), or `count` strokes between two seek paths
};

/// The lighting thresholds of §6.2.6 on n·l (l towards the model's lights).
struct LightingThresholds {
    bool enabled = true;
    double lower = 0.0;  ///< lt: always drawn below this
    double upper = 0.5;  ///< ut: never drawn above this; between, by a keyed random number
};

/// A family of strokes: how their paths start, steer and end, and how
/// they are drawn.
struct StrokeFamily {
    std::string name = "strokes";  ///< for messages and logs
    blackboard::StrokeDirection direction = blackboard::StrokeDirection::principal1;
    blackboard::StrokeStyle style = blackboard::StrokeStyle::long_;
    /// The principal direction of centroid strokes (direction centroid).
    blackboard::StrokeDirection principal = blackboard::StrokeDirection::principal1;
    StrokeSeeds seeds = StrokeSeeds::mesh;
    /// Seeds per unit of surface area, in voxels: 1 is one seed per voxel
    /// face of surface (mesh seeds); along silhouettes, seeds per voxel of
    /// line length.
    double density = 1.0;
    std::size_t steps = 6;        ///< path steps each way (or one way for seek and flocks)
    double step_scale = 1.0;      ///< the path's step as a fraction of the tracing step
    double max_normal_angle_deg = 60.0;  ///< §5.4.4's start-normal limit (0: none)
    bool stop_at_curvature_sign = false;
    /// Dense-region termination: a path stops where the committed strokes
    /// have `spacing_limit` points within `spacing` voxels (0: never).
    double spacing = 0.35;
    std::size_t spacing_limit = 3;
    /// Short strokes from a path (§6.2.3): every n-th step with m steps
    /// either side (n = 0: the whole path is one stroke).
    std::size_t every = 0, half = 0;
    double wander = 0.5;          ///< wander's random vector, a fraction of the step
    agents::FlockWeights flock;   ///< flocking weights (a flock when any is non-zero)
    LightingThresholds lighting;
    /// Prune near the silhouette: where |n·v| < this, a stroke stays with
    /// probability |n·v| / this (keyed), §6.2.5 (0: no pruning).
    double silhouette_prune = 0.25;
    // seek strokes
    glm::dvec3 start{0.0}, target{0.0};
    glm::dvec3 start2{0.0}, target2{0.0};  ///< with count > 0: the second seek path; strokes between the two
    std::size_t count = 0;
};

/// What the illustration stage makes.
struct IllustrationOptions {
    std::vector<StrokeFamily> strokes;
    ShadingRequest shading;
    /// Shade every attribute label of the model in a colour of its own
    /// (palette_colour), blended by the contribution ratio (§6.3.2).
    bool shade_by_attr = false;
    /// Shade round the traced silhouettes (§6.3.1, Fig 6.8) in this colour
    /// (none: not).
    std::optional<glm::dvec3> shade_silhouettes;
    int shade_neighbourhood = 2;  ///< voxels, for shade_silhouettes
    /// Voxels along the longest axis of the finer polygonisation that seeds
    /// the strokes and carries the shading (0: twice the run's, at most
    /// 256): the run's rough mesh misses thin parts (§6.3's limit of using
    /// the polygonisation for colour, Fig 6.11).
    int resolution = 0;
    std::size_t batch = 256;      ///< stroke tasks per system iteration
    std::size_t max_strokes = 200000;  ///< budget: stroke tasks over the run
    [[nodiscard]] bool empty() const {
        return strokes.empty() && !shade_by_attr && !shade_silhouettes && shading.lines.empty() &&
               shading.primitives.empty();
    }
};

/// What the stage returns.
struct Illustration {
    std::vector<blackboard::Stroke> strokes;  ///< ids in order, each with visibility
    std::vector<blackboard::ShadedTriangle> shading;  ///< painter's order
    std::uint64_t tasks = 0, steps = 0, iterations = 0;
};

/// What the stage needs from the run.
struct IllustrationContext {
    const field::Model& model;
    const field::Field& field;
    blackboard::Blackboard& board;
    const agents::TracedIndex& traced;
    const agents::BehaviourRegistry& behaviours;
    SmarticlePool& pool;
    const Visibility& visibility;
    double step = 0.05;  ///< the run's tracing step
    double voxel = 0.1;
    std::uint64_t seed = 1;
    std::uint64_t first_task = 0;  ///< task numbers continue the run's
    int resolution = 20;           ///< the run's blackboard resolution
    field::EvaluationCounter* counter = nullptr;  ///< the run's, for the finer polygonisation
    const std::vector<blackboard::FeatureLine>& lines;  ///< the traced lines
    std::function<field::Evaluator&()> evaluator;       ///< the calling thread's evaluator
    std::function<bool()> stop;                         ///< asked between iterations
};

/// Options that cannot be used: what() names the place ("shading.primitives[0].attr: ...",
/// "strokes[1] ('hatching'): ...").
class IllustrationError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

/// Checks the options against the model before any work: the families'
/// ranges, the shading requests' labels and points.
/// @throw IllustrationError naming the place
void check_illustration(const IllustrationOptions& options, const field::Model& model, const field::Field& field);

/// Runs the illustration stage.
/// @throw std::invalid_argument for options out of range (naming the family)
Illustration illustrate(const IllustrationContext& context, const IllustrationOptions& options);

}  // namespace smarticles::engine
