#include "blackboard/polygoniser.hpp"

#include "field/evaluator.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>

namespace smarticles::blackboard {

namespace {

using Evaluators = tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>>;

field::Evaluator& local_evaluator(Evaluators& evs, const field::Field& f, field::EvaluationCounter& counter) {
    auto& e = evs.local();
    if (!e) e = std::make_unique<field::Evaluator>(f, &counter);
    return *e;
}

// The six tetrahedra of the Kuhn split: corner 0, then one axis step after
// another to corner 7, for each order of the axes.
constexpr std::array<std::array<int, 4>, 6> kTets = {{
    {0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7},
}};

struct Corner {
    double value;
    glm::dvec3 gradient;
};

// A grid edge's crossing: the vertex's sample and the Hessian there (zero
// without the curvature).
struct Crossing {
    SamplePoint sample;
    glm::dmat3 hessian{0.0};
};

// Keys and their places in an array (0, 1, 2, … in the order they were
// added), in one open-addressed table: no allocation per key, as a node of a
// std::unordered_map takes. Read by any number of threads while nothing is
// added.
template <class K, class Hash>
class FlatIndex {
public:
    /// The key's place; none if it was not added.
    [[nodiscard]] std::optional<std::uint32_t> find(const K& k) const {
        if (slots_.empty()) return std::nullopt;
        for (std::size_t h = slot_of(k);; h = (h + 1) & mask_) {
            const std::uint32_t s = slots_[h];
            if (s == kEmpty) return std::nullopt;
            if (keys_[s] == k) return s;
        }
    }
    [[nodiscard]] bool contains(const K& k) const { return find(k).has_value(); }
    /// ... which must be there.
    [[nodiscard]] std::uint32_t at(const K& k) const {
        if (const std::optional<std::uint32_t> s = find(k)) return *s;
        throw std::logic_error("polygonisation: a corner or an edge was not sampled");
    }
    /// Adds a key not added before, at the next place.
    void add(const K& k) {
        if (2 * (keys_.size() + 1) > slots_.size()) grow();
        keys_.push_back(k);
        place(static_cast<std::uint32_t>(keys_.size() - 1));
    }
    [[nodiscard]] std::size_t size() const { return keys_.size(); }

private:
    static constexpr std::uint32_t kEmpty = ~std::uint32_t{0};
    [[nodiscard]] std::size_t slot_of(const K& k) const {
        std::uint64_t h = Hash{}(k);  // finished (murmur3's mixer): the low bits pick the slot
        h = (h ^ (h >> 33)) * 0xff51afd7ed558ccdull;
        h = (h ^ (h >> 33)) * 0xc4ceb9fe1a85ec53ull;
        return static_cast<std::size_t>(h ^ (h >> 33)) & mask_;
    }
    void place(std::uint32_t s) {
        std::size_t h = slot_of(keys_[s]);
        while (slots_[h] != kEmpty) h = (h + 1) & mask_;
        slots_[h] = s;
    }
    void grow() {
        slots_.assign(std::max<std::size_t>(64, 2 * slots_.size()), kEmpty);
        mask_ = slots_.size() - 1;
        for (std::uint32_t s = 0; s < keys_.size(); ++s) place(s);
    }
    std::vector<K> keys_;
    std::vector<std::uint32_t> slots_;
    std::size_t mask_ = 0;
};

struct GridPointHash {
    std::size_t operator()(GridPoint g) const { return static_cast<std::size_t>(g); }
};

// What a parallel loop over blocks of a list found, block by block, joined
// in the list's order: the same for any thread count.
template <class T, class Fn>
std::vector<T> collect_in_blocks(std::size_t n, Fn&& fn) {
    constexpr std::size_t kBlock = 256;
    std::vector<std::vector<T>> found((n + kBlock - 1) / kBlock);
    tbb::parallel_for(std::size_t{0}, found.size(), [&](std::size_t b) {
        for (std::size_t i = b * kBlock, end = std::min(n, i + kBlock); i < end; ++i) fn(i, found[b]);
    });
    std::vector<T> out;
    for (const std::vector<T>& f : found) out.insert(out.end(), f.begin(), f.end());
    return out;
}

// Sorted and unique, then without the keys `index` has: in parallel.
template <class T, class Index>
std::vector<T> new_keys(std::vector<T> v, const Index& index) {
    tbb::parallel_sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return collect_in_blocks<T>(v.size(), [&](std::size_t i, std::vector<T>& out) {
        if (!index.contains(v[i])) out.push_back(v[i]);
    });
}

class Run {
public:
    Run(const field::Field& f, Blackboard& b, const PolygoniserOptions& o) : field_(f), board_(b), opt_(o) {}

