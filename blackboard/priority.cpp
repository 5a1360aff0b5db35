#include "blackboard/priority.hpp"

#include "blackboard/blackboard.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace smarticles::blackboard {

double corner_workload(int inside) {
    switch (inside) {
    case 1: case 7: return 0.25;
    case 2: case 6: return 0.50;
    case 3: case 5: return 0.75;
    case 4: return 1.00;
    default: return 0.0;
    }
}

NeighbourhoodMaxima neighbourhood_maxima(std::span<const WorkloadInput> voxels) {
    NeighbourhoodMaxima m;
    for (const WorkloadInput& v : voxels) {
        m.psi_c = std::max(m.psi_c, corner_workload(v.corners_inside));
        m.theta = std::max(m.theta, v.theta);
        m.samples = std::max(m.samples, static_cast<double>(v.samples));
    }
    return m;
}

PriorityTerms compute_priority(const WorkloadInput& v, const NeighbourhoodMaxima& m) {
    PriorityTerms p;
    p.theta = v.theta;
    p.psi_c = corner_workload(v.corners_inside);
    p.psi_g = m.theta > 0.0 ? v.theta / m.theta : 0.0;           // (3.1)
    p.psi_d = m.psi_d > 0.0 ? v.lod / m.psi_d : 0.0;
    const double psi_g_max = m.theta > 0.0 ? 1.0 : 0.0;            // max of θ/Θ_max is 1
    const double denom = m.psi_c + psi_g_max + m.psi_d;
    p.psi = denom > 0.0 ? (p.psi_c + p.psi_g + p.psi_d) / denom : 0.0;  // (3.2)
    p.sigma = m.samples > 0.0 ? static_cast<double>(v.samples) / m.samples : 0.0;  // (3.3)
    p.sigma_g = p.psi_g / std::ldexp(1.0, static_cast<int>(std::min<std::uint64_t>(v.feature_points, 1000)));  // (3.4)
    p.psi_prime = denom > 0.0 ? (p.psi_c + p.sigma_g + p.psi_d) / denom : 0.0;  // (3.5)
    p.phi = p.psi_prime - p.psi_prime * p.sigma;                                // (3.6), SPEC §2.4
    return p;
}

WorkloadInput workload_input(const Voxel& v) {
    WorkloadInput in;
    in.corners_inside = v.corners_inside;
    in.theta = v.priority.theta;
    in.lod = v.lod;
    in.feature_points = v.tallies.feature_points;
    in.samples = v.tallies.samples;
    return in;
}

namespace {

// The three neighbourhood maxima of one grid cell (zero where no voxel is).
struct CellMaxima {
    double psi_c = 0.0, theta = 0.0, samples = 0.0;
    void take(const CellMaxima& o) {
        psi_c = std::max(psi_c, o.psi_c);
        theta = std::max(theta, o.theta);
        samples = std::max(samples, o.samples);
    }
};

/// Above this many cells the dense grid is not worth it.
constexpr std::size_t kMaxDenseCells = std::size_t{1} << 26;

}  // namespace

