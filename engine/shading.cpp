#include "engine/shading.hpp"

#include "blackboard/voxel_key.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

namespace smarticles::engine {

namespace {

using blackboard::VoxelKey;
using blackboard::VoxelKeyHash;

constexpr std::size_t kBlock = 8;            // voxels per task
constexpr std::size_t kChunkSegments = 32;  // skeleton segments grouped under one box
constexpr int kSplitDepth = 2;               // halvings of a partly hidden triangle
constexpr int kProjectionSteps = 8;
constexpr double kSurfaceTolerance = 1e-10;  // |f − iso| at which a corner is on the surface

std::string vec_text(const glm::dvec3& v) {
    std::ostringstream s;
    s.precision(6);
    s << '(' << v.x << ", " << v.y << ", " << v.z << ')';
    return s.str();
}

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void check_colour(const glm::dvec3& c, const std::string& where) {
    for (int a = 0; a < 3; ++a)
        if (!(c[a] >= 0.0 && c[a] <= 1.0))
            throw std::invalid_argument(where + ": expected RGB components in [0, 1], got " + vec_text(c));
}

/// The voxel grid the triangles are binned into.
struct Grid {
    glm::dvec3 origin{0.0};
    glm::dvec3 size{1.0};
    VoxelKey lo{}, hi{};  ///< the range of voxels holding triangles

    [[nodiscard]] VoxelKey key_of(const glm::dvec3& p) const {
        const glm::dvec3 q = glm::floor((p - origin) / size);
        return {static_cast<std::int32_t>(q.x), static_cast<std::int32_t>(q.y), static_cast<std::int32_t>(q.z)};
    }
    [[nodiscard]] field::Box box(const VoxelKey& k) const {
        const glm::dvec3 lo_corner = origin + glm::dvec3(k.i, k.j, k.k) * size;
        return {lo_corner, lo_corner + size};
    }
    /// The voxels of the grid's range whose boxes overlap b, as an index range.
    [[nodiscard]] bool range(const field::Box& b, VoxelKey& from, VoxelKey& to) const {
        if (b.empty()) return false;
        const glm::dvec3 glo = glm::dvec3(lo.i, lo.j, lo.k), ghi = glm::dvec3(hi.i, hi.j, hi.k);
        // Clamped as doubles first, so a huge box never overflows the keys.
        const glm::dvec3 a = glm::clamp(glm::floor((b.lo - origin) / size), glo - 1.0, ghi + 1.0);
        const glm::dvec3 c = glm::clamp(glm::floor((b.hi - origin) / size), glo - 1.0, ghi + 1.0);
        from = {std::max(lo.i, static_cast<std::int32_t>(a.x)), std::max(lo.j, static_cast<std::int32_t>(a.y)),
                std::max(lo.k, static_cast<std::int32_t>(a.z))};
        to = {std::min(hi.i, static_cast<std::int32_t>(c.x)), std::min(hi.j, static_cast<std::int32_t>(c.y)),
              std::min(hi.k, static_cast<std::int32_t>(c.z))};
        return from.i <= to.i && from.j <= to.j && from.k <= to.k;
    }
};

/// Distance between two boxes (0 where they overlap).
double box_distance(const field::Box& a, const field::Box& b) {
    const glm::dvec3 gap = glm::max(glm::max(a.lo - b.hi, b.lo - a.hi), glm::dvec3(0.0));
    return glm::length(gap);
}

/// Squared distance from a point to a box (0 inside).
double box_distance2(const glm::dvec3& p, const field::Box& b) {
    const glm::dvec3 gap = glm::max(glm::max(b.lo - p, p - b.hi), glm::dvec3(0.0));
    return glm::dot(gap, gap);
}

double distance2_to_segment(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const double t = len2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    const glm::dvec3 d = p - (a + t * ab);
    return glm::dot(d, d);
}

/// Consecutive points of one skeleton (segments first..last, or the point
/// first when first == last), under their bounding box.
struct Chunk {
    std::uint32_t request = 0;
    std::uint32_t first = 0, last = 0;
    field::Box box;
};

struct LinePlan {
    glm::dvec3 colour{0.0};
    double dist_max2 = 0.0;
};

struct PrimitivePlan {
    glm::dvec3 colour{0.0};
    bool blend = true;
    std::vector<char> chosen;  ///< per primitive
};

/// A voxel of the grid: its triangles and what may colour them.
struct Cell {
    VoxelKey key;
    std::vector<std::uint32_t> triangles;
    std::vector<std::uint32_t> chunks;      ///< skeleton chunks within reach, by request
    std::vector<std::uint32_t> primitives;  ///< primitive requests whose supports reach it
};

/// A corner as drawn: on the surface, its colour and weight, its visibility.
struct Corner {
    glm::dvec3 p{0.0};
    glm::dvec3 colour{0.0};
    double weight = 0.0;
    bool visible = false;
    bool tested = false;  ///< visible has been computed
};

struct Keyed {
    double depth;
    std::uint32_t triangle;
    std::uint32_t part;  ///< the halvings that made it: 1 the whole triangle, 4q + k the k-th quarter of q
    blackboard::ShadedTriangle shaded;
};

/// One shade() call. Built on the calling thread: the requests checked and
/// planned, the triangles binned, the voxels each request reaches marked.
/// Then immutable: shade_block() runs on any thread with that thread's
/// evaluator, each block's corners computed anew (a pure function of their
/// positions), so that no block depends on another.
class Shader {
public:
    Shader(const field::Field& field, const field::Camera& camera, const blackboard::Mesh& mesh,
           glm::dvec3 voxel_size, const ShadingRequest& request, field::Evaluator& ev)
        : field_(field), camera_(camera), mesh_(mesh), request_(request) {
        if (!finite(voxel_size) || voxel_size.x <= 0.0 || voxel_size.y <= 0.0 || voxel_size.z <= 0.0)
            throw std::invalid_argument("voxel size: expected positive edges, got " + vec_text(voxel_size));
        check_colour(request.background, "background");
        grid_.size = voxel_size;
        min_edge_ = std::min({voxel_size.x, voxel_size.y, voxel_size.z});
        plan_lines();
        plan_primitives(ev);
        if (mesh.triangles.empty() || (lines_.empty() && primitives_.empty())) return;
        bin_triangles();
        mark_lines();
        mark_primitives();
        for (std::uint32_t c = 0; c < cells_.size(); ++c)
            if (!cells_[c].chunks.empty() || !cells_[c].primitives.empty()) work_.push_back(c);
    }

