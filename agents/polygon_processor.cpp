#include "agents/polygon_processor.hpp"

#include "blackboard/update_by_voxel.hpp"

#include <tbb/blocked_range.h>
#include <tbb/concurrent_hash_map.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>
#include <optional>
#include <tuple>

namespace smarticles::agents {

using blackboard::Blackboard;
using blackboard::FeatureKind;
using blackboard::FeatureLine;
using blackboard::GridEdge;
using blackboard::SamplePoint;
using blackboard::Voxel;
using blackboard::VoxelKey;

/// The discontinuity search of each mesh edge of one scan, keyed by its end
/// points' positions (bit for bit: the same edge in two voxels has the same
/// vertices). A search holds its entry's lock: a second asker of the same
/// edge waits for it rather than repeat it, so every edge is searched once
/// and the evaluations counted are the same for any thread count.
class EdgeDiscontinuities {
public:
    std::optional<glm::dvec3> find(field::Evaluator& ev, const SamplePoint& p, const SamplePoint& q,
                                   const PolygonRoleContext& c) {
        const Key key{p.position, q.position};
        {
            Map::const_accessor known;  // a reader's lock: most edges asked were classified or searched before
            if (map_.find(known, key)) return known->second;
        }
        Map::accessor at;
        if (map_.insert(at, key)) at->second = search(ev, p, q, c);
        return at->second;
    }

    /// Sorts the edge from p to q by how its normal bends against what the
    /// curvature at both ends predicts (bend_mismatch): a discontinuity
    /// turns the normal by its dihedral angle more.
    /// - A wide edge (its normals more than the crease angle apart) that
    ///   bends as predicted, within half the confirmation angle, is
    ///   recorded as having no discontinuity, without a search (a smooth
    ///   bend; a discontinuity of less than the confirmation angle is not
    ///   confirmed anyway).
    /// - A narrow one that bends more than twice the confirmation angle
    ///   off the prediction is marked to be searched as if it were wide: a
    ///   shallow crease (two balls that overlap far, whose normals meet at
    ///   20°) seldom turns an edge's normals by the crease angle.
    void classify(const SamplePoint& p, const glm::dmat3& hp, const SamplePoint& q, const glm::dmat3& hq,
                  const PolygonRoleContext& c) {
        const double mismatch =
            bend_mismatch({p.position, p.value, p.gradient}, hp, {q.position, q.value, q.gradient}, hq);
        const Key key{p.position, q.position};
        if (gradient_angle(p.gradient, q.gradient) > c.crease_angle) {
            Map::accessor at;
            if (mismatch < 0.5 * c.confirm_angle && map_.insert(at, key)) at->second = std::nullopt;
        } else if (c.shallow_creases && mismatch > 2.0 * c.confirm_angle) {
            Shallow::accessor at;
            shallow_.insert(at, key);
        }
    }
    /// Whether classify() marked the edge from p to q as a narrow one to search.
    bool shallow(const SamplePoint& p, const SamplePoint& q) const {
        Shallow::const_accessor at;
        return shallow_.find(at, Key{p.position, q.position});
    }

