#include "blackboard/priority.hpp"

#include "blackboard/blackboard.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <optional>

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

using Cell = PriorityScratch::Cell;

Cell max(const Cell& a, const Cell& b) {
    return {std::max(a.psi_c, b.psi_c), std::max(a.theta, b.theta), std::max(a.samples, b.samples)};
}
char max(char a, char b) { return static_cast<char>(a | b); }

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

// The maximum of `in` over t ± n along one line of `length` rows `stride`
// cells apart, each row `width` consecutive cells (a row at once keeps the
// passes along j and k on consecutive memory), into `out`. Van Herk's
// running maximum: the line, padded by n zero rows at each end, is cut into
// blocks of 2n + 1 rows; a forward pass takes each row's maximum from its
// block's start, a backward pass to its block's end, and a window of 2n + 1
// rows, which meets at most two blocks, is the maximum of one of each: a
// few operations a cell whatever n.
template <class T>
void running_max(const T* in, T* out, std::int64_t length, std::int64_t stride, std::int64_t width, int n,
                 std::vector<T>& forward, std::vector<T>& backward) {
    const std::int64_t block = 2 * n + 1, rows = length + 2 * n;
    forward.resize(static_cast<std::size_t>(rows * width));
    backward.resize(static_cast<std::size_t>(rows * width));
    auto row = [&](std::int64_t e) { return e >= n && e < n + length ? in + (e - n) * stride : nullptr; };
    for (std::int64_t e = 0; e < rows; ++e) {
        const T* x = row(e);
        T* f = forward.data() + e * width;
        const bool first = e % block == 0;
        for (std::int64_t w = 0; w < width; ++w) {
            const T v = x ? x[w] : T{};
            f[w] = first ? v : max(f[w - width], v);
        }
    }
    for (std::int64_t e = rows - 1; e >= 0; --e) {
        const T* x = row(e);
        T* b = backward.data() + e * width;
        const bool last = e % block == block - 1 || e == rows - 1;
        for (std::int64_t w = 0; w < width; ++w) {
            const T v = x ? x[w] : T{};
            b[w] = last ? v : max(b[w + width], v);
        }
    }
    for (std::int64_t t = 0; t < length; ++t) {
        const T* b = backward.data() + t * width;
        const T* f = forward.data() + (t + 2 * n) * width;
        T* o = out + t * stride;
        for (std::int64_t w = 0; w < width; ++w) o[w] = max(b[w], f[w]);
    }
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
    // out(c) = the maximum of in over c ± n along one axis, for every cell
    // (one pass of a separable maximum). Along i a line is one run of
    // cells; along j (one line a slab of constant k) and k (one line a
    // slab of constant j) a line's rows are runs of dims[0] cells.
    template <class T>
    void sweep(const std::vector<T>& in, std::vector<T>& out, int axis, int n) const {
        const std::int64_t d0 = dims[0], d1 = dims[1], d2 = dims[2];
        const std::int64_t slabs = axis == 2 ? d1 : d2;
        tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, slabs), [&](const tbb::blocked_range<std::int64_t>& r) {
            std::vector<T> forward, backward;
            for (std::int64_t s = r.begin(); s != r.end(); ++s) {
                if (axis == 0)
                    for (std::int64_t j = 0; j < d1; ++j) {
                        const std::int64_t base = (s * d1 + j) * d0;
                        running_max(in.data() + base, out.data() + base, d0, 1, 1, n, forward, backward);
                    }
                else if (axis == 1)
                    running_max(in.data() + s * d0 * d1, out.data() + s * d0 * d1, d1, d0, d0, n, forward, backward);
                else
                    running_max(in.data() + s * d0, out.data() + s * d0, d2, d0 * d1, d0, n, forward, backward);
            }
        });
    }
    // The separable maximum over the cube c ± n: along i, j, then k, from
    // `a` into `b` and back; the result is in `b`.
    template <class T>
    void cube_max(std::vector<T>& a, std::vector<T>& b, int n) const {
        b.resize(cells());
        sweep(a, b, 0, n);
        sweep(b, a, 1, n);
        sweep(a, b, 2, n);
    }
};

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

// The inputs of a voxel's neighbourhood maxima.
Cell maxima_inputs(const Voxel& v) {
    return {corner_workload(v.corners_inside), v.priority.theta, static_cast<double>(v.tallies.samples)};
}