    PolygonisationStats go() {
        std::vector<VoxelKey> frontier = seeds();
        stats_.seeds = frontier.size();
        for (const VoxelKey& k : frontier) visited_.add(k);
        while (!frontier.empty() && !(opt_.stop && opt_.stop())) {
            ++stats_.rounds;
            frontier = round(frontier);
        }
        stats_.vertices = crossings_.size();
        evs_.clear();  // every evaluator's count is in counter_ once it is gone
        stats_.field_evaluations = counter_.total();
        if (opt_.counter) opt_.counter->add(stats_.field_evaluations);
        return stats_;
    }

private:
    glm::dvec3 point_of(GridPoint g) const {
        const auto i = static_cast<std::int32_t>(g >> 42) - kGridOffset;
        const auto j = static_cast<std::int32_t>((g >> 21) & 0x1fffff) - kGridOffset;
        const auto k = static_cast<std::int32_t>(g & 0x1fffff) - kGridOffset;
        return board_.origin() + board_.voxel_size() * glm::dvec3(i, j, k);
    }
    static GridPoint corner_point(const VoxelKey& v, int c) {
        return grid_point(v.i + (c & 1), v.j + ((c >> 1) & 1), v.k + ((c >> 2) & 1));
    }
    bool inside(double value) const { return value > field_.iso(); }

    // Voxels around the places where the field crosses iso along rays from
    // each primitive's skeleton.
    std::vector<VoxelKey> seeds() {
        static const glm::dvec3 kDirs[14] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},   {0, -1, 0},  {0, 0, 1},
                                             {0, 0, -1}, {1, 1, 1},  {1, 1, -1},  {1, -1, 1},  {1, -1, -1},
                                             {-1, 1, 1}, {-1, 1, -1}, {-1, -1, 1}, {-1, -1, -1}};
        const std::size_t n = field_.primitive_count();
        tbb::enumerable_thread_specific<std::vector<VoxelKey>> found;
        Evaluators evs;
        const double step = 0.5 * board_.voxel_size();
        tbb::parallel_for(std::size_t{0}, n, [&](std::size_t p) {
            field::Evaluator& ev = local_evaluator(evs, field_, counter_);
            auto& out = found.local();
            const glm::dvec3 a = field_.primitive_anchor(static_cast<std::uint32_t>(p));
            const double reach = field_.primitive_support(static_cast<std::uint32_t>(p)).diagonal();
            // A primitive whose support is less than a voxel across has all
            // its crossings within the block of voxels around any one of them.
            const bool small = reach < board_.voxel_size();
            bool crossed = false;
            const bool a_in = inside(ev.value(a));
            for (const glm::dvec3& d0 : kDirs) {
                if (small && crossed) break;
                const glm::dvec3 d = glm::normalize(d0);
                double t0 = 0.0;
                bool in0 = a_in;
                for (double t = step; t <= reach + step; t += step) {
                    const bool in = inside(ev.value(a + t * d));
                    if (in != in0) {
                        double lo = t0, hi = t;  // bisect the crossing to a tenth of a voxel
                        while (hi - lo > 0.1 * board_.voxel_size()) {
                            const double mid = 0.5 * (lo + hi);
                            (inside(ev.value(a + mid * d)) == in0 ? lo : hi) = mid;
                        }
                        const VoxelKey k = board_.key_of(a + 0.5 * (lo + hi) * d);
                        for (int dk = -1; dk <= 1; ++dk)
                            for (int dj = -1; dj <= 1; ++dj)
                                for (int di = -1; di <= 1; ++di) out.push_back(k + VoxelKey{di, dj, dk});
                        crossed = true;
                        break;
                    }
                    t0 = t;
                }
            }
        });
        std::vector<VoxelKey> all;
        for (auto& v : found) all.insert(all.end(), v.begin(), v.end());
        tbb::parallel_sort(all.begin(), all.end());
        all.erase(std::unique(all.begin(), all.end()), all.end());
        return all;
    }

