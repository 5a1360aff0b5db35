#pragma once
// Workload, workdone and priority of a voxel (§3.5, eqs 3.1–3.6, Table 3.2),
// as SPEC §2.4 reads them:
//   ψᶜ   Table 3.2 from the corners inside
//   ψᵍ = θ_i / Θ_max                                  (3.1)
//   ψᵈ   the voxel's LOD, normalised so that its maximum is 1
//   ψ  = (ψᶜ + ψᵍ + ψᵈ) / (ψᶜ_max + ψᵍ_max + ψᵈ_max) (3.2)
//   σ  = samples_i / samples_max                      (3.3)
//   σᵍ = ψᵍ / 2^μ_i, μ_i the feature points in i      (3.4)
//   ψ′ = (ψᶜ + σᵍ + ψᵈ) / (ψᶜ_max + ψᵍ_max + ψᵈ_max) (3.5)
//   Φ  = ψ′ − ψ′ · σ                                  (3.6)
// with the maxima taken over the voxel's neighbourhood (§3.3). With no
// feature points σᵍ = ψᵍ, so ψ′ = ψ and Φ = ψ − ψ·σ, the printed eq 3.6.

#include "blackboard/voxel.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace smarticles::blackboard {

class Blackboard;

/// ψᶜ of Table 3.2 (0 for 0 or 8 corners inside).
double corner_workload(int corners_inside);

/// What the priority of one voxel depends on.
struct WorkloadInput {
    int corners_inside = 0;
    double theta = 0.0;  ///< largest angle between gradients in the voxel
    double lod = 0.5;    ///< normalised local LOD in [0, 1]
    std::uint64_t feature_points = 0;
    std::uint64_t samples = 0;
};

/// Maxima over a neighbourhood.
struct NeighbourhoodMaxima {
    double psi_c = 0.0;
    double theta = 0.0;
    double psi_d = 1.0;  ///< the normalised LOD scale: its maximum is 1
    double samples = 0.0;
};

NeighbourhoodMaxima neighbourhood_maxima(std::span<const WorkloadInput> voxels);

PriorityTerms compute_priority(const WorkloadInput& voxel, const NeighbourhoodMaxima& maxima);

/// The inputs a voxel holds now.
WorkloadInput workload_input(const Voxel& v);

/// Recomputes the priority terms of the given voxels, each against the
/// maxima of its own neighbourhood of radius n (all voxels within n in
/// every axis). Returns nothing; the terms are stored in the voxels.
void update_priorities(Blackboard& board, std::span<const VoxelKey> voxels, int n);

/// The voxels of the board within n (in every axis) of any of `changed`,
/// sorted: those whose terms can differ when only the `changed` voxels'
/// inputs did (every term is a voxel's own input or a maximum over its
/// neighbourhood), so that updating them gives what updating every voxel
/// gives.
std::vector<VoxelKey> within_neighbourhoods(const Blackboard& board, std::span<const VoxelKey> changed, int n);

/// The dense grid's arrays, kept from one update to the next: a run's
/// manager keeps one, so that its updates allocate (and the system clears
/// fresh pages) only when the grid grows.
struct PriorityScratch {
    /// A grid cell's neighbourhood maxima (zero where no voxel is).
    struct Cell {
        double psi_c = 0.0, theta = 0.0, samples = 0.0;
        friend bool operator==(const Cell&, const Cell&) = default;
    };
    std::vector<Cell> cells, pass;
    std::vector<char> marks, marks_pass;
    /// The maxima held from one update to the next: over a grid of the
    /// whole board, every voxel's inputs and every cube's maxima. The inputs
    /// only grow (samples, gradient angles; the corners are fixed), so an
    /// update raises the maxima over the changed voxels' cubes alone rather
    /// than sweeping the board. An input that shrank, or a changed voxel
    /// whose cube leaves the grid, builds it again from the board.
    /// A scratch that holds maxima serves one board, and each update must
    /// list every voxel whose inputs changed since the one before.
    struct Held {
        VoxelKey lo{0, 0, 0};
        std::int64_t dims[3] = {0, 0, 0};
        int n = -1;  ///< the radius the maxima are of (-1: none held)
        std::vector<Cell> inputs, maxima;
        std::size_t builds = 0;  ///< how often the grid was built from the board
    } held;
};

/// What update_priorities(board, within_neighbourhoods(board, changed, n), n)
/// does, to the last bit, in a few passes over a dense grid of the board
/// rather than a list of keys (the sparse way where the grid would be too
/// large): after a commit, only the `changed` voxels' inputs differ.
/// `scratch`, when given, lends its arrays.
void update_priorities_around(Blackboard& board, std::span<const VoxelKey> changed, int n,
                              PriorityScratch* scratch = nullptr);

}  // namespace smarticles::blackboard