// A voxel's terms from its cube's maxima (θ, an input of its own, is kept).
void set_terms(Voxel& v, const Cell& maxima) {
    NeighbourhoodMaxima m;
    m.psi_c = maxima.psi_c;
    m.theta = maxima.theta;
    m.samples = maxima.samples;
    const double theta = v.priority.theta;
    v.priority = compute_priority(workload_input(v), m);
    v.priority.theta = theta;
}

// The terms of every voxel whose cell `chosen` marks, from its cell's maxima.
void write_terms(Blackboard& board, const DenseGrid& g, const std::vector<char>& chosen, const std::vector<Cell>& maxima) {
    tbb::parallel_for(std::uint32_t{0}, board.shard_count(), [&](std::uint32_t shard) {
        board.update_shard(shard, [&](Voxel& v) {
            if (!g.contains(v.key)) return;
            const std::size_t c = g.at(v.key);
            if (chosen[c]) set_terms(v, maxima[c]);
        });
    });
}

// The same for the voxels of the marked cells only, found cell by cell
// (where few are marked, fewer than scanning every voxel of the board).
void write_marked_terms(Blackboard& board, const DenseGrid& g, const std::vector<char>& marks,
                        const std::vector<Cell>& maxima) {
    std::vector<std::uint32_t> cells;
    for (std::size_t c = 0; c < marks.size(); ++c)
        if (marks[c]) cells.push_back(static_cast<std::uint32_t>(c));
    const std::int64_t d0 = g.dims[0], d1 = g.dims[1];
    tbb::parallel_for(std::size_t{0}, cells.size(), [&](std::size_t q) {
        const auto c = static_cast<std::int64_t>(cells[q]);
        const VoxelKey k{g.lo.i + static_cast<std::int32_t>(c % d0), g.lo.j + static_cast<std::int32_t>((c / d0) % d1),
                         g.lo.k + static_cast<std::int32_t>(c / (d0 * d1))};
        board.update_existing(k, [&](Voxel& v) { set_terms(v, maxima[cells[q]]); });
    });
}

// Reads every input first, then writes: each voxel's terms depend on its
// neighbours' inputs as they were, whatever the order. The maxima over the
// cube of radius n are separable: a running maximum along i, then j, then
// k over a dense grid that covers the voxels updated and their
// neighbourhoods gives every cube's maxima. The voxels updated are those
// whose cell `chosen` marks.
void update_dense(Blackboard& board, const DenseGrid& g, const std::vector<char>& chosen, int n,
                  PriorityScratch& s) {
    s.cells.assign(g.cells(), Cell{});
    tbb::parallel_for(std::uint32_t{0}, board.shard_count(), [&](std::uint32_t shard) {
        board.read_shard(shard, [&](const Voxel& v) {
            if (g.contains(v.key)) s.cells[g.at(v.key)] = maxima_inputs(v);
        });
    });
    g.cube_max(s.cells, s.pass, n);
    write_terms(board, g, chosen, s.pass);
}

}  // namespace

void update_priorities(Blackboard& board, std::span<const VoxelKey> voxels, int n) {
    if (voxels.empty()) return;
    DenseGrid g;
    if (!cover(voxels, n, board.size(), g)) return update_sparse(board, voxels, n);
    PriorityScratch s;
    s.marks.assign(g.cells(), 0);
    for (const VoxelKey& k : voxels) s.marks[g.at(k)] = 1;
    update_dense(board, g, s.marks, n, s);
}