    [[nodiscard]] std::size_t blocks() const { return (work_.size() + kBlock - 1) / kBlock; }

    /// The shaded triangles of one block of voxels.
    std::vector<Keyed> shade_block(std::size_t block, field::Evaluator& ev, const Visibility& visibility) const {
        std::vector<Keyed> out;
        std::unordered_map<std::uint32_t, Corner> corners;  // this block's mesh vertices
        const std::size_t end = std::min(work_.size(), (block + 1) * kBlock);
        for (std::size_t w = block * kBlock; w < end; ++w) {
            const Cell& cell = cells_[work_[w]];
            for (const std::uint32_t t : cell.triangles) {
                std::array<Corner*, 3> c{};
                bool coloured = false;
                for (int k = 0; k < 3; ++k) {
                    const std::uint32_t v = mesh_.triangles[t][k];
                    auto [it, added] = corners.try_emplace(v);
                    if (added) it->second = corner(ev, cell, mesh_.positions[v]);
                    c[k] = &it->second;
                    coloured = coloured || it->second.weight > 0.0;
                }
                if (!coloured) continue;
                // Visibility only for the corners of coloured triangles, once each.
                for (Corner* x : c)
                    if (!x->tested) {
                        x->visible = visibility.visible(ev, x->p);
                        x->tested = true;
                    }
                emit(ev, visibility, cell, t, 1, 0, *c[0], *c[1], *c[2], out);
            }
        }
        return out;
    }

private:
    void plan_lines() {
        for (std::size_t i = 0; i < request_.lines.size(); ++i) {
            const LineShade& l = request_.lines[i];
            const std::string where = "lines[" + std::to_string(i) + "]";
            if (l.skeleton.empty())
                throw std::invalid_argument(where + ".skeleton: expected a point or a polyline, got no points");
            for (std::size_t j = 0; j < l.skeleton.size(); ++j)
                if (!finite(l.skeleton[j]))
                    throw std::invalid_argument(where + ".skeleton[" + std::to_string(j) + "]: expected a finite point, got " +
                                                vec_text(l.skeleton[j]));
            if (l.neighbourhood < 1 || l.neighbourhood > kMaxShadeNeighbourhood)
                throw std::invalid_argument(where + ".neighbourhood: expected 1 to " +
                                            std::to_string(kMaxShadeNeighbourhood) + " voxels, got " +
                                            std::to_string(l.neighbourhood));
            check_colour(l.colour, where + ".colour");
            const double dist_max = l.neighbourhood * min_edge_;
            lines_.push_back({l.colour, dist_max * dist_max});
        }
    }

