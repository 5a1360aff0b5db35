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

/// Above this many cells, or this many per voxel of the board, a dense
/// grid is not worth it (its arrays are 49 bytes a cell).
constexpr std::size_t kMaxDenseCells = std::size_t{1} << 22;
constexpr std::size_t kCellsPerVoxel = 64;

// The sparse way, for boards too spread out for a dense grid: each voxel's
// neighbourhood looked up voxel by voxel.
void update_sparse(Blackboard& board, std::span<const VoxelKey> voxels, int n) {
    std::vector<PriorityTerms> terms(voxels.size());
    tbb::parallel_for(std::size_t{0}, voxels.size(), [&](std::size_t i) {
        WorkloadInput self;
        board.read(voxels[i], [&](const Voxel& v) { self = workload_input(v); });
        std::vector<WorkloadInput> hood;
        for (const VoxelKey& q : board.neighbourhood(voxels[i], n))
            board.read(q, [&](const Voxel& v) { hood.push_back(workload_input(v)); });
        terms[i] = compute_priority(self, neighbourhood_maxima(hood));
    });
    tbb::parallel_for(std::size_t{0}, voxels.size(), [&](std::size_t i) {
        board.update_existing(voxels[i], [&](Voxel& v) {
            const double theta = v.priority.theta;
            v.priority = terms[i];
            v.priority.theta = theta;
        });
    });
}

// A dense grid over a box of voxel keys, cell by cell along i, then j, then k.
struct DenseGrid {
    VoxelKey lo;
    std::int64_t dims[3] = {0, 0, 0};
    [[nodiscard]] bool contains(const VoxelKey& k) const {
        return k.i >= lo.i && k.j >= lo.j && k.k >= lo.k && k.i - lo.i < dims[0] && k.j - lo.j < dims[1] &&
               k.k - lo.k < dims[2];
    }
    [[nodiscard]] std::size_t cells() const { return static_cast<std::size_t>(dims[0] * dims[1] * dims[2]); }
    [[nodiscard]] std::size_t at(const VoxelKey& k) const {
        return static_cast<std::size_t>(((k.k - lo.k) * dims[1] + (k.j - lo.j)) * dims[0] + (k.i - lo.i));
    }
    // out(c) = the combination of in over c ± n along one axis, for every
    // cell (one pass of a separable maximum).
    template <class T, class Take>
    void sweep(const std::vector<T>& in, std::vector<T>& out, int axis, int n, Take take) const {
        const std::int64_t stride = axis == 0 ? 1 : axis == 1 ? dims[0] : dims[0] * dims[1];
        tbb::parallel_for(std::int64_t{0}, dims[2], [&](std::int64_t k) {
            for (std::int64_t j = 0; j < dims[1]; ++j)
                for (std::int64_t i = 0; i < dims[0]; ++i) {
                    const std::int64_t c[3] = {i, j, k};
                    const std::int64_t here = (k * dims[1] + j) * dims[0] + i;
                    const std::int64_t from = std::max<std::int64_t>(-n, -c[axis]);
                    const std::int64_t to = std::min<std::int64_t>(n, dims[axis] - 1 - c[axis]);
                    T m{};
                    for (std::int64_t d = from; d <= to; ++d) take(m, in[static_cast<std::size_t>(here + d * stride)]);
                    out[static_cast<std::size_t>(here)] = m;
                }
        });
    }
};

// Every voxel's key and inputs, one pass over each shard.
std::vector<std::vector<std::pair<VoxelKey, WorkloadInput>>> snapshot(const Blackboard& board) {
    std::vector<std::vector<std::pair<VoxelKey, WorkloadInput>>> out(board.shard_count());
    tbb::parallel_for(std::uint32_t{0}, board.shard_count(), [&](std::uint32_t s) {
        board.read_shard(s, [&](const Voxel& v) { out[s].push_back({v.key, workload_input(v)}); });
    });
    return out;
}