    static std::optional<glm::dvec3> search(field::Evaluator& ev, const SamplePoint& p, const SamplePoint& q,
                                            const PolygonRoleContext& c) {
        const double precision = 1e-3 * glm::length(q.position - p.position);
        const auto d = find_discontinuity(ev, {p.position, p.value, p.gradient}, {q.position, q.value, q.gradient},
                                          c.confirm_angle, precision, c.surface_steps, c.crease_steps, true);
        if (!d) return std::nullopt;
        return d->point.position;
    }

private:
    struct Key {
        glm::dvec3 p, q;
    };
    struct KeyHash {
        static std::size_t hash(const Key& k) {
            std::size_t h = 0xcbf29ce484222325ull;
            for (const glm::dvec3* v : {&k.p, &k.q})
                for (int i = 0; i < 3; ++i) {
                    const double d = (*v)[i];
                    std::uint64_t bits;
                    std::memcpy(&bits, &d, sizeof bits);
                    h = (h ^ bits) * 0x100000001b3ull;
                }
            return h;
        }
        static bool equal(const Key& a, const Key& b) { return a.p == b.p && a.q == b.q; }
    };
    using Map = tbb::concurrent_hash_map<Key, std::optional<glm::dvec3>, KeyHash>;
    using Shallow = tbb::concurrent_hash_map<Key, bool, KeyHash>;
    Map map_;
    Shallow shallow_;
};

std::optional<glm::dvec3> PolygonRoleContext::discontinuity(field::Evaluator& ev, const SamplePoint& p,
                                                            const SamplePoint& q) const {
    if (discontinuities) return discontinuities->find(ev, p, q, *this);
    return EdgeDiscontinuities::search(ev, p, q, *this);
}

bool PolygonRoleContext::wide(const SamplePoint& p, const SamplePoint& q) const {
    return gradient_angle(p.gradient, q.gradient) > crease_angle || (discontinuities && discontinuities->shallow(p, q));
}

namespace {

// A mesh edge: the two grid edges its end vertices lie on, lower first. Two
// triangles sharing a mesh edge (in one voxel or across a face) share the
// crossing on it, which is what chains crossings into polylines.
struct MeshEdge {
    GridEdge a, b;
    friend auto operator<=>(const MeshEdge&, const MeshEdge&) = default;
    friend bool operator==(const MeshEdge&, const MeshEdge&) = default;
};

struct Crossing {
    MeshEdge edge;
    glm::dvec3 position;
};

struct Segment {
    MeshEdge a, b;
};

// What one role found in one pass over the voxels, and the thread's
// scratch for a voxel (kept between voxels, so that the scan allocates
// only as a voxel outgrows the ones before it).
struct Found {
    std::vector<Crossing> crossings;
    std::vector<Segment> segments;
    Voxel copy;
    std::vector<std::pair<MeshEdge, std::optional<glm::dvec3>>> seen;
};

// One role of the first team scanning the mesh: the registered role decides
// on each edge, this scan chains its crossings.
class Role {
public:
    Role(const BehaviourInfo& info, const PolygonRoleContext& context, const field::Field& f, Blackboard& b,
         const PolygonProcessingOptions& o)
        : kind_(info.kind), role_(info.make_role(context)), field_(f), board_(b), opt_(o) {}

    std::vector<glm::dvec3> points;  ///< distinct crossings of the last scan, in edge order
    [[nodiscard]] FeatureKind kind() const { return kind_; }

    /// The stop predicate ended the last scan early.
    bool stopped = false;