    void plan_primitives(field::Evaluator& ev) {
        const std::size_t n = field_.primitive_count();
        for (std::size_t i = 0; i < request_.primitives.size(); ++i) {
            const PrimitiveShade& s = request_.primitives[i];
            const std::string where = "primitives[" + std::to_string(i) + "]";
            check_colour(s.colour, where + ".colour");
            PrimitivePlan plan{s.colour, s.blend, std::vector<char>(n, 0)};
            if (s.point && !s.attr.empty())
                throw std::invalid_argument(where + ": expected a point or an attr, not both");
            if (s.point) {
                if (!finite(*s.point))
                    throw std::invalid_argument(where + ".point: expected a finite point, got " + vec_text(*s.point));
                const field::Attribute a = ev.attribute(*s.point);
                if (a.primitive < 0)
                    throw std::invalid_argument(where + ".point: no primitive contributes at " + vec_text(*s.point));
                plan.chosen[static_cast<std::size_t>(a.primitive)] = 1;
            } else if (!s.attr.empty()) {
                bool any = false;
                for (std::uint32_t p = 0; p < n; ++p)
                    if (field_.primitive_label(p) == s.attr) plan.chosen[p] = 1, any = true;
                if (!any) {
                    std::string known;
                    std::unordered_set<std::string> seen;
                    for (std::uint32_t p = 0; p < n; ++p) {
                        const std::string& l = field_.primitive_label(p);
                        if (!l.empty() && seen.insert(l).second) known += (known.empty() ? "\"" : ", \"") + l + "\"";
                    }
                    throw std::invalid_argument(where + ".attr: no primitive is labelled \"" + s.attr + "\" (" +
                                                (known.empty() ? std::string("the model has no labels")
                                                               : "the labels: " + known) +
                                                ")");
                }
            } else {
                throw std::invalid_argument(where + ": expected a point or an attr");
            }
            primitives_.push_back(std::move(plan));
        }
    }

    /// Triangles into the voxels of their centroids, voxels in key order.
    void bin_triangles() {
        field::Box bounds;
        for (const auto& p : mesh_.positions) bounds.extend(p);
        grid_.origin = bounds.lo;
        std::vector<std::pair<VoxelKey, std::uint32_t>> keyed(mesh_.triangles.size());
        reach_ = 0.0;
        for (std::uint32_t t = 0; t < mesh_.triangles.size(); ++t) {
            const auto& tri = mesh_.triangles[t];
            const glm::dvec3 c = (mesh_.positions[tri[0]] + mesh_.positions[tri[1]] + mesh_.positions[tri[2]]) / 3.0;
            for (int k = 0; k < 3; ++k) reach_ = std::max(reach_, glm::length(mesh_.positions[tri[k]] - c));
            keyed[t] = {grid_.key_of(c), t};
        }
        // A corner, or a projected midpoint of a split, lies within reach_
        // of its triangle's centroid.
        reach_ += max_step();
        std::sort(keyed.begin(), keyed.end());
        grid_.lo = grid_.hi = keyed.front().first;
        for (const auto& [k, t] : keyed) {
            if (cells_.empty() || cells_.back().key != k) {
                index_.emplace(k, static_cast<std::uint32_t>(cells_.size()));
                cells_.push_back({k, {}, {}, {}});
                grid_.lo = {std::min(grid_.lo.i, k.i), std::min(grid_.lo.j, k.j), std::min(grid_.lo.k, k.k)};
                grid_.hi = {std::max(grid_.hi.i, k.i), std::max(grid_.hi.j, k.j), std::max(grid_.hi.k, k.k)};
            }
            cells_.back().triangles.push_back(t);
        }
    }

