#pragma once
// Completeness from the BlobTree (§3.6: the rough polygonisation only seeds
// the search). A primitive thinner than a few voxels may fall between the
// blackboard's corners, and then no rough line and no voxel says it is
// there. Its skeleton and support are known, though: from points along the
// skeleton the field is followed outwards, across the viewing direction,
// to the surface, where the silhouette of a tube, a ball or a slab's rim
// lies. Those points become silhouette candidates like the rough lines'.

#include "field/evaluator.hpp"
#include "field/model.hpp"

#include <functional>
#include <optional>
#include <vector>

namespace smarticles::engine {

struct PrimitiveSeedRules {
    double voxel = 1.0;
    /// Primitives whose support is narrower than this many voxels across get
    /// seeds; the polygonisation resolves the others.
    double small = 6.0;
    double spacing = 2.0;                 ///< skeleton samples about this many voxels apart
    std::size_t per_primitive = 16;       ///< skeleton samples per primitive at most
    std::size_t max_seeds = 200'000;      ///< over the whole model (a documented bound on the cost)
    int bisection_steps = 12;             ///< per surface crossing
    double min_scale = 0.0;               ///< the smallest feature scale given (the tracer's finest step / 2)
};

struct PrimitiveSeeds {
    std::vector<glm::dvec3> points;  ///< on the surface (to the bisection's precision), in primitive order
    /// The size of the feature each lies on (a fifth of its primitive's
    /// support width, about half the radius of a lone primitive's surface).
    std::vector<double> scales;
    std::size_t primitives = 0;      ///< primitives that were small enough
};

/// @brief The first crossing of iso along x + t·u, t in (0, reach], by the
/// field of `tape` (the whole tree's where it is null): bracketed by steps
/// of a quarter of the reach, from x on the side `inside` says, and narrowed
/// by `steps` bisections; nullopt when the field stays on that side.
std::optional<glm::dvec3> first_crossing(field::Evaluator& ev, const field::Tape* tape, const glm::dvec3& x,
                                         const glm::dvec3& u, double reach, bool inside, int steps);

/// Seeds on the surface around every small primitive's skeleton, in
/// primitive order whatever the threads; `evaluator` gives each thread its own.
PrimitiveSeeds primitive_seeds(const field::Field& field, const field::Camera& camera,
                               const std::function<field::Evaluator&()>& evaluator, const PrimitiveSeedRules& rules);

}  // namespace smarticles::engine