namespace {

DenseGrid grid_of(const PriorityScratch::Held& h) {
    DenseGrid g;
    g.lo = h.lo;
    for (int a = 0; a < 3; ++a) g.dims[a] = h.dims[a];
    return g;
}

// The held maxima again from every voxel of the board, over a grid that
// holds the board and the changed keys' cubes; false where that grid would
// be too large.
bool build_held(const Blackboard& board, std::span<const VoxelKey> changed, int n, PriorityScratch& s) {
    PriorityScratch::Held& h = s.held;
    h.n = -1;
    std::vector<VoxelKey> keys = board.keys();
    keys.insert(keys.end(), changed.begin(), changed.end());
    DenseGrid g;
    if (!cover(keys, n, board.size(), g)) return false;
    ++h.builds;
    h.lo = g.lo;
    for (int a = 0; a < 3; ++a) h.dims[a] = g.dims[a];
    h.inputs.assign(g.cells(), Cell{});
    tbb::parallel_for(std::uint32_t{0}, board.shard_count(), [&](std::uint32_t shard) {
        board.read_shard(shard, [&](const Voxel& v) {
            h.inputs[g.at(v.key)] = maxima_inputs(v);
        });
    });
    h.maxima = h.inputs;
    g.cube_max(h.maxima, s.pass, n);
    h.maxima.swap(s.pass);
    h.n = n;
    return true;
}

// With the maxima held: the changed voxels' inputs raise the maxima of the
// cells within n of them, which are the cells whose voxels take new terms.
// False (nothing done) where the held grid cannot serve this update.
bool update_held(Blackboard& board, std::span<const VoxelKey> changed, int n, PriorityScratch& s) {
    PriorityScratch::Held& h = s.held;
    bool fits = h.n == n;
    DenseGrid g = grid_of(h);
    for (const VoxelKey& k : changed) {
        if (!fits) break;
        fits = g.contains(k + VoxelKey{-n, -n, -n}) && g.contains(k + VoxelKey{n, n, n});
    }
    std::vector<std::optional<Cell>> now(changed.size());  // each changed voxel's inputs
    if (fits)
        for (std::size_t q = 0; q < changed.size() && fits; ++q)
            board.read(changed[q], [&](const Voxel& v) {
                const Cell x = maxima_inputs(v);
                const Cell& before = h.inputs[g.at(changed[q])];
                if (x.psi_c < before.psi_c || x.theta < before.theta || x.samples < before.samples) fits = false;
                now[q] = x;
            });
    if (!fits) {
        if (!build_held(board, changed, n, s)) return false;
        g = grid_of(h);
        now.assign(changed.size(), std::nullopt);  // the maxima are the board's now
    }
    for (std::size_t q = 0; q < changed.size(); ++q)
        if (now[q]) h.inputs[g.at(changed[q])] = *now[q];
    // Each k-slab of the grid raises its own cells, from every changed cube
    // that meets it: no cell is written by two threads, and a maximum does
    // not depend on the order. A voxel's terms depend on its own inputs and
    // its cube's maxima only: the voxels that take new ones are the changed
    // ones and those whose maxima rose (all of the cubes' where the held
    // maxima were built again).
    s.marks.assign(g.cells(), 0);
    for (const VoxelKey& k : changed) s.marks[g.at(k)] = 1;
    const std::int64_t d0 = g.dims[0], d1 = g.dims[1];
    tbb::parallel_for(std::int64_t{0}, g.dims[2], [&](std::int64_t kz) {
        const std::int64_t z = g.lo.k + kz;
        for (std::size_t q = 0; q < changed.size(); ++q) {
            const VoxelKey& k = changed[q];
            if (z < k.k - n || z > k.k + n) continue;
            const std::optional<Cell>& x = now[q];
            for (std::int64_t y = k.j - n; y <= k.j + n; ++y) {
                const std::size_t row = static_cast<std::size_t>((kz * d1 + (y - g.lo.j)) * d0);
                for (std::int64_t xi = k.i - n; xi <= k.i + n; ++xi) {
                    const std::size_t c = row + static_cast<std::size_t>(xi - g.lo.i);
                    if (!x) {
                        s.marks[c] = 1;
                        continue;
                    }
                    const Cell raised = max(h.maxima[c], *x);
                    if (raised != h.maxima[c]) {
                        h.maxima[c] = raised;
                        s.marks[c] = 1;
                    }
                }
            }
        }
    });

    write_marked_terms(board, g, s.marks, h.maxima);
    return true;
}

}  // namespace

void update_priorities_around(Blackboard& board, std::span<const VoxelKey> changed, int n, PriorityScratch* scratch) {
    if (changed.empty()) return;
    if (scratch && update_held(board, changed, n, *scratch)) return;
    // The voxels updated are within n of a changed one, their
    // neighbourhoods within 2n.
    DenseGrid g;
    if (!cover(changed, 2 * n, board.size(), g)) {
        const std::vector<VoxelKey> near = within_neighbourhoods(board, changed, n);
        return update_sparse(board, near, n);
    }
    PriorityScratch own;
    PriorityScratch& s = scratch ? *scratch : own;
    // The cells within n of a changed one: the same separable pass, on marks.
    s.marks.assign(g.cells(), 0);
    for (const VoxelKey& k : changed) s.marks[g.at(k)] = 1;
    g.cube_max(s.marks, s.marks_pass, n);
    update_dense(board, g, s.marks_pass, n, s);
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
