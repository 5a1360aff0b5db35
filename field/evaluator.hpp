#pragma once
// Evaluating a Field. One Evaluator per thread: it owns its stacks, its
// per-region candidate cache and its evaluation-counter slot, and is not safe
// to share. Batch evaluation over spans of points is the main API; the
// single-point calls are batches of one.
//
// Restriction (SPEC §2.3, "Embree"): a primitive contributes nothing outside
// its support, so evaluating only the primitives whose support contains the
// point gives the full tree's value and gradient. Three ways to evaluate:
//   Restriction::full         walk the whole tape
//   Restriction::point_query  one Embree point query per point, then the
//                             tape pruned to what it found
//   Restriction::region       (default) the tape pruned once per cell of a
//                             grid of edge Field::region_size(), from one
//                             Embree box query, cached and reused while
//                             evaluations stay in the cell
// Curvature follows seed eq 2.16 / [Ebe99]; see Curvature for the sign.
//
// Counting (the seed's cost measure): every walk of the tape at one point is
// one evaluation, whatever it computes: a value, a value and gradient, or a
// value, gradient and Hessian (so curvature() counts 1).
// curvature_numerical() walks the tape 7 times (6 with the sample given).

#include "field/field.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

namespace smarticles::field {

/// Value and gradient of the field at a point, and the smooth part of the
/// field it is on.
///
/// `part` names the choices the tree's unions, intersections and
/// differences make at the point: each one that selects an operand (a
/// non-zero value) adds that operand's node, blends and Ricci blends gather
/// their non-zero operands' choices, and the set is hashed (an XOR of mixed
/// node ids, 0 for a field with no such operator). Two samples with the same
/// part are on one smooth piece of the field; a crease separates samples of
/// different parts. It does not depend on the restriction: pruned tapes
/// keep every node's id.
struct Sample {
    double value = 0.0;
    glm::dvec3 gradient{0.0};
    std::uint64_t part = 0;
};

/// @brief Differential geometry of the iso-surface through a point.
///
/// Sign convention: curvatures are taken with respect to the outward normal
/// n = −∇f/|∇f| (fields of the model decrease outwards), so a sphere of radius
/// r has k1 = k2 = mean = 1/r and gaussian = 1/r², and a saddle has
/// gaussian < 0. This is the negative of eq 2.16's γ, whose sign changes are
/// the same. Evaluator::curvature() takes the Hessian in closed form in the
/// same walk of the tape as the value and gradient;
/// Evaluator::curvature_numerical() takes it from central differences of the
/// analytic gradient (step Field::hessian_step(), 6 extra evaluations), as
/// the seed computes it, and is kept as the reference.
struct Curvature {
    double value = 0.0;
    glm::dvec3 gradient{0.0};
    glm::dmat3 hessian{0.0};
    double mean = 0.0;      ///< H = (k1 + k2) / 2
    double gaussian = 0.0;  ///< K = k1 · k2
    double k1 = 0.0;        ///< larger principal curvature
    double k2 = 0.0;        ///< smaller principal curvature
    glm::dvec3 dir1{0.0};   ///< principal direction of k1 (unit, tangent)
    glm::dvec3 dir2{0.0};   ///< principal direction of k2 (unit, tangent)
    bool valid = false;     ///< false where the gradient vanishes
};

/// Contribution of one primitive at a point: its kernel value there.
struct Contribution {
    std::uint32_t primitive;
    double value;
};

/// The attribute at a point (§6.3.2): the label of the largest contributor.
struct Attribute {
    std::string label;            ///< "" when no primitive contributes or it has no label
    std::int64_t primitive = -1;  ///< the largest contributor, -1 if none
    double ratio = 0.0;           ///< its |contribution| / Σ |contributions|, in [0, 1]
};

enum class Restriction { full, point_query, region };

/// @brief The curvature of the level set through a point with the given
/// value, gradient and Hessian (the shape operator's eigen-decomposition in
/// the tangent plane, with the sign of Curvature). `valid` is false where the
/// gradient vanishes.
Curvature curvature_from(double value, const glm::dvec3& gradient, const glm::dmat3& hessian);

/// @brief A tape pruned to the primitives whose support overlaps a box.
/// Immutable once built; may be shared between threads (the blackboard's
/// voxels own these).
struct Region {
    Box box;
    Tape tape;
    std::vector<std::uint32_t> primitives;  ///< sorted
};

class Evaluator {
public:
    explicit Evaluator(const Field& field, Restriction restriction = Restriction::region);
    /// An evaluator that also counts into `run` (a run's own counter, so that
    /// runs sharing one Field each count their own evaluations).
    Evaluator(const Field& field, EvaluationCounter* run, Restriction restriction = Restriction::region);
    ~Evaluator();
    Evaluator(const Evaluator&) = delete;
    Evaluator& operator=(const Evaluator&) = delete;

