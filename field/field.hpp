#pragma once
// The compiled, immutable field of a model (the "black box" of SPEC §2.3,
// seed §2.2.4): the tape, primitive and warp tables, the Embree BVH over the
// primitives' supports and the evaluation counter.
//
// Thread safety:
// - Fields may be constructed and destroyed from any threads at once (an
//   embedding host building one per request on its own threads): the
//   Embree set-up is serialised inside (field/detail/primitive_bvh.hpp),
//   the rest of the construction touches only the new Field.
// - A constructed Field is immutable (but for its evaluation counter and
//   its cache of the regions' tapes, which are thread-safe) and is shared by any number of threads and runs at
//   once; each thread evaluates it through its own Evaluator, which is not
//   thread-safe.
// - A Field must outlive its Evaluators and the runs that use it.

#include "field/box.hpp"
#include "field/evaluation_counter.hpp"
#include "field/model.hpp"
#include "field/ray_span.hpp"
#include "field/tape.hpp"

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace smarticles::field {

namespace detail {
struct CompiledPrimitive;
struct CompiledWarp;
class PrimitiveBvh;
class RegionCache;
}  // namespace detail

/// Options for compiling a field.
struct FieldOptions {
    /// Passed to rtcNewDevice; empty for Embree's defaults. "threads=N"
    /// would limit the whole process's oneTBB to N threads.
    std::string embree_config;
    /// Edge of the cells of the evaluators' per-region candidate caches; 0
    /// picks half the median primitive radius, or a thirty-second of the
    /// bounds' diagonal where that is more (Field::region_size).
    double region_size = 0.0;
};

/// @brief A node of the tree in preorder, as the tape compiler sees it.
struct FlatNode {
    NodeKind kind;
    std::uint32_t parent;     ///< preorder index of the parent (itself for the root)
    std::uint32_t end;        ///< one past the last preorder index of the subtree
    std::uint32_t children;   ///< number of children
    std::uint32_t arg;        ///< primitive, warp or Ricci-exponent index
    std::uint32_t tree_node;  ///< index in BlobTree::nodes
};

class Field {
public:
    /// @brief Compiles a model's tree.
    /// @throw std::invalid_argument for a malformed tree (children after parents, bad indices)
    explicit Field(const Model& model, FieldOptions options = {});
    ~Field();
    Field(const Field&) = delete;
    Field& operator=(const Field&) = delete;

    [[nodiscard]] double iso() const { return iso_; }
    /// The Embree device configuration it was compiled with (FieldOptions),
    /// for other BVHs of the same run.
    [[nodiscard]] const std::string& embree_config() const { return embree_config_; }
    /// Bounds of where the field may exceed 0 (so of its surface).
    [[nodiscard]] const Box& bounds() const { return bounds_; }
    /// Bounds of where any primitive is non-zero.
    [[nodiscard]] const Box& support() const { return support_; }
    /// Bounds of every BlobTree node (indexed like BlobTree::nodes), world space.
    [[nodiscard]] const std::vector<Box>& node_bounds() const { return node_bounds_; }
    /// Bounds of where each node's own field may reach iso (its surface and
    /// inside), world space, indexed like node_bounds(): within them for
    /// primitives, unions, intersections and differences; a blend's are its
    /// support's.
    [[nodiscard]] const std::vector<Box>& node_surface_bounds() const { return node_surface_bounds_; }

    [[nodiscard]] std::size_t primitive_count() const;
    /// World-space support of primitive i (primitives are numbered in preorder).
    [[nodiscard]] const Box& primitive_support(std::uint32_t i) const;
    /// A point on primitive i's skeleton, in world space (its centre; for a
    /// circle a point of the ring): where the polygoniser starts looking for
    /// the surface.
    [[nodiscard]] glm::dvec3 primitive_anchor(std::uint32_t i) const;
    /// A point of a primitive's skeleton with the skeleton's unit tangent
    /// there (zero where it has none: a point, a disc's or a rect's inside).
    struct SkeletonSample {
        glm::dvec3 position{0.0}, tangent{0.0};
    };
    /// Points along primitive i's skeleton, world space (through its warps
    /// and transforms), about `spacing` apart in its own frame: a point's
    /// centre; a segment's ends and points between (its middle at least); a
    /// circle's ring; a disc's centre and rim; a rect's centre, corners and
    /// edges. At most
    /// `max_samples` (≥ 1) of them. Defined in field/skeleton.cpp.
    [[nodiscard]] std::vector<SkeletonSample> skeleton_samples(std::uint32_t i, double spacing,
                                                               std::size_t max_samples = 64) const;
    /// BlobTree node index of primitive i.
    [[nodiscard]] std::uint32_t primitive_node(std::uint32_t i) const { return prim_tree_node_[i]; }
    /// Label of primitive i: its own attr or that of its nearest labelled ancestor ("" if none).
    [[nodiscard]] const std::string& primitive_label(std::uint32_t i) const { return labels_[prim_label_[i]]; }

    /// The tape of the whole tree.
    [[nodiscard]] const Tape& tape() const { return tape_; }
    /// A tape pruned to the given primitives (sorted, unique); `scratch` is
    /// reused between calls by one thread.
    Tape prune(std::span<const std::uint32_t> primitives, std::vector<std::uint32_t>& scratch) const;
    /// The tape of one node's subtree alone (preorder index `node`), pruned
    /// to the given primitives (sorted, unique; those outside the subtree are
    /// ignored): the field that node would have if it were the root, in world
    /// space through the warps and transforms above it. What the CSG crease
    /// search compares (engine/crease_seeds.hpp).
    Tape prune_subtree(std::uint32_t node, std::span<const std::uint32_t> primitives,
                       std::vector<std::uint32_t>& scratch) const;
    /// Preorder index of primitive i.
    [[nodiscard]] std::uint32_t primitive_preorder(std::uint32_t i) const { return prim_flat_[i]; }

    /// Primitives whose support overlaps a box / contains a point (one Embree query).
    void primitives_overlapping(const Box& box, std::vector<std::uint32_t>& out) const;
    void primitives_containing(const glm::dvec3& p, std::vector<std::uint32_t>& out) const;
    /// Appends the stretches [t0, t1] ⊆ [0, t_max] of the ray p + t·d (one
    /// Embree ray query) that lie inside a primitive's support, one per
    /// support met, unsorted. Outside them every primitive is zero, so is
    /// the field (which is below iso).
    void ray_supports(const glm::dvec3& p, const glm::dvec3& d, double t_max, std::vector<RaySpan>& out) const;
    /// A bound on the gradient's length that primitive i adds to the field,
    /// in world space: the field's gradient is at most the sum of these over
    /// the primitives whose supports hold the point (every operator is
    /// 1-Lipschitz in each operand, a transform scales by its inverse's
    /// norm). Infinite under a twist, taper or bend and under a Ricci blend
    /// with n < 1.
    [[nodiscard]] double primitive_slope(std::uint32_t i) const { return prim_slope_[i]; }
    /// A bound on the field's gradient wherever only the given primitives'
    /// supports hold the point (the others are zero there), through the
    /// tree: a union, intersection or difference is as steep as its
    /// steepest operand at most (each is a max or min of them), a blend or
    /// a Ricci blend as the sum of theirs. At most the sum of the
    /// primitive_slope()s, and for a union of many primitives the largest
    /// of them. `scratch` is reused between calls by one thread.
    [[nodiscard]] double slope_bound(std::span<const std::uint32_t> primitives,
                                     std::vector<std::pair<std::uint32_t, double>>& scratch) const;

    /// Edge of the region grid's cells. By default half the median
    /// primitive radius, so that a region's tape holds the few primitives
    /// around it, but at least a thirty-second of the bounds' diagonal
    /// (about a voxel of the default blackboard): a run's evaluations lie
    /// along the surface, and on a model of many primitives much smaller
    /// than itself finer regions are each built for a handful of
    /// evaluations (the locomotive touched 160 000 regions of 0.046 for 1.4 M
    /// evaluations, and building them took more time than evaluating).
    [[nodiscard]] double region_size() const { return region_size_; }
    /// Step of the central differences that give the Hessian from the analytic gradient.
    [[nodiscard]] double hessian_step() const { return hessian_step_; }

    /// Field evaluations counted so far by all evaluators.
    [[nodiscard]] std::uint64_t evaluations() const { return counter_.total(); }
    EvaluationCounter& counter() const { return counter_; }
    /// The regions' pruned tapes, shared by all evaluators (thread-safe).
    detail::RegionCache& regions() const { return *regions_; }

    // Tables the evaluator walks.
    [[nodiscard]] const std::vector<detail::CompiledPrimitive>& primitives() const { return prims_; }
    [[nodiscard]] const std::vector<detail::CompiledWarp>& warps() const { return warps_; }
    [[nodiscard]] const std::vector<double>& ricci_exponents() const { return ricci_n_; }
    [[nodiscard]] const std::vector<FlatNode>& flat() const { return flat_; }

private:
    Tape compile(std::span<const std::uint32_t> active_preorder) const;

    double iso_;
    std::string embree_config_;
    Box bounds_, support_;
    std::vector<Box> node_bounds_, node_surface_bounds_;
    std::vector<FlatNode> flat_;
    std::vector<detail::CompiledPrimitive> prims_;
    std::vector<std::uint32_t> prim_flat_;       ///< preorder index of primitive i
    static constexpr std::uint32_t kNoWarp = 0xffffffffu;
    std::vector<std::uint32_t> warp_above_;      ///< nearest warp above each preorder node, or kNoWarp
    std::vector<std::uint32_t> prim_tree_node_;
    std::vector<std::uint32_t> prim_label_;
    std::vector<std::string> labels_;            ///< labels_[0] == ""
    std::vector<detail::CompiledWarp> warps_;
    std::vector<double> ricci_n_;
    Tape tape_;
    std::unique_ptr<detail::PrimitiveBvh> bvh_;
    std::vector<double> prim_slope_;
    double region_size_ = 1.0;
    double hessian_step_ = 1e-5;
    mutable EvaluationCounter counter_;
    std::unique_ptr<detail::RegionCache> regions_;
};

}  // namespace smarticles::field