    /// Calls fn(Cell&) for the voxels holding triangles within d of a box.
    template <class Fn>
    void for_cells_near(const field::Box& b, double d, Fn&& fn) {
        VoxelKey from, to;
        if (!grid_.range(b.inflated(d), from, to)) return;
        for (std::int32_t i = from.i; i <= to.i; ++i)
            for (std::int32_t j = from.j; j <= to.j; ++j)
                for (std::int32_t k = from.k; k <= to.k; ++k) {
                    const VoxelKey key{i, j, k};
                    auto it = index_.find(key);
                    if (it == index_.end()) continue;
                    if (box_distance(grid_.box(key), b) <= d) fn(cells_[it->second]);
                }
    }

    /// The skeletons in chunks, each chunk marked on the voxels within its
    /// dist_max (and a triangle's reach): the thesis's voxel neighbourhood.
    void mark_lines() {
        for (std::uint32_t r = 0; r < request_.lines.size(); ++r) {
            const std::vector<glm::dvec3>& s = request_.lines[r].skeleton;
            std::uint32_t first = 0;
            while (true) {
                Chunk c{r, first, first, {}};
                c.box.extend(s[first]);
                while (c.last + 1 < s.size() && c.last - c.first < kChunkSegments) {
                    field::Box grown = c.box;
                    grown.extend(s[c.last + 1]);
                    const glm::dvec3 e = grown.extent();
                    if (c.last > c.first && std::max({e.x, e.y, e.z}) > min_edge_) break;
                    c.box = grown;
                    ++c.last;
                }
                const auto id = static_cast<std::uint32_t>(chunks_.size());
                chunks_.push_back(c);
                for_cells_near(c.box, std::sqrt(lines_[r].dist_max2) + reach_, [&](Cell& cell) { cell.chunks.push_back(id); });
                if (c.last + 1 >= s.size()) break;
                first = c.last;  // the next chunk starts where this one ends
            }
        }
    }

    void mark_primitives() {
        for (std::uint32_t r = 0; r < primitives_.size(); ++r)
            for (std::uint32_t p = 0; p < primitives_[r].chosen.size(); ++p)
                if (primitives_[r].chosen[p])
                    for_cells_near(field_.primitive_support(p), reach_, [&](Cell& cell) {
                        if (cell.primitives.empty() || cell.primitives.back() != r) cell.primitives.push_back(r);
                    });
    }

    [[nodiscard]] double max_step() const { return 0.5 * min_edge_; }

    /// p moved onto the surface by Newton steps p ← p − (f − iso)∇f/|∇f|²
    /// (SPEC §2.4); p itself if they do not converge within half a voxel of
    /// it (so that a corner stays within its triangle's reach).
    glm::dvec3 onto_surface(field::Evaluator& ev, const glm::dvec3& p) const {
        glm::dvec3 q = p;
        for (int i = 0; i < kProjectionSteps; ++i) {
            const field::Sample s = ev.sample(q);
            const double r = s.value - field_.iso();
            if (std::abs(r) <= kSurfaceTolerance) return glm::length(q - p) <= max_step() ? q : p;
            const double g2 = glm::dot(s.gradient, s.gradient);
            if (g2 == 0.0) break;
            q -= r * s.gradient / g2;
            if (!(glm::length(q - p) <= max_step())) break;
        }
        return p;
    }