    /// @brief Value and gradient at each point.
    void evaluate(std::span<const glm::dvec3> points, std::span<Sample> out);
    /// Value only at each point.
    void values(std::span<const glm::dvec3> points, std::span<double> out);
    /// @brief Value and gradient at each point, all inside `region.box`.
    void evaluate(const Region& region, std::span<const glm::dvec3> points, std::span<Sample> out);

    Sample sample(const glm::dvec3& p);
    /// @brief Value and gradient at p, and the closed-form Hessian into
    /// `hessian` (1 evaluation: curvature() without the shape operator).
    Sample sample(const glm::dvec3& p, glm::dmat3& hessian);
    double value(const glm::dvec3& p) { return sample(p).value; }
    /// @brief Value and gradient at p of another tape of this evaluator's
    /// field (one evaluation): a subtree's, from Field::prune_subtree.
    Sample sample(const Tape& tape, const glm::dvec3& p) {
        count(1);
        return run(tape, p, nullptr);
    }

    /// @brief Curvature of the iso-surface through p, from the closed-form
    /// Hessian (1 evaluation). value and gradient are the bits sample(p) gives.
    Curvature curvature(const glm::dvec3& p);
    /// The same for callers that hold the sample at p: the Hessian's walk
    /// computes value and gradient anyway, so `at_p` is not used (1 evaluation).
    Curvature curvature(const glm::dvec3& p, const Sample& at_p);
    /// @brief Closed-form curvature at each point (one evaluation each).
    void curvatures(std::span<const glm::dvec3> points, std::span<Curvature> out);
    /// @brief Curvature with the Hessian from central differences of the
    /// analytic gradient, step Field::hessian_step() (7 evaluations): the
    /// reference the closed form is tested against.
    Curvature curvature_numerical(const glm::dvec3& p);
    /// The same with the sample at p already known (6 evaluations).
    Curvature curvature_numerical(const glm::dvec3& p, const Sample& at_p);
    /// The primitives that contribute a non-zero value at p.
    std::vector<Contribution> contributions(const glm::dvec3& p);
    /// The attribute at p (§6.3.2).
    Attribute attribute(const glm::dvec3& p);

    /// Builds the region of a box with one Embree query.
    Region make_region(const Box& box);

    [[nodiscard]] const Field& field() const { return field_; }
    [[nodiscard]] Restriction restriction() const { return restriction_; }
    /// Evaluations this evaluator has counted.
    [[nodiscard]] std::uint64_t evaluations() const { return own_count_; }
    /// Regions this evaluator built so far (for the field's shared cache or
    /// its own).
    [[nodiscard]] std::uint64_t regions_built() const { return regions_built_; }

private:
    const Tape& tape_for(const glm::dvec3& p);
    /// One walk of the tape; with kHessian also the Hessian into *hessian.
    template <bool kHessian>
    Sample walk(const Tape& tape, const glm::dvec3& p, std::vector<Contribution>* contributions,
                glm::dmat3* hessian);
    Sample run(const Tape& tape, const glm::dvec3& p, std::vector<Contribution>* contributions) {
        return walk<false>(tape, p, contributions, nullptr);
    }
    void count(std::uint64_t n) {
        own_count_ += n;
        slot_->add(n);
        if (run_slot_) run_slot_->add(n);
    }

    const Field& field_;
    Restriction restriction_;
    EvaluationCounter::Slot* slot_;
    EvaluationCounter* run_ = nullptr;
    EvaluationCounter::Slot* run_slot_ = nullptr;
    std::uint64_t own_count_ = 0;
    std::uint64_t regions_built_ = 0;

    struct ValueEntry { double v; glm::dvec3 g; std::uint64_t part; std::uint32_t node; };
    struct PointEntry { glm::dvec3 q; glm::dmat3 jac; };
    /// Second derivatives ∂²q_i/∂p² of a point-stack entry (Hessian walks).
    struct PointSecond { glm::dmat3 q2[3]; bool curved; };
    std::vector<ValueEntry> values_;
    std::vector<PointEntry> points_;
    std::vector<glm::dmat3> hessians_;     // parallel to values_ in Hessian walks
    std::vector<PointSecond> seconds_;     // parallel to points_ in Hessian walks

    // Region cache: cell key → pruned tape (the field's shared one's, or
    // this evaluator's own where that is full), plus the last cell used.
    std::unordered_map<std::uint64_t, const Region*> cache_;
    std::vector<std::unique_ptr<Region>> own_regions_;
    std::uint64_t last_key_ = ~std::uint64_t{0};
    const Region* last_region_ = nullptr;
    Tape empty_tape_;
    Tape query_tape_;
    std::vector<std::uint32_t> candidates_;
    std::vector<std::uint32_t> prune_scratch_;
};

}  // namespace smarticles::field