    std::vector<FeatureLine> scan(const std::vector<VoxelKey>& keys) {
        tbb::enumerable_thread_specific<Found> found;
        std::atomic<bool> stop{false};
        // Blocks of at most kStopBlock voxels, the stop predicate asked
        // before each: a budget or an interrupt ends the scan within the
        // blocks under way.
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, keys.size(), kStopBlock),
            [&](const tbb::blocked_range<std::size_t>& r) {
                if (stop.load(std::memory_order_relaxed)) return;
                if (opt_.stop && opt_.stop()) {
                    stop.store(true, std::memory_order_relaxed);
                    return;
                }
                Found& out = found.local();
                for (std::size_t i = r.begin(); i != r.end(); ++i) {
                    // Copy the triangles out: the shard lock is held only for
                    // the copy, not for the evaluations the crossings need.
                    Voxel& copy = out.copy;
                    copy.vertices.clear();
                    copy.vertex_edges.clear();
                    copy.triangles.clear();
                    board_.read(keys[i], [&](const Voxel& v) {
                        copy.vertices.assign(v.vertices.begin(), v.vertices.end());
                        copy.vertex_edges.assign(v.vertex_edges.begin(), v.vertex_edges.end());
                        copy.triangles.assign(v.triangles.begin(), v.triangles.end());
                    });
                    scan_voxel(copy, out);
                }
            },
            tbb::simple_partitioner());
        stopped = stop.load(std::memory_order_relaxed);
        Found all;
        for (Found& f : found) {
            all.crossings.insert(all.crossings.end(), f.crossings.begin(), f.crossings.end());
            all.segments.insert(all.segments.end(), f.segments.begin(), f.segments.end());
        }
        // Deterministic order whatever the threads did; one crossing per edge.
        std::sort(all.crossings.begin(), all.crossings.end(),
                  [](const Crossing& x, const Crossing& y) { return x.edge < y.edge; });
        all.crossings.erase(std::unique(all.crossings.begin(), all.crossings.end(),
                                        [](const Crossing& x, const Crossing& y) { return x.edge == y.edge; }),
                            all.crossings.end());
        points.clear();
        for (const Crossing& c : all.crossings) points.push_back(c.position);
        return chain(all);
    }

private:
    field::Evaluator& evaluator() {
        auto& e = evaluators_.local();
        if (!e) e = std::make_unique<field::Evaluator>(field_, opt_.counter);
        return *e;
    }