    void sample_corners(const std::vector<VoxelKey>& voxels) {
        std::vector<GridPoint> corners(8 * voxels.size());
        tbb::parallel_for(std::size_t{0}, voxels.size(), [&](std::size_t v) {
            for (int c = 0; c < 8; ++c) corners[8 * v + static_cast<std::size_t>(c)] = corner_point(voxels[v], c);
        });
        const std::vector<GridPoint> need = new_keys(std::move(corners), corner_index_);
        const std::size_t first = corners_.size();
        corners_.resize(first + need.size());
        tbb::parallel_for(std::size_t{0}, need.size(), [&](std::size_t i) {
            const field::Sample s = local_evaluator(evs_, field_, counter_).sample(point_of(need[i]));
            corners_[first + i] = {s.value, s.gradient};
        });
        for (const GridPoint g : need) corner_index_.add(g);
    }
    const Corner& corner(GridPoint g) const { return corners_[corner_index_.at(g)]; }
    const Crossing& edge_crossing(const GridEdge& e) const { return crossings_[edge_index_.at(e)]; }

    // The crossing on an edge, always computed from its lower end point so
    // that it does not depend on which voxel asks.
    Crossing crossing(field::Evaluator& ev, const GridEdge& e) const {
        const Corner& ca = corner(e.a);
        const Corner& cb = corner(e.b);
        const glm::dvec3 pa = point_of(e.a), pb = point_of(e.b), edge = pb - pa;
        const double iso = field_.iso();
        double ga = ca.value - iso, gb = cb.value - iso;
        double t = ga / (ga - gb);
        SamplePoint s;
        // Every evaluation takes the gradient (and the Hessian, for the
        // curvature) with the value: the last one is the vertex's sample.
        glm::dmat3 hessian(0.0);
        auto take = [&](double at) {
            const field::Sample f = opt_.curvature ? ev.sample(pa + at * edge, hessian) : ev.sample(pa + at * edge);
            s.position = pa + at * edge;
            s.value = f.value;
            s.gradient = f.gradient;
            return f.value - iso;
        };
        if (!opt_.refine) {
            take(t);
        } else {
            // First guess: the root of the cubic through the corner values
            // with the corners' slopes along the edge (no evaluation), found
            // by Newton's method from the linear guess, kept in (0, 1).
            const double da = glm::dot(ca.gradient, edge), db = glm::dot(cb.gradient, edge);
            for (int it = 0; it < 8; ++it) {
                const double t2 = t * t, t3 = t2 * t;
                const double h = (2 * t3 - 3 * t2 + 1) * ga + (t3 - 2 * t2 + t) * da + (-2 * t3 + 3 * t2) * gb +
                                 (t3 - t2) * db;
                const double dh = (6 * t2 - 6 * t) * ga + (3 * t2 - 4 * t + 1) * da + (-6 * t2 + 6 * t) * gb +
                                  (3 * t2 - 2 * t) * db;
                if (!(std::abs(dh) > 0.0)) break;
                const double next = t - h / dh;
                if (!(next > 0.0 && next < 1.0)) break;
                t = next;
            }
            // Then Newton's method on the field, safeguarded: the bracket
            // [ta, tb] keeps the crossing; a step leaving it is replaced by
            // the bracket's regula falsi point (Illinois: halving a stale
            // end's value avoids one-sided convergence).
            double ta = 0.0, tb = 1.0;
            int side = 0;
            for (int it = 0;; ++it) {
                const double g = take(t);
                if (std::abs(g) < opt_.refine_tolerance || it + 1 >= opt_.refine_steps) break;
                if ((g > 0.0) == (ga > 0.0)) {
                    ta = t;
                    ga = g;
                    if (side == -1) gb *= 0.5;
                    side = -1;
                } else {
                    tb = t;
                    gb = g;
                    if (side == 1) ga *= 0.5;
                    side = 1;
                }
                const double slope = glm::dot(s.gradient, edge);
                const double newton = slope != 0.0 ? t - g / slope : -1.0;
                t = newton > ta && newton < tb ? newton : (ta * gb - tb * ga) / (gb - ga);
            }
        }
        if (opt_.curvature) {
            const field::Curvature k = field::curvature_from(s.value, s.gradient, hessian);
            s.mean_curvature = k.mean;
            s.gaussian_curvature = k.gaussian;
        }
        return {s, hessian};
    }

