#pragma once
// What a voxel of the blackboard holds (§3.6.2). A Voxel is plain data: the
// Blackboard guards it with its shard's lock, and every access goes through
// Blackboard::read or Blackboard::update.

#include "blackboard/feature.hpp"
#include "blackboard/running_stats.hpp"
#include "blackboard/voxel_key.hpp"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace smarticles::blackboard {

/// A field sample: value and gradient, with curvature where it was computed.
struct SamplePoint {
    glm::dvec3 position{0.0};
    double value = 0.0;
    glm::dvec3 gradient{0.0};
    double mean_curvature = 0.0;
    double gaussian_curvature = 0.0;
};

/// A triangle of the initial polygonisation, its vertices indexing
/// Voxel::vertices; `edges` are the grid edges the vertices lie on (which
/// weld the mesh across voxels).
struct Triangle {
    std::array<std::uint32_t, 3> v{};
};

/// A path sub-segment a smarticle reported when it left the voxel (§4.3.1).
struct PathSegment {
    std::uint64_t smarticle = 0;
    FeatureKind kind = FeatureKind::user;
    std::vector<SamplePoint> steps;
};

/// What smarticles wrote into a voxel while they ran (§3.6.3), each entry
/// with its order key (task, team member, sequence). Written concurrently
/// under the shard's lock, in whatever order the threads reach it; the
/// manager's commit sorts it by the keys and folds it into the voxel, and
/// nobody decides on it before.
struct Inbox {
    std::vector<std::pair<std::uint64_t, PathSegment>> segments;
    std::vector<std::pair<std::uint64_t, FeaturePoint>> points;
    [[nodiscard]] bool empty() const { return segments.empty() && points.empty(); }
};

/// Tallies of what happened in a voxel (§3.5.2).
struct Tallies {
    /// Smarticles in the voxel now: changed live as smarticles enter and
    /// leave (it is back to 0 between system iterations); never decided on.
    std::int32_t smarticles_present = 0;
    std::uint64_t smarticles_visited = 0;  ///< smarticles that ever entered
    std::uint64_t samples = 0;             ///< field samples taken inside
    std::uint64_t feature_points = 0;      ///< feature points identified inside
};

/// Workload, workdone and priority terms (§3.5, SPEC §2.4).
struct PriorityTerms {
    double psi_c = 0.0;      ///< ψᶜ, Table 3.2
    double theta = 0.0;      ///< θ_i, the largest angle between gradients in the voxel (radians)
    double psi_g = 0.0;      ///< ψᵍ, eq 3.1
    double psi_d = 0.0;      ///< ψᵈ, the normalised local LOD
    double psi = 0.0;        ///< ψ, eq 3.2
    double sigma = 0.0;      ///< σ, eq 3.3
    double sigma_g = 0.0;    ///< σᵍ, eq 3.4
    double psi_prime = 0.0;  ///< ψ′, eq 3.5
    double phi = 0.0;        ///< Φ, eq 3.6 as SPEC §2.4 reads it
};

struct Voxel {
    VoxelKey key;
    std::uint64_t id = 0;      ///< deterministic: derived from the key
    glm::dvec3 origin{0.0};    ///< back bottom left corner (§3.6.1)
    // What the priorities read, together: every commit reads and writes
    // them on every voxel near the work.
    int corners_inside = 0;
    double lod = 0.5;  ///< local level of detail, normalised to [0, 1]
    Tallies tallies;
    PriorityTerms priority;

    std::array<SamplePoint, 8> corners{};  ///< corner bit 0: +x, bit 1: +y, bit 2: +z
    bool corners_sampled = false;

    std::vector<SamplePoint> vertices;       ///< polygon vertices
    /// The field's Hessian at each vertex, when the polygoniser took the
    /// curvature (empty otherwise).
    std::vector<glm::dmat3> vertex_hessians;
    std::vector<GridEdge> vertex_edges;      ///< grid edge of each vertex
    std::vector<Triangle> triangles;
    std::vector<PathSegment> segments;
    std::vector<FeaturePoint> feature_points;

    SampleStats corner_stats, vertex_stats, path_stats;
    /// Unit gradients seen in the voxel (corners, vertices, then a bounded
    /// number of path steps), for θ_i.
    std::vector<glm::dvec3> gradient_directions;
    Inbox inbox;

    /// Adds a unit gradient to θ_i (kept up to `kMaxDirections`).
    void add_gradient_direction(const glm::dvec3& g);
    static constexpr std::size_t kMaxDirections = 96;
};

}  // namespace smarticles::blackboard
