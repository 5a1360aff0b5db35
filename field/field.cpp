#include "field/field.hpp"

#include "field/detail/primitive_bvh.hpp"
#include "field/detail/primitive_kernel.hpp"
#include "field/detail/region_cache.hpp"
#include "field/detail/warp_map.hpp"
#include "field/loader.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace smarticles::field {

namespace {

void validate(const BlobTree& tree) {
    if (tree.nodes.empty()) throw std::invalid_argument("BlobTree has no nodes");
    if (tree.root >= tree.nodes.size()) throw std::invalid_argument("BlobTree root index out of range");
    for (std::size_t i = 0; i < tree.nodes.size(); ++i) {
        const Node& n = tree.nodes[i];
        for (auto c : n.children)
            if (c >= i) throw std::invalid_argument("BlobTree node " + std::to_string(i) + ": children must precede their parent");
        if (is_primitive(n.kind) && !n.children.empty())
            throw std::invalid_argument("BlobTree node " + std::to_string(i) + ": a primitive has no children");
        if (is_operator(n.kind) && n.children.empty())
            throw std::invalid_argument("BlobTree node " + std::to_string(i) + ": an operator needs children");
        if (is_warp(n.kind) && n.children.size() != 1)
            throw std::invalid_argument("BlobTree node " + std::to_string(i) + ": a warp has exactly one child");
        if (is_primitive(n.kind) && !(n.prim.radius > 0.0))
            throw std::invalid_argument("BlobTree node " + std::to_string(i) + ": radius must be positive");
    }
}

double median(std::vector<double> v) {
    if (v.empty()) return 1.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

}  // namespace

Field::Field(const Model& model, FieldOptions options)
    : iso_(model.iso), embree_config_(options.embree_config) {
    if (!(iso_ > 0.0)) throw std::invalid_argument("iso must be positive");
    const BlobTree& tree = model.tree;
    validate(tree);

    // Preorder flattening (iterative, so depth costs no stack).
    std::vector<std::uint8_t> seen(tree.nodes.size(), 0);
    std::vector<std::uint32_t> label_of_flat;
    labels_.push_back("");
    struct Frame { std::uint32_t tree_node, parent_flat, label; };
    std::vector<Frame> stack{{tree.root, 0, 0}};
    while (!stack.empty()) {
        const Frame f = stack.back();
        stack.pop_back();
        if (seen[f.tree_node]++) throw std::invalid_argument("BlobTree node " + std::to_string(f.tree_node) + " has two parents");
        const Node& n = tree.nodes[f.tree_node];
        const auto idx = static_cast<std::uint32_t>(flat_.size());
        std::uint32_t label = f.label;
        if (!n.attr.empty()) {
            auto it = std::find(labels_.begin(), labels_.end(), n.attr);
            label = static_cast<std::uint32_t>(it - labels_.begin());
            if (it == labels_.end()) labels_.push_back(n.attr);
        }
        FlatNode fn{n.kind, idx == 0 ? 0 : f.parent_flat, 0, static_cast<std::uint32_t>(n.children.size()), 0,
                    f.tree_node};
        if (is_primitive(n.kind)) {
            fn.arg = static_cast<std::uint32_t>(prims_.size());
            prims_.push_back(detail::compile_primitive(n.kind, n.prim));
            prim_flat_.push_back(idx);
            prim_tree_node_.push_back(f.tree_node);
            prim_label_.push_back(label);
        } else if (is_warp(n.kind)) {
            fn.arg = static_cast<std::uint32_t>(warps_.size());
            warps_.push_back(detail::compile_warp(n.kind, n.warp));
        } else if (n.kind == NodeKind::ricci) {
            fn.arg = static_cast<std::uint32_t>(ricci_n_.size());
            ricci_n_.push_back(n.ricci_n);
        }
        flat_.push_back(fn);
        for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) stack.push_back({*it, idx, label});
    }
    if (flat_.size() != tree.nodes.size())
        throw std::invalid_argument("BlobTree has nodes not reachable from the root");
    // Subtree ends: children follow their parent in preorder, so a reverse
    // pass propagates each end to the parent.
    for (std::size_t i = 0; i < flat_.size(); ++i) flat_[i].end = static_cast<std::uint32_t>(i + 1);
    for (std::size_t i = flat_.size(); i-- > 1;)
        flat_[flat_[i].parent].end = std::max(flat_[flat_[i].parent].end, flat_[i].end);