    // Calls fn for every tetrahedron edge whose end points straddle iso
    // (an edge shared by several tetrahedra is visited once per tetrahedron).
    template <class Fn>
    static void for_crossing_edges(const VoxelKey& v, const std::array<bool, 8>& in, Fn&& fn) {
        for (const auto& tet : kTets)
            for (int a = 0; a < 4; ++a)
                for (int b = a + 1; b < 4; ++b)
                    if (in[tet[a]] != in[tet[b]]) fn(grid_edge(corner_point(v, tet[a]), corner_point(v, tet[b])));
    }

    std::vector<VoxelKey> round(const std::vector<VoxelKey>& frontier) {
        sample_corners(frontier);
        // Surface voxels of this round (their corners straddle iso), and
        // their crossing edges, found in parallel.
        auto straddles = [&](const VoxelKey& v, std::array<bool, 8>& in) {
            int n_in = 0;
            for (int c = 0; c < 8; ++c) n_in += in[c] = inside(corner(corner_point(v, c)).value);
            return n_in > 0 && n_in < 8;
        };
        const std::vector<VoxelKey> surface =
            collect_in_blocks<VoxelKey>(frontier.size(), [&](std::size_t i, std::vector<VoxelKey>& out) {
                std::array<bool, 8> in{};
                if (straddles(frontier[i], in)) out.push_back(frontier[i]);
            });
        if (stats_.voxels + surface.size() > opt_.max_voxels)
            throw std::length_error("polygonisation: more than " + std::to_string(opt_.max_voxels) +
                                    " surface voxels (the voxel limit)");
        const std::vector<GridEdge> need = new_keys(
            collect_in_blocks<GridEdge>(surface.size(),
                                        [&](std::size_t i, std::vector<GridEdge>& out) {
                                            std::array<bool, 8> in{};
                                            straddles(surface[i], in);
                                            for_crossing_edges(surface[i], in, [&](const GridEdge& e) { out.push_back(e); });
                                        }),
            edge_index_);
        const std::size_t first = crossings_.size();
        crossings_.resize(first + need.size());
        tbb::parallel_for(std::size_t{0}, need.size(), [&](std::size_t i) {
            crossings_[first + i] = crossing(local_evaluator(evs_, field_, counter_), need[i]);
        });
        for (const GridEdge& e : need) edge_index_.add(e);

        // Build and insert the voxels concurrently; collect the neighbours
        // across faces whose corners straddle iso.
        tbb::enumerable_thread_specific<std::vector<VoxelKey>> next;
        tbb::enumerable_thread_specific<std::size_t> triangles(0);
        tbb::parallel_for(std::size_t{0}, surface.size(), [&](std::size_t i) {
            const VoxelKey v = surface[i];
            Voxel data;
            build(v, data);
            triangles.local() += data.triangles.size();
            board_.update(v, [&](Voxel& vox) {
                vox.corners = data.corners;
                vox.corners_sampled = true;
                vox.corners_inside = data.corners_inside;
                vox.vertices = std::move(data.vertices);
                vox.vertex_edges = std::move(data.vertex_edges);
                vox.vertex_hessians = std::move(data.vertex_hessians);
                vox.triangles = std::move(data.triangles);
                vox.corner_stats = data.corner_stats;
                vox.vertex_stats = data.vertex_stats;
                for (const auto& d : data.gradient_directions) vox.add_gradient_direction(d);
            });
            auto& out = next.local();
            std::array<bool, 8> in{};
            for (int c = 0; c < 8; ++c) in[c] = inside(data.corners[c].value);
            for (int axis = 0; axis < 3; ++axis)
                for (int side = 0; side < 2; ++side) {
                    // The face's four corners: those whose `axis` bit equals side.
                    int n_in = 0;
                    for (int c = 0; c < 8; ++c)
                        if (((c >> axis) & 1) == side) n_in += in[c];
                    if (n_in == 0 || n_in == 4) continue;
                    VoxelKey d{0, 0, 0};
                    (axis == 0 ? d.i : axis == 1 ? d.j : d.k) = side ? 1 : -1;
                    out.push_back(v + d);
                }
        });
        stats_.voxels += surface.size();
        for (auto t : triangles) stats_.triangles += t;
        std::vector<VoxelKey> all;
        for (auto& n : next) all.insert(all.end(), n.begin(), n.end());
        all = new_keys(std::move(all), visited_);
        for (const VoxelKey& k : all) visited_.add(k);
        return all;
    }

