#pragma once
// Completeness from the BlobTree, for creases (§3.6: the rough
// polygonisation only seeds the search). A union, intersection or
// difference is not smooth: where two of its operands' surfaces meet, and
// that meeting is on the model's surface, there is a crease. A crease
// narrower than the blackboard's voxels (a band round a boiler, a window cut
// in a sheet, a pin standing on a wheel) leaves no rough line. The tree says
// where to look, though: for each pair of operands whose bounds overlap,
// points on one operand's surface (followed out from its primitives'
// skeletons) are pulled onto both operands' surfaces at once by Newton's
// method on the two fields (the least-norm step), and kept when they are on
// the model's surface with the operands' normals at least the crease angle
// apart. Those points become crease candidates like the rough lines'.

#include "field/evaluator.hpp"

#include <functional>
#include <optional>
#include <span>
#include <utility>
#include <vector>

namespace smarticles::engine {

struct CreaseSeedRules {
    double voxel = 1.0;
    /// Operand pairs of which one is narrower than this many voxels get
    /// seeds; the polygonisation resolves the others.
    double small = 4.0;
    double crease_angle = 0.5235987755982988;  ///< radians the surface turns across the crease, at least (30°)
    double min_scale = 0.0;            ///< the smallest feature scale given (the tracer's finest step / 2)
    double spacing = 2.0;              ///< skeleton samples about this many voxels apart (at most)
    std::size_t per_primitive = 16;    ///< skeleton samples per primitive at most
    std::size_t per_pair = 48;         ///< seeds kept per operand pair at most
    std::size_t max_pairs = 20'000;    ///< operand pairs over the whole model (a documented bound on the cost)
    std::size_t max_seeds = 50'000;    ///< over the whole model
    int bisection_steps = 12;          ///< per crossing of the operand's surface
    int newton_steps = 16;             ///< per pull onto the crease
    /// Pairs whose surfaces' bounds are apart meet in no crease: not
    /// searched (unless under a blend, where the sum makes up the rest).
    bool skip_apart = true;
};

struct CreaseSeeds {
    std::vector<glm::dvec3> points;  ///< on a crease of the surface, in tree order, no two within 2 × scale
    /// The size of the feature each lies on: a twentieth of the support
    /// width of the primitive it came from (a quarter of a lone primitive's
    /// surface radius), so that the tracer's steps follow a crease as small
    /// as the primitive.
    std::vector<double> scales;
    std::size_t pairs = 0;           ///< operand pairs searched
};

/// Seeds on the creases where the operands of every union, intersection and
/// difference meet, in tree order whatever the threads; `evaluator` gives
/// each thread its own.
CreaseSeeds crease_seeds(const field::Field& field, const std::function<field::Evaluator&()>& evaluator,
                         const CreaseSeedRules& rules);

/// The pairs (i, j), i < j, of `boxes` whose common box is not empty, in
/// that order (the operands of one operator whose bounds meet): a sweep
/// along x, not every pair (a union of 2 000 balls has 2 M pairs; on one
/// thread the search for pairs takes 8 ms instead of 17).
std::vector<std::pair<std::uint32_t, std::uint32_t>> overlapping_pairs(std::span<const field::Box> boxes);

}  // namespace smarticles::engine