    // The nearest warp strictly above each node (kNoWarp for none), so that
    // mapping to world space costs the warps above a node, not its depth.
    warp_above_.assign(flat_.size(), kNoWarp);
    for (std::uint32_t i = 1; i < flat_.size(); ++i) {
        const std::uint32_t parent = flat_[i].parent;  // precedes i in preorder
        warp_above_[i] = is_warp(flat_[parent].kind) ? parent : warp_above_[parent];
    }
    // A run of transforms composes into one affine map: for each transform
    // node, the map of it and the transforms straight above it, and the first
    // warp above that run that is not a transform. Boxes then cross a chain
    // of nested transforms in one step, so bounds cost the bends, twists and
    // tapers above a node rather than its depth, and are no looser for it
    // (one box of the composed map, not a box per level).
    struct Affine {
        glm::dmat3 linear{1.0};
        glm::dvec3 translate{0.0};
    };
    std::vector<Affine> chain(flat_.size());
    std::vector<std::uint32_t> above_chain(flat_.size(), kNoWarp);
    for (std::uint32_t i = 0; i < flat_.size(); ++i) {  // parents first (preorder)
        if (flat_[i].kind != NodeKind::transform) continue;
        const detail::CompiledWarp& w = warps_[flat_[i].arg];
        const std::uint32_t up = warp_above_[i];
        if (up != kNoWarp && flat_[up].kind == NodeKind::transform) {
            chain[i] = {chain[up].linear * w.forward_linear, chain[up].linear * w.translate + chain[up].translate};
            above_chain[i] = above_chain[up];
        } else {
            chain[i] = {w.forward_linear, w.translate};
            above_chain[i] = up;
        }
    }
    // Maps a box from node i's frame to world space through its ancestors' warps.
    auto to_world = [&](std::uint32_t i, Box b) {
        for (std::uint32_t w = warp_above_[i]; w != kNoWarp;) {
            if (b.empty()) return b;
            if (flat_[w].kind == NodeKind::transform) {
                Box out;
                for (int c = 0; c < 8; ++c) out.extend(chain[w].linear * b.corner(c) + chain[w].translate);
                b = out;
                w = above_chain[w];
            } else {
                b = detail::warp_bounds(warps_[flat_[w].arg], b);
                w = warp_above_[w];
            }
        }
        return b;
    };

    std::vector<Box> world_support(prims_.size());
    std::vector<double> extents;
    for (std::size_t p = 0; p < prims_.size(); ++p) {
        const Node& n = tree.nodes[prim_tree_node_[p]];
        world_support[p] = to_world(prim_flat_[p], detail::primitive_support(n.kind, n.prim));
        support_.extend(world_support[p]);
        const glm::dvec3 e = world_support[p].extent();
        extents.push_back(std::min({e.x, e.y, e.z}));
    }
    const std::vector<Box> local = field::node_bounds(tree);
    const std::vector<Box> local_surface = field::node_bounds(tree, iso_);
    node_bounds_.resize(tree.nodes.size());
    node_surface_bounds_.resize(tree.nodes.size());
    for (std::uint32_t i = 0; i < flat_.size(); ++i) {
        // A node's own bounds are in its parent's frame once its own warp is applied.
        const std::uint32_t t = flat_[i].tree_node;
        node_bounds_[t] = i == 0 ? local[t] : to_world(i, local[t]);
        node_surface_bounds_[t] = i == 0 ? local_surface[t] : to_world(i, local_surface[t]);
    }
    // A warp's surface is its child's, in world space: its bounds are its
    // child's world bounds, which cross the warp once, as one map with the
    // warps above. (Its own box in its parent's frame, crossed again, would be
    // looser.) Children follow their parent in preorder: the child is i + 1.
    for (std::uint32_t i = static_cast<std::uint32_t>(flat_.size()); i-- > 0;)
        if (is_warp(flat_[i].kind) && i + 1 < flat_.size()) {
            node_bounds_[flat_[i].tree_node] = node_bounds_[flat_[i + 1].tree_node];
            node_surface_bounds_[flat_[i].tree_node] = node_surface_bounds_[flat_[i + 1].tree_node];
        }
    bounds_ = local[tree.root];
    for (const Box* b : {&bounds_, &support_})
        if (!b->empty() && !(std::isfinite(b->diagonal()) && std::isfinite(b->lo.x + b->lo.y + b->lo.z) &&
                             std::isfinite(b->hi.x + b->hi.y + b->hi.z)))
            throw std::invalid_argument("the field's bounds are not finite (a transform's scale or a warp's rate "
                                        "too large)");