    void build(const VoxelKey& v, Voxel& out) const {
        std::array<bool, 8> in{};
        for (int c = 0; c < 8; ++c) {
            const GridPoint g = corner_point(v, c);
            const Corner& k = corner(g);
            SamplePoint& s = out.corners[c];
            s.position = point_of(g);
            s.value = k.value;
            s.gradient = k.gradient;
            in[c] = inside(k.value);
            out.corners_inside += in[c];
            out.corner_stats.add(k.value, glm::length(k.gradient));
            if (glm::length(k.gradient) > 0.0) out.gradient_directions.push_back(k.gradient);
        }
        auto vertex = [&](int ca, int cb) -> std::uint32_t {
            const GridEdge e = grid_edge(corner_point(v, ca), corner_point(v, cb));
            for (std::uint32_t i = 0; i < out.vertex_edges.size(); ++i)
                if (out.vertex_edges[i] == e) return i;
            const Crossing& x = edge_crossing(e);
            const SamplePoint& s = x.sample;
            out.vertices.push_back(s);
            if (opt_.curvature) out.vertex_hessians.push_back(x.hessian);
            out.vertex_edges.push_back(e);
            if (opt_.curvature) out.vertex_stats.add(s.value, glm::length(s.gradient), s.mean_curvature);
            else out.vertex_stats.add(s.value, glm::length(s.gradient));
            if (glm::length(s.gradient) > 0.0) out.gradient_directions.push_back(s.gradient);
            return static_cast<std::uint32_t>(out.vertices.size() - 1);
        };
        auto emit = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, const glm::dvec3& outward) {
            const glm::dvec3& pa = out.vertices[a].position;
            const glm::dvec3 n = glm::cross(out.vertices[b].position - pa, out.vertices[c].position - pa);
            if (glm::dot(n, outward) < 0.0) std::swap(b, c);
            out.triangles.push_back({{a, b, c}});
        };
        for (const auto& tet : kTets) {
            int ins[4], outs[4], ni = 0, no = 0;
            for (int q = 0; q < 4; ++q) (in[tet[q]] ? ins[ni++] : outs[no++]) = tet[q];
            if (ni == 0 || no == 0) continue;
            glm::dvec3 ci(0.0), co(0.0);
            for (int q = 0; q < ni; ++q) ci += out.corners[ins[q]].position;
            for (int q = 0; q < no; ++q) co += out.corners[outs[q]].position;
            const glm::dvec3 outward = co / double(no) - ci / double(ni);
            if (ni == 1) {
                emit(vertex(ins[0], outs[0]), vertex(ins[0], outs[1]), vertex(ins[0], outs[2]), outward);
            } else if (no == 1) {
                emit(vertex(ins[0], outs[0]), vertex(ins[1], outs[0]), vertex(ins[2], outs[0]), outward);
            } else {
                // Two in, two out: the quad A–C, A–D, B–D, B–C.
                const std::uint32_t q0 = vertex(ins[0], outs[0]), q1 = vertex(ins[0], outs[1]),
                                    q2 = vertex(ins[1], outs[1]), q3 = vertex(ins[1], outs[0]);
                emit(q0, q1, q2, outward);
                emit(q0, q2, q3, outward);
            }
        }
    }

    const field::Field& field_;
    Blackboard& board_;
    const PolygoniserOptions& opt_;
    PolygonisationStats stats_;
    field::EvaluationCounter counter_;  // this polygonisation's evaluations
    FlatIndex<VoxelKey, VoxelKeyHash> visited_;
    FlatIndex<GridPoint, GridPointHash> corner_index_;  // places in corners_
    std::vector<Corner> corners_;
    FlatIndex<GridEdge, GridEdgeHash> edge_index_;  // places in crossings_
    std::vector<Crossing> crossings_;
    Evaluators evs_;
};

}  // namespace

PolygonisationStats polygonise(const field::Field& field, Blackboard& board, const PolygoniserOptions& options) {
    return Run(field, board, options).go();
}

}  // namespace smarticles::blackboard