    /// The corner at p (a point of the mesh or a midpoint): on the surface,
    /// with the colour and weight of the cell's requests there.
    Corner corner(field::Evaluator& ev, const Cell& cell, const glm::dvec3& p) const {
        Corner c;
        c.p = onto_surface(ev, p);
        const glm::dvec3& bg = request_.background;
        glm::dvec3 sum_colour(0.0);
        double sum_w = 0.0, sum_w2 = 0.0;
        auto add = [&](double w, const glm::dvec3& colour) {
            if (!(w > 0.0)) return;
            sum_colour += w * (w * colour + (1.0 - w) * bg);
            sum_w += w;
            sum_w2 += w * w;
        };
        // Around skeletons: per request, the closest point over its chunks
        // here, the chunk with the nearest box first, then only chunks whose
        // boxes are nearer than the best so far (and than dist_max).
        for (std::size_t g = 0; g < cell.chunks.size();) {
            const std::uint32_t r = chunks_[cell.chunks[g]].request;
            std::size_t end = g;
            std::size_t nearest = g;
            double nearest_box = std::numeric_limits<double>::infinity();
            for (; end < cell.chunks.size() && chunks_[cell.chunks[end]].request == r; ++end) {
                const double d2 = box_distance2(c.p, chunks_[cell.chunks[end]].box);
                if (d2 < nearest_box) nearest_box = d2, nearest = end;
            }
            double best = lines_[r].dist_max2;
            const std::vector<glm::dvec3>& s = request_.lines[r].skeleton;
            auto visit = [&](const Chunk& ch) {
                if (ch.first == ch.last) best = std::min(best, glm::dot(c.p - s[ch.first], c.p - s[ch.first]));
                for (std::uint32_t k = ch.first; k < ch.last; ++k) best = std::min(best, distance2_to_segment(c.p, s[k], s[k + 1]));
            };
            if (nearest_box < best) {
                visit(chunks_[cell.chunks[nearest]]);
                for (std::size_t k = g; k < end; ++k)
                    if (k != nearest && box_distance2(c.p, chunks_[cell.chunks[k]].box) < best) visit(chunks_[cell.chunks[k]]);
            }
            const double alpha = std::min(best / lines_[r].dist_max2, 1.0);
            if (alpha < 1.0) add(1.0 - alpha, lines_[r].colour);
            g = end;
        }
        // By primitive (GetShadeValue).
        if (!cell.primitives.empty()) {
            const std::vector<field::Contribution> contributions = ev.contributions(c.p);
            double largest = 0.0;
            std::int64_t largest_primitive = -1;
            for (const field::Contribution& x : contributions)
                if (std::abs(x.value) > largest) {
                    largest = std::abs(x.value);
                    largest_primitive = x.primitive;
                }
            for (const std::uint32_t r : cell.primitives) {
                const PrimitivePlan& plan = primitives_[r];
                if (largest_primitive < 0) continue;
                double w = 0.0;
                if (plan.blend) {
                    double mine = 0.0;
                    for (const field::Contribution& x : contributions)
                        if (plan.chosen[x.primitive]) mine += std::abs(x.value);
                    w = std::min(mine / largest, 1.0);
                } else {
                    w = plan.chosen[static_cast<std::size_t>(largest_primitive)] ? 1.0 : 0.0;
                }
                add(w, plan.colour);
            }
        }
        if (sum_w > 0.0) {
            c.colour = sum_colour / sum_w;
            c.weight = sum_w2 / sum_w;
        } else {
            c.colour = bg;
        }
        return c;
    }

    /// Emits a triangle, or splits it where its corners' visibility differs.
    void emit(field::Evaluator& ev, const Visibility& visibility, const Cell& cell, std::uint32_t t, std::uint32_t part,
              int level, const Corner& a, const Corner& b, const Corner& c, std::vector<Keyed>& out) const {
        const int seen = int(a.visible) + int(b.visible) + int(c.visible);
        if (seen == 0 || (a.weight <= 0.0 && b.weight <= 0.0 && c.weight <= 0.0)) return;
        if (seen == 3 || level == kSplitDepth) {
            const glm::dvec3 centroid = (a.p + b.p + c.p) / 3.0;
            const double depth = glm::dot(centroid - camera_.eye, camera_.view_vector(centroid));
            out.push_back({depth, t, part, {{a.p, b.p, c.p}, {a.colour, b.colour, c.colour}, {a.weight, b.weight, c.weight}}});
            return;
        }
        auto middle = [&](const Corner& x, const Corner& y) {
            Corner m = corner(ev, cell, 0.5 * (x.p + y.p));
            m.visible = visibility.visible(ev, m.p);
            m.tested = true;
            return m;
        };
        const Corner ab = middle(a, b), bc = middle(b, c), ca = middle(c, a);
        emit(ev, visibility, cell, t, part * 4 + 0, level + 1, a, ab, ca, out);
        emit(ev, visibility, cell, t, part * 4 + 1, level + 1, ab, b, bc, out);
        emit(ev, visibility, cell, t, part * 4 + 2, level + 1, ca, bc, c, out);
        emit(ev, visibility, cell, t, part * 4 + 3, level + 1, ab, bc, ca, out);
    }