void update_priorities(Blackboard& board, std::span<const VoxelKey> voxels, int n) {
    if (voxels.empty()) return;
    // Read every input first, then write: each voxel's terms depend on its
    // neighbours' inputs as they were, whatever the order. The maxima over
    // the cube of radius n are separable: a running maximum along i, then
    // j, then k over a dense grid that covers the voxels and their
    // neighbourhoods gives every cube's maxima in O(cells · n).
    VoxelKey lo = voxels[0], hi = voxels[0];
    for (const VoxelKey& v : voxels) {
        lo = {std::min(lo.i, v.i), std::min(lo.j, v.j), std::min(lo.k, v.k)};
        hi = {std::max(hi.i, v.i), std::max(hi.j, v.j), std::max(hi.k, v.k)};
    }
    lo = lo + VoxelKey{-n, -n, -n};
    hi = hi + VoxelKey{n, n, n};
    const std::size_t nx = static_cast<std::size_t>(hi.i - lo.i) + 1, ny = static_cast<std::size_t>(hi.j - lo.j) + 1,
                      nz = static_cast<std::size_t>(hi.k - lo.k) + 1;
    std::vector<PriorityTerms> terms(voxels.size());
    std::vector<WorkloadInput> self(voxels.size());
    tbb::parallel_for(std::size_t{0}, voxels.size(), [&](std::size_t i) {
        board.read(voxels[i], [&](const Voxel& v) { self[i] = workload_input(v); });
    });
    if (nx * ny * nz <= kMaxDenseCells) {
        auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
            return static_cast<std::size_t>((k * static_cast<std::int64_t>(ny) + j) * static_cast<std::int64_t>(nx) + i);
        };
        std::vector<CellMaxima> grid(nx * ny * nz), pass(grid.size());
        const std::vector<VoxelKey> all = board.keys();
        tbb::parallel_for(std::size_t{0}, all.size(), [&](std::size_t q) {
            const VoxelKey& k = all[q];
            if (k.i < lo.i || k.j < lo.j || k.k < lo.k || k.i > hi.i || k.j > hi.j || k.k > hi.k) return;
            board.read(k, [&](const Voxel& v) {
                const WorkloadInput in = workload_input(v);
                grid[at(k.i - lo.i, k.j - lo.j, k.k - lo.k)] = {corner_workload(in.corners_inside), in.theta,
                                                                static_cast<double>(in.samples)};
            });
        });
        // One pass: out(c) = max of in over c ± n along one axis.
        auto sweep = [&](const std::vector<CellMaxima>& in, std::vector<CellMaxima>& out, int axis) {
            const std::int64_t dims[3] = {static_cast<std::int64_t>(nx), static_cast<std::int64_t>(ny),
                                          static_cast<std::int64_t>(nz)};
            tbb::parallel_for(std::int64_t{0}, dims[2], [&](std::int64_t k) {
                for (std::int64_t j = 0; j < dims[1]; ++j)
                    for (std::int64_t i = 0; i < dims[0]; ++i) {
                        const std::int64_t c[3] = {i, j, k};
                        CellMaxima m;
                        for (std::int64_t d = -n; d <= n; ++d) {
                            std::int64_t q[3] = {c[0], c[1], c[2]};
                            q[axis] += d;
                            if (q[axis] < 0 || q[axis] >= dims[axis]) continue;
                            m.take(in[at(q[0], q[1], q[2])]);
                        }
                        out[at(i, j, k)] = m;
                    }
            });
        };
        sweep(grid, pass, 0);
        sweep(pass, grid, 1);
        sweep(grid, pass, 2);
        tbb::parallel_for(std::size_t{0}, voxels.size(), [&](std::size_t i) {
            const VoxelKey& v = voxels[i];
            const CellMaxima& c = pass[at(v.i - lo.i, v.j - lo.j, v.k - lo.k)];
            NeighbourhoodMaxima m;
            m.psi_c = c.psi_c;
            m.theta = c.theta;
            m.samples = c.samples;
            terms[i] = compute_priority(self[i], m);
        });
    } else {
        tbb::parallel_for(std::size_t{0}, voxels.size(), [&](std::size_t i) {
            std::vector<WorkloadInput> hood;
            for (const VoxelKey& q : board.neighbourhood(voxels[i], n))
                board.read(q, [&](const Voxel& v) { hood.push_back(workload_input(v)); });
            terms[i] = compute_priority(self[i], neighbourhood_maxima(hood));
        });
    }
    tbb::parallel_for(std::size_t{0}, voxels.size(), [&](std::size_t i) {
        board.update_existing(voxels[i], [&](Voxel& v) {
            const double theta = v.priority.theta;
            v.priority = terms[i];
            v.priority.theta = theta;
        });
    });
}

std::vector<VoxelKey> within_neighbourhoods(const Blackboard& board, std::span<const VoxelKey> changed, int n) {
    const auto cube = static_cast<std::size_t>((2 * n + 1) * (2 * n + 1) * (2 * n + 1));
    if (changed.size() * cube >= board.size()) {  // the cubes would cover the board: all of it
        std::vector<VoxelKey> all = board.keys();
        std::sort(all.begin(), all.end());
        return all;
    }
    std::vector<VoxelKey> near;
    near.reserve(changed.size() * cube);
    for (const VoxelKey& c : changed)
        for (int dk = -n; dk <= n; ++dk)
            for (int dj = -n; dj <= n; ++dj)
                for (int di = -n; di <= n; ++di) near.push_back(c + VoxelKey{di, dj, dk});
    std::sort(near.begin(), near.end());
    near.erase(std::unique(near.begin(), near.end()), near.end());
    std::erase_if(near, [&](const VoxelKey& k) { return !board.contains(k); });
    return near;
}

}  // namespace smarticles::blackboard