    std::vector<std::uint32_t> all(flat_.size());
    for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
    tape_ = compile(all);

    const double typical = median(extents);  // 2R for a point primitive
    const double diagonal = bounds_.empty() ? 0.0 : bounds_.diagonal();
    region_size_ = options.region_size > 0.0 ? options.region_size : std::max(0.25 * typical, diagonal / 32.0);
    // The region grid's cells over the support: as many keys as the shared
    // cache can ever be asked for (its lookup table is sized by them).
    double cells = static_cast<double>(detail::kSharedRegions);
    if (!support_.empty() && region_size_ > 0.0) {
        const glm::dvec3 n = glm::floor(support_.extent() / region_size_) + 1.0;
        cells = std::min(cells, n.x * n.y * n.z);
    }
    regions_ = std::make_unique<detail::RegionCache>(detail::kSharedRegions, static_cast<std::size_t>(cells));
    hessian_step_ = 1e-5 * typical;
    bvh_ = std::make_unique<detail::PrimitiveBvh>(std::move(world_support), options.embree_config);

    // |∇(w (1 − d²/R²)³)| = 6 |w| x (1 − x²)² / R with x = d/R (|∇d| = 1),
    // largest at x = 1/√5. A transform's inverse map scales gradients by at
    // most its spectral norm, bounded by √(max row sum of |AᵀA|) (exact for
    // a rotation and scale); the other warps have no such bound here, nor a
    // Ricci blend with n < 1, whose ∂F/∂f_i = (f_i/F)^(n−1) grows unbounded.
    const double kernel_slope = 6.0 / std::sqrt(5.0) * (16.0 / 25.0);
    auto spectral_bound = [](const glm::dmat3& a) {
        const glm::dmat3 g = glm::transpose(a) * a;
        double row = 0.0;
        for (int r = 0; r < 3; ++r) row = std::max(row, std::abs(g[0][r]) + std::abs(g[1][r]) + std::abs(g[2][r]));
        return std::sqrt(row);
    };
    // Whether a node is inside a Ricci blend with n < 1 (parents first in preorder).
    std::vector<char> steep(flat_.size(), 0);
    for (std::uint32_t i = 0; i < flat_.size(); ++i) {
        const std::uint32_t up = flat_[i].parent;
        steep[i] = (i != 0 && steep[up]) ||
                   (i != 0 && flat_[up].kind == NodeKind::ricci && ricci_n_[flat_[up].arg] < 1.0);
    }
    prim_slope_.resize(prims_.size());
    for (std::size_t p = 0; p < prims_.size(); ++p) {
        double l = steep[prim_flat_[p]] ? std::numeric_limits<double>::infinity()
                                        : kernel_slope * std::abs(prims_[p].weight) * std::sqrt(prims_[p].inv_r2);
        for (std::uint32_t w = warp_above_[prim_flat_[p]]; w != kNoWarp; w = warp_above_[w])
            l *= flat_[w].kind == NodeKind::transform ? spectral_bound(warps_[flat_[w].arg].inv_linear)
                                                     : std::numeric_limits<double>::infinity();
        prim_slope_[p] = l;
    }
}

Field::~Field() = default;

double Field::slope_bound(std::span<const std::uint32_t> primitives,
                          std::vector<std::pair<std::uint32_t, double>>& scratch) const {
    // Each entry is a node's bound, complete once every node after it in
    // preorder (its descendants among them) has been taken: a max-heap on
    // the preorder index takes the subtrees bottom-up, merging the entries
    // of one node with its operator as they come off together.
    scratch.clear();
    for (const std::uint32_t p : primitives) scratch.push_back({prim_flat_[p], prim_slope_[p]});
    if (scratch.empty()) return 0.0;
    auto later = [](const std::pair<std::uint32_t, double>& a, const std::pair<std::uint32_t, double>& b) {
        return a.first < b.first;
    };
    std::make_heap(scratch.begin(), scratch.end(), later);
    for (;;) {
        std::pop_heap(scratch.begin(), scratch.end(), later);
        auto [node, bound] = scratch.back();
        scratch.pop_back();
        const NodeKind kind = flat_[node].kind;
        const bool steepest = kind == NodeKind::union_ || kind == NodeKind::intersection || kind == NodeKind::difference;
        while (!scratch.empty() && scratch.front().first == node) {
            std::pop_heap(scratch.begin(), scratch.end(), later);
            bound = steepest ? std::max(bound, scratch.back().second) : bound + scratch.back().second;
            scratch.pop_back();
        }
        if (node == 0) return bound;
        scratch.push_back({flat_[node].parent, bound});
        std::push_heap(scratch.begin(), scratch.end(), later);
    }
}