    void scan_voxel(const Voxel& v, Found& out) {
        field::Evaluator& ev = evaluator();
        // Each edge inside the voxel belongs to two of its triangles: computed
        // once (a voxel has a few dozen edges: a list searched in order).
        auto& seen = out.seen;
        seen.clear();
        for (const blackboard::Triangle& t : v.triangles) {
            MeshEdge hit[3];
            int n = 0;
            for (int e = 0; e < 3; ++e) {
                std::uint32_t i = t.v[e], j = t.v[(e + 1) % 3];
                if (v.vertex_edges[j] < v.vertex_edges[i]) std::swap(i, j);
                const MeshEdge me{v.vertex_edges[i], v.vertex_edges[j]};
                auto it = std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first == me; });
                if (it == seen.end()) {
                    seen.emplace_back(me, role_->cross(ev, v.vertices[i], v.vertices[j]));
                    it = seen.end() - 1;
                }
                if (const auto& x = it->second) {
                    out.crossings.push_back({me, *x});
                    hit[n++] = me;
                }
            }
            if (n == 2) out.segments.push_back({hit[0], hit[1]});
            if (n == 3) {
                // Three crossings: a junction inside the triangle; join them in a path.
                out.segments.push_back({hit[0], hit[1]});
                out.segments.push_back({hit[1], hit[2]});
            }
        }
    }

    std::vector<FeatureLine> chain(Found& all) const {
        // The crossings are sorted by edge, one per edge: an edge's index is
        // found by bisection.
        auto index = [&](const MeshEdge& e) {
            const auto it = std::lower_bound(all.crossings.begin(), all.crossings.end(), e,
                                             [](const Crossing& c, const MeshEdge& x) { return c.edge < x; });
            assert(it != all.crossings.end() && it->edge == e);
            return static_cast<std::size_t>(it - all.crossings.begin());
        };
        std::sort(all.segments.begin(), all.segments.end(), [](const Segment& x, const Segment& y) {
            return std::tie(x.a, x.b) < std::tie(y.a, y.b);
        });
        // The links between crossings, each pair once, in the order the
        // sorted segments first join them ...
        struct Link {
            std::uint32_t a, b;
        };
        std::vector<Link> links;
        links.reserve(all.segments.size());
        for (const Segment& s : all.segments) {
            const auto a = static_cast<std::uint32_t>(index(s.a)), b = static_cast<std::uint32_t>(index(s.b));
            if (a != b) links.push_back({a, b});
        }
        {
            std::vector<std::uint32_t> by_pair(links.size());
            for (std::uint32_t q = 0; q < by_pair.size(); ++q) by_pair[q] = q;
            auto pair_of = [&](std::uint32_t q) {
                return std::pair{std::min(links[q].a, links[q].b), std::max(links[q].a, links[q].b)};
            };
            std::sort(by_pair.begin(), by_pair.end(), [&](std::uint32_t x, std::uint32_t y) {
                return std::pair{pair_of(x), x} < std::pair{pair_of(y), y};
            });
            std::vector<char> first(links.size(), 0);
            for (std::size_t q = 0; q < by_pair.size(); ++q)
                first[by_pair[q]] = q == 0 || pair_of(by_pair[q]) != pair_of(by_pair[q - 1]);
            std::size_t kept = 0;
            for (std::size_t q = 0; q < links.size(); ++q)
                if (first[q]) links[kept++] = links[q];
            links.resize(kept);
        }
        // ... as each crossing's neighbours, side by side (from[i] to
        // from[i + 1]) in that order, each with whether a walk took it.
        const std::size_t n = all.crossings.size();
        std::vector<std::size_t> from(n + 1, 0);
        for (const Link& l : links) {
            ++from[l.a + 1];
            ++from[l.b + 1];
        }
        for (std::size_t i = 0; i < n; ++i) from[i + 1] += from[i];
        std::vector<std::uint32_t> next_of(from[n]);
        {
            std::vector<std::size_t> fill(from.begin(), from.end() - 1);
            for (const Link& l : links) {
                next_of[fill[l.a]++] = l.b;
                next_of[fill[l.b]++] = l.a;
            }
        }
        std::vector<char> used(next_of.size(), 0);
        auto degree = [&](std::size_t i) { return from[i + 1] - from[i]; };
        auto mark = [&](std::size_t a, std::size_t b) {
            for (std::size_t k = from[a]; k < from[a + 1]; ++k)
                if (next_of[k] == b) used[k] = 1;
            for (std::size_t k = from[b]; k < from[b + 1]; ++k)
                if (next_of[k] == a) used[k] = 1;
        };
        // Walk the graph: open chains from their ends first (and from
        // junctions), then the loops that remain.
        std::vector<FeatureLine> lines;
        auto walk = [&](std::size_t start, std::size_t first) {
            FeatureLine line;
            line.kind = kind_;
            line.stage = blackboard::Stage::rough;
            line.points.push_back(all.crossings[start].position);
            std::size_t prev = start, cur = first;
            mark(prev, cur);
            while (true) {
                line.points.push_back(all.crossings[cur].position);
                if (cur == start) {
                    line.closed = true;
                    line.points.pop_back();
                    break;
                }
                if (degree(cur) != 2) break;  // an end or a junction
                const std::size_t next = next_of[from[cur]] == prev ? next_of[from[cur] + 1] : next_of[from[cur]];
                bool free = false;
                for (std::size_t k = from[cur]; k < from[cur + 1]; ++k)
                    if (next_of[k] == next && !used[k]) free = true;
                if (!free) break;
                mark(cur, next);
                prev = cur;
                cur = next;
            }
            lines.push_back(std::move(line));
        };
        for (std::size_t i = 0; i < n; ++i)
            if (degree(i) != 2)
                for (std::size_t k = from[i]; k < from[i + 1]; ++k)
                    if (!used[k]) walk(i, next_of[k]);
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t k = from[i]; k < from[i + 1]; ++k)
                if (!used[k]) walk(i, next_of[k]);
        // Isolated crossings (no neighbour chained): single-point lines.
        for (std::size_t i = 0; i < n; ++i)
            if (degree(i) == 0) lines.push_back({kind_, blackboard::Stage::rough, false, {all.crossings[i].position}});
        return lines;
    }

    FeatureKind kind_;
    std::unique_ptr<PolygonRole> role_;
    const field::Field& field_;
    Blackboard& board_;
    const PolygonProcessingOptions& opt_;
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators_;
};

}  // namespace