    const field::Field& field_;
    const field::Camera& camera_;
    const blackboard::Mesh& mesh_;
    const ShadingRequest& request_;
    Grid grid_;
    double min_edge_ = 1.0;
    double reach_ = 0.0;
    std::vector<LinePlan> lines_;
    std::vector<PrimitivePlan> primitives_;
    std::vector<Chunk> chunks_;
    std::vector<Cell> cells_;
    std::unordered_map<VoxelKey, std::uint32_t, VoxelKeyHash> index_;
    std::vector<std::uint32_t> work_;  ///< the voxels some request reaches, in key order
};

}  // namespace

std::vector<blackboard::ShadedTriangle> shade(const field::Field& field, const field::Camera& camera,
                                              const blackboard::Mesh& mesh, glm::dvec3 voxel_size,
                                              const ShadingRequest& request,
                                              const std::function<field::Evaluator&()>& evaluator,
                                              const Visibility& visibility) {
    const Shader shader(field, camera, mesh, voxel_size, request, evaluator());
    std::vector<std::vector<Keyed>> parts(shader.blocks());
    // One task per block of voxels, each with its thread's evaluator.
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, parts.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
            field::Evaluator& ev = evaluator();
            for (std::size_t b = r.begin(); b != r.end(); ++b) parts[b] = shader.shade_block(b, ev, visibility);
        },
        tbb::simple_partitioner());
    std::vector<Keyed> all;
    for (auto& p : parts) all.insert(all.end(), std::make_move_iterator(p.begin()), std::make_move_iterator(p.end()));
    // Painter's order: the farthest first; ties in mesh order.
    std::sort(all.begin(), all.end(), [](const Keyed& x, const Keyed& y) {
        return std::tie(y.depth, x.triangle, x.part) < std::tie(x.depth, y.triangle, y.part);
    });
    std::vector<blackboard::ShadedTriangle> out;
    out.reserve(all.size());
    for (Keyed& k : all) out.push_back(k.shaded);
    return out;
}

void check_request(const field::Field& field, const field::Camera& camera, const ShadingRequest& request,
                   field::Evaluator& evaluator) {
    const blackboard::Mesh none;
    (void)Shader(field, camera, none, glm::dvec3(1.0), request, evaluator);
}

std::vector<std::string> labels(const field::Model& model) {
    std::vector<std::string> out;
    const field::BlobTree& tree = model.tree;
    if (tree.nodes.empty()) return out;
    std::unordered_set<std::string> seen;
    // Preorder with each node's inherited label (its own, or its nearest
    // labelled ancestor's), without recursion.
    std::vector<std::pair<std::uint32_t, const std::string*>> stack{{tree.root, nullptr}};
    while (!stack.empty()) {
        const auto [i, inherited] = stack.back();
        stack.pop_back();
        const field::Node& n = tree.nodes[i];
        const std::string* label = n.attr.empty() ? inherited : &n.attr;
        if (field::is_primitive(n.kind) && label && seen.insert(*label).second) out.push_back(*label);
        for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) stack.push_back({*it, label});
    }
    return out;
}

glm::dvec3 palette_colour(std::size_t i) {
    // ColorBrewer Set3 (Cynthia Brewer, Pennsylvania State University): light and
    // qualitative; its purple (0xbc80bd) lightened to reach a contrast of 7 with black.
    static constexpr std::array<std::uint32_t, 12> kSet3 = {0x8dd3c7, 0xffffb3, 0xbebada, 0xfb8072, 0x80b1d3, 0xfdb462,
                                                           0xb3de69, 0xfccde5, 0xd9d9d9, 0xc490c5, 0xccebc5, 0xffed6f};
    if (i < kSet3.size()) {
        const std::uint32_t c = kSet3[i];
        return glm::dvec3((c >> 16) & 0xff, (c >> 8) & 0xff, c & 0xff) / 255.0;
    }
    // Beyond: hues a golden angle apart, pale (HSV with s = 0.35, v = 0.95).
    const double h = std::fmod(static_cast<double>(i - kSet3.size()) * 0.6180339887498949 + 0.05, 1.0) * 6.0;
    const double s = 0.35, v = 0.95;
    const int sector = static_cast<int>(h) % 6;
    const double f = h - std::floor(h);
    const double p = v * (1.0 - s), q = v * (1.0 - s * f), t = v * (1.0 - s * (1.0 - f));
    switch (sector) {
    case 0: return {v, t, p};
    case 1: return {q, v, p};
    case 2: return {p, v, t};
    case 3: return {p, q, v};
    case 4: return {t, p, v};
    default: return {v, p, q};
    }
}

}  // namespace smarticles::engine