std::size_t Field::primitive_count() const { return prims_.size(); }
const Box& Field::primitive_support(std::uint32_t i) const { return bvh_->bounds()[i]; }

glm::dvec3 Field::primitive_anchor(std::uint32_t i) const {
    const detail::CompiledPrimitive& c = prims_[i];
    glm::dvec3 p = c.p0;
    if (c.kind == NodeKind::circle) {
        const glm::dvec3 helper = std::abs(c.p1.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        p += c.size * glm::normalize(glm::cross(c.p1, helper));
    } else if (c.kind == NodeKind::line) {
        p += 0.5 * c.p1;  // p1 holds b - a
    }
    for (std::uint32_t w = warp_above_[prim_flat_[i]]; w != kNoWarp; w = warp_above_[w])
        p = detail::forward_warp(warps_[flat_[w].arg], p);
    return p;
}

void Field::primitives_overlapping(const Box& box, std::vector<std::uint32_t>& out) const { bvh_->overlapping(box, out); }
void Field::primitives_containing(const glm::dvec3& p, std::vector<std::uint32_t>& out) const {
    bvh_->containing(p, out);
}
void Field::ray_supports(const glm::dvec3& p, const glm::dvec3& d, double t_max, std::vector<RaySpan>& out) const {
    bvh_->ray_intervals(p, d, t_max, out);
}

Tape Field::compile(std::span<const std::uint32_t> active) const {
    // `active` holds preorder indices, sorted, closed under taking parents.
    // Point primitives directly under a blend are gathered into one
    // point_blend per blend (SoA, summed in preorder), emitted when the blend
    // closes; the blend then sums its other operands and that one. Those
    // directly under a union are gathered into one point_union (the largest,
    // the first of tied ones in preorder, pushed as its own node's value),
    // which the union then takes as one operand among its others.
    Tape tape;
    // The tape's size is known before it is written: one instruction per
    // active node at most (and a second for a warp), one point for each
    // point directly under a blend or a union. Reserved, the tape is
    // written without its arrays growing (a region's tape was some 35
    // allocations, 2 600 regions of a 150-ball render).
    std::size_t point_count = 0, warps = 0;
    for (const std::uint32_t idx : active) {
        const FlatNode& n = flat_[idx];
        warps += is_warp(n.kind);
        if (n.kind == NodeKind::point && idx != 0) {
            const NodeKind parent = flat_[n.parent].kind;
            point_count += parent == NodeKind::blend || parent == NodeKind::union_;
        }
    }
    tape.code.reserve(active.size() + warps);
    tape.points.reserve(point_count);
    // The open operators, innermost last; the point primitives pending for
    // a blend or a union are on one stack, each open node's from its
    // `points_begin` on (an inner node's are taken off when it closes).
    struct Open {
        std::uint32_t node, active_children = 0;
        bool base_active = false;
        std::size_t points_begin = 0;
    };
    std::vector<Open> open;
    std::vector<std::uint32_t> pending;
    pending.reserve(point_count);
    std::uint32_t values = 0, points = 1;
    auto push_value = [&] { tape.max_values = std::max(tape.max_values, ++values); };
    auto close = [&](Open& o) {
        const FlatNode& n = flat_[o.node];
        if (is_warp(n.kind)) {
            tape.code.push_back({Opcode::warp_pop, 0, n.arg, 0, o.node});
            --points;
            return;
        }
        std::uint32_t operands = o.active_children;
        const std::span<const std::uint32_t> own_points =
            std::span<const std::uint32_t>(pending).subspan(o.points_begin);
        if (!own_points.empty()) {
            const auto begin = static_cast<std::uint32_t>(tape.points.size());
            for (const std::uint32_t p : own_points) {
                const detail::CompiledPrimitive& c = prims_[p];
                tape.points.x.push_back(c.p0.x);
                tape.points.y.push_back(c.p0.y);
                tape.points.z.push_back(c.p0.z);
                tape.points.r2.push_back(c.r2);
                tape.points.inv_r2.push_back(c.inv_r2);
                tape.points.weight.push_back(c.weight);
                tape.points.primitive.push_back(p);
                tape.points.node.push_back(prim_flat_[p]);
            }
            const auto count = static_cast<std::uint32_t>(own_points.size());
            pending.resize(o.points_begin);
            const bool blend = n.kind == NodeKind::blend;
            tape.code.push_back({blend ? Opcode::point_blend : Opcode::point_union, 0, begin, count, o.node});
            push_value();
            operands = operands - count + 1;
            // The point_blend is the whole blend; a union still selects
            // (the part, and the omitted operands' zero).
            if (blend && operands == 1) return;
        }
        Instruction ins{Opcode::blend, 0, n.arg, operands, o.node};
        switch (n.kind) {
        case NodeKind::blend: ins.op = Opcode::blend; break;
        case NodeKind::union_: ins.op = Opcode::union_; break;
        case NodeKind::intersection: ins.op = Opcode::intersection; break;
        case NodeKind::difference: ins.op = Opcode::difference; break;
        default: ins.op = Opcode::ricci; break;
        }
        if (n.kind == NodeKind::difference) {
            const std::uint32_t active_subtrahends = o.active_children - (o.base_active ? 1 : 0);
            if (!o.base_active) ins.flags |= kBaseInactive;
            if (active_subtrahends < n.children - 1) ins.flags |= kHasInactive;
        } else if (o.active_children < n.children) {
            ins.flags |= kHasInactive;
        }
        tape.code.push_back(ins);
        values = values - operands + 1;
    };
    for (const std::uint32_t idx : active) {
        while (!open.empty() && idx >= flat_[open.back().node].end) {
            close(open.back());
            open.pop_back();
        }
        if (!open.empty()) {
            ++open.back().active_children;
            if (idx == open.back().node + 1) open.back().base_active = true;
        }
        const FlatNode& n = flat_[idx];
        if (n.kind == NodeKind::point && !open.empty() &&
            (flat_[open.back().node].kind == NodeKind::blend || flat_[open.back().node].kind == NodeKind::union_)) {
            pending.push_back(n.arg);
            ++tape.primitives;
        } else if (is_primitive(n.kind)) {
            tape.code.push_back({Opcode::prim, 0, n.arg, 0, idx});
            ++tape.primitives;
            push_value();
        } else {
            if (is_warp(n.kind)) {
                tape.code.push_back({Opcode::warp_push, 0, n.arg, 0, idx});
                tape.max_points = std::max(tape.max_points, ++points);
            }
            Open o;
            o.node = idx;
            o.points_begin = pending.size();
            open.push_back(o);
        }
    }
    while (!open.empty()) {
        close(open.back());
        open.pop_back();
    }
    return tape;
}

Tape Field::prune(std::span<const std::uint32_t> primitives, std::vector<std::uint32_t>& scratch) const {
    // scratch: one stamp per flat node plus the current stamp at the end.
    if (scratch.size() != flat_.size() + 1) scratch.assign(flat_.size() + 1, 0);
    const std::uint32_t stamp = ++scratch.back();
    if (stamp == 0) {  // wrapped: clear and restart
        std::fill(scratch.begin(), scratch.end(), 0);
        return prune(primitives, scratch);
    }
    std::vector<std::uint32_t> active;
    active.reserve(primitives.size() * 2 + 1);
    for (const std::uint32_t p : primitives) {
        std::uint32_t i = prim_flat_[p];
        while (scratch[i] != stamp) {
            scratch[i] = stamp;
            active.push_back(i);
            if (i == 0) break;
            i = flat_[i].parent;
        }
    }
    std::sort(active.begin(), active.end());
    return compile(active);
}

Tape Field::prune_subtree(std::uint32_t node, std::span<const std::uint32_t> primitives,
                          std::vector<std::uint32_t>& scratch) const {
    if (scratch.size() != flat_.size() + 1) scratch.assign(flat_.size() + 1, 0);
    const std::uint32_t stamp = ++scratch.back();
    if (stamp == 0) {
        std::fill(scratch.begin(), scratch.end(), 0);
        return prune_subtree(node, primitives, scratch);
    }
    std::vector<std::uint32_t> active;
    for (const std::uint32_t p : primitives) {
        std::uint32_t i = prim_flat_[p];
        if (i < node || i >= flat_[node].end) continue;
        while (scratch[i] != stamp) {
            scratch[i] = stamp;
            active.push_back(i);
            if (i == node) break;
            i = flat_[i].parent;
        }
    }
    if (active.empty()) return {};
    // The warps above the subtree still map world space into it; the
    // operators above it are left out.
    for (std::uint32_t i = node; i != 0;) {
        i = flat_[i].parent;
        if (is_warp(flat_[i].kind)) active.push_back(i);
    }
    std::sort(active.begin(), active.end());
    return compile(active);
}

}  // namespace smarticles::field