RoughFeatures process_polygons(const field::Field& field, Blackboard& board, const field::Camera& camera,
                               const PolygonProcessingOptions& options) {
    const std::vector<VoxelKey> keys = board.keys();
    const BehaviourRegistry& registry = options.behaviours ? *options.behaviours : builtin_behaviours();
    PolygonRoleContext context{camera};
    context.crease_angle = options.crease_angle_deg * std::numbers::pi / 180.0;
    context.confirm_angle = options.confirm_angle_deg * std::numbers::pi / 180.0;
    context.flat_curvature = options.flat_curvature_scale / field.bounds().diagonal();
    context.surface_steps = options.surface_steps;
    context.crease_steps = options.crease_steps;
    context.shallow_creases = options.shallow_creases;
    EdgeDiscontinuities discontinuities;
    context.discontinuities = &discontinuities;
    // The smooth bends and the shallow creases first, from the Hessians the
    // polygoniser took at the vertices: the smooth bends' edges are not
    // searched by any role, the shallow creases' are as if they were wide.
    // An edge inside a voxel is a side of two of its triangles: each is
    // classified once (the voxel's edges, sorted and made unique).
    tbb::enumerable_thread_specific<std::vector<std::pair<std::uint32_t, std::uint32_t>>> edge_lists;
    tbb::parallel_for(std::size_t{0}, keys.size(), [&](std::size_t i) {
        std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges = edge_lists.local();
        board.read(keys[i], [&](const Voxel& v) {
            if (v.vertex_hessians.size() != v.vertices.size()) return;
            edges.clear();
            for (const blackboard::Triangle& t : v.triangles)
                for (int e = 0; e < 3; ++e) {
                    std::uint32_t a = t.v[e], b = t.v[(e + 1) % 3];
                    if (v.vertex_edges[b] < v.vertex_edges[a]) std::swap(a, b);  // as the scans order it
                    edges.emplace_back(a, b);
                }
            std::sort(edges.begin(), edges.end());
            edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
            for (const auto& [a, b] : edges)
                discontinuities.classify(v.vertices[a], v.vertex_hessians[a], v.vertices[b], v.vertex_hessians[b],
                                         context);
        });
    });
    // The first team: one smarticle per registered role, all scanning at once.
    std::vector<std::unique_ptr<Role>> roles;
    for (const BehaviourInfo* info : registry.polygon_roles())
        roles.push_back(std::make_unique<Role>(*info, context, field, board, options));
    std::vector<std::vector<FeatureLine>> found(roles.size());
    tbb::parallel_for(std::size_t{0}, roles.size(), [&](std::size_t r) { found[r] = roles[r]->scan(keys); },
                      tbb::simple_partitioner());
    RoughFeatures out;
    for (std::size_t r = 0; r < roles.size(); ++r) {
        out.stopped = out.stopped || roles[r]->stopped;
        out.lines.insert(out.lines.end(), found[r].begin(), found[r].end());
        const std::size_t n = roles[r]->points.size();
        switch (roles[r]->kind()) {
        case FeatureKind::silhouette: out.silhouette_points += n; break;
        case FeatureKind::crease: out.crease_points += n; break;
        case FeatureKind::curvature: out.curvature_points += n; break;
        default: break;
        }
    }

    // Each crossing becomes a feature point of the voxel that contains it,
    // grouped by voxel and in the roles' order, so that every voxel's list
    // is the same for any thread count.
    std::vector<std::pair<VoxelKey, blackboard::FeaturePoint>> reports;
    for (const auto& r : roles)
        for (const glm::dvec3& p : r->points) reports.push_back({board.key_of(p), {p, r->kind()}});
    blackboard::update_by_voxel(board, reports, [](Voxel& v, const blackboard::FeaturePoint& fp) {
        v.feature_points.push_back(fp);
        ++v.tallies.feature_points;
    });
    return out;
}

}  // namespace smarticles::agents
