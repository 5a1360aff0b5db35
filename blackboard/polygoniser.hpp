#pragma once
// The manager's rough polygonisation (§2.2.3 [GWW86], §3.6.4): a
// continuation method over the blackboard's voxels with marching
// tetrahedra (the Kuhn split of each cube into six tetrahedra around its main
// diagonal, which is unambiguous and consistent across shared faces).
//
// Seeds: from every primitive's skeleton the field is sampled along 14
// directions until it crosses iso, so every connected component with a
// primitive reaching it is found. From the seeds the surface is followed
// across voxel faces whose corners straddle iso; only surface voxels are
// created.
//
// Parallel and deterministic: the frontier is processed in rounds. In each
// round the missing corner samples and edge crossings are computed by TBB
// tasks (each with its own evaluator), then the round's voxels are built and
// inserted into the blackboard concurrently. Every corner and edge is
// computed once from its own end points, and the next frontier is sorted,
// so the voxels and triangles are the same for any thread count.

#include "blackboard/blackboard.hpp"
#include "field/field.hpp"

#include <cstdint>
#include <functional>

namespace smarticles::blackboard {

struct PolygoniserOptions {
    /// Refine edge crossings on the field (safeguarded Newton's method from
    /// the root of the edge's cubic through the corner values and slopes,
    /// about 3 evaluations per crossing); false: plain linear interpolation
    /// of the corner values (§2.2.3 discusses both).
    bool refine = true;
    int refine_steps = 30;          ///< cap on refinement iterations per edge
    double refine_tolerance = 1e-12; ///< stop when |f − iso| falls below this
    bool curvature = true;          ///< mean and Gaussian curvature at vertices (from the crossing's last evaluation)
    std::size_t max_voxels = 4'000'000;  ///< explicit limit; exceeding it throws
    /// A run's own evaluation counter (null: only the Field's).
    field::EvaluationCounter* counter = nullptr;
    /// Asked between rounds: true stops the polygonisation with the voxels
    /// made so far (a run being stopped). Null: never.
    std::function<bool()> stop;
};

struct PolygonisationStats {
    std::size_t seeds = 0;      ///< seed voxels found from the primitives
    std::size_t rounds = 0;     ///< frontier rounds
    std::size_t voxels = 0;     ///< surface voxels created
    std::size_t triangles = 0;
    std::size_t vertices = 0;   ///< distinct vertices (edge crossings)
    std::uint64_t field_evaluations = 0;
};

/// @brief Polygonises the field into the blackboard.
/// @throw std::length_error when more than options.max_voxels surface voxels appear
PolygonisationStats polygonise(const field::Field& field, Blackboard& board, const PolygoniserOptions& options = {});

}  // namespace smarticles::blackboard