// The grid covering `keys` padded by `pad`; false when it would be too
// large for a dense grid (more cells than kMaxDenseCells, or than
// kCellsPerVoxel per voxel of the board).
bool cover(std::span<const VoxelKey> keys, int pad, std::size_t voxels, DenseGrid& g) {
    VoxelKey lo = keys[0], hi = keys[0];
    for (const VoxelKey& k : keys) {
        lo = {std::min(lo.i, k.i), std::min(lo.j, k.j), std::min(lo.k, k.k)};
        hi = {std::max(hi.i, k.i), std::max(hi.j, k.j), std::max(hi.k, k.k)};
    }
    g.lo = lo + VoxelKey{-pad, -pad, -pad};
    const VoxelKey top = hi + VoxelKey{pad, pad, pad};
    g.dims[0] = std::int64_t{top.i} - g.lo.i + 1;
    g.dims[1] = std::int64_t{top.j} - g.lo.j + 1;
    g.dims[2] = std::int64_t{top.k} - g.lo.k + 1;
    const double cells = static_cast<double>(g.dims[0]) * static_cast<double>(g.dims[1]) * static_cast<double>(g.dims[2]);
    return cells <= static_cast<double>(kMaxDenseCells) &&
           cells <= static_cast<double>(kCellsPerVoxel) * static_cast<double>(voxels + 1);
}

// Reads every input first, then writes: each voxel's terms depend on its
// neighbours' inputs as they were, whatever the order. The maxima over the
// cube of radius n are separable: a running maximum along i, then j, then
// k over a dense grid that covers the voxels updated and their
// neighbourhoods gives every cube's maxima in O(cells · n). The voxels
// updated are those whose cell `chosen` marks.
void update_dense(Blackboard& board, const std::vector<std::vector<std::pair<VoxelKey, WorkloadInput>>>& voxels,
                  const DenseGrid& g, const std::vector<char>& chosen, int n) {
    std::vector<CellMaxima> grid(g.cells()), pass(g.cells());
    tbb::parallel_for(std::size_t{0}, voxels.size(), [&](std::size_t s) {
        for (const auto& [k, in] : voxels[s])
            if (g.contains(k)) grid[g.at(k)] = {corner_workload(in.corners_inside), in.theta, static_cast<double>(in.samples)};
    });
    auto take = [](CellMaxima& m, const CellMaxima& o) { m.take(o); };
    g.sweep(grid, pass, 0, n, take);
    g.sweep(pass, grid, 1, n, take);
    g.sweep(grid, pass, 2, n, take);
    tbb::parallel_for(std::uint32_t{0}, board.shard_count(), [&](std::uint32_t s) {
        board.update_shard(s, [&](Voxel& v) {
            if (!g.contains(v.key)) return;
            const std::size_t c = g.at(v.key);
            if (!chosen[c]) return;
            NeighbourhoodMaxima m;
            m.psi_c = pass[c].psi_c;
            m.theta = pass[c].theta;
            m.samples = pass[c].samples;
            const double theta = v.priority.theta;
            v.priority = compute_priority(workload_input(v), m);
            v.priority.theta = theta;
        });
    });
}

}  // namespace

void update_priorities(Blackboard& board, std::span<const VoxelKey> voxels, int n) {
    if (voxels.empty()) return;
    DenseGrid g;
    if (!cover(voxels, n, board.size(), g)) return update_sparse(board, voxels, n);
    const auto all = snapshot(board);
    std::vector<char> chosen(g.cells(), 0);
    for (const VoxelKey& k : voxels) chosen[g.at(k)] = 1;
    update_dense(board, all, g, chosen, n);
}

void update_priorities_around(Blackboard& board, std::span<const VoxelKey> changed, int n) {
    if (changed.empty()) return;
    // The voxels updated are within n of a changed one, their
    // neighbourhoods within 2n.
    DenseGrid g;
    if (!cover(changed, 2 * n, board.size(), g)) {
        const std::vector<VoxelKey> near = within_neighbourhoods(board, changed, n);
        return update_sparse(board, near, n);
    }
    const auto all = snapshot(board);
    // The cells within n of a changed one: the same separable pass, on marks.
    std::vector<char> marks(g.cells(), 0), pass(g.cells());
    for (const VoxelKey& k : changed) marks[g.at(k)] = 1;
    auto take = [](char& m, char o) { m = static_cast<char>(m | o); };
    g.sweep(marks, pass, 0, n, take);
    g.sweep(pass, marks, 1, n, take);
    g.sweep(marks, pass, 2, n, take);
    update_dense(board, all, g, pass, n);
}

std::vector<VoxelKey> within_neighbourhoods(const Blackboard& board, std::span<const VoxelKey> changed, int n) {
    const auto cube = static_cast<std::size_t>((2 * n + 1) * (2 * n + 1) * (2 * n + 1));
    if (changed.size() * cube >= board.size()) return board.keys();  // the cubes would cover the board: all of it (sorted)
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
