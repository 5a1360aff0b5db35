#pragma once
// Hidden line removal on the implicit surface itself (§6.2.7, SPEC §3): a
// point is visible when the segment from it to the eye stays outside the
// surface. The segment is marched on the field (f > iso anywhere on it means
// hidden), from just off the point to where it leaves the field's support,
// with steps of a fraction of a voxel, an eighth as long within a step of
// the surface (grazing rays), and only on the stretches of the ray inside
// some primitive's support (one Embree ray query; the field is zero
// elsewhere). The rough mesh does not decide (it mis-classifies points
// near silhouettes, which is where lines are), but it may say where to
// look first: where a ray cast against it passes between entering and
// leaving it, one sample of the field above iso proves the point hidden.

#include "blackboard/blackboard.hpp"
#include "blackboard/feature.hpp"
#include "field/evaluator.hpp"
#include "field/model.hpp"
#include "field/triangle_bvh.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_group.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <span>
#include <vector>

namespace smarticles::engine {

class Visibility {
public:
    /// @param step marching step along the ray (a fraction of a voxel)
    /// @param occluders the rough mesh, whose ray casts say where to sample
    ///        first (null: every point is marched)
    Visibility(const field::Field& field, const field::Camera& camera, double step,
               const field::TriangleBvh* occluders = nullptr);

    /// Whether p (on the surface) is seen from the camera.
    bool visible(field::Evaluator& ev, const glm::dvec3& p) const;

    [[nodiscard]] double step() const { return step_; }

private:
    const field::Field& field_;
    const field::Camera& camera_;
    double step_;
    double offset_;  ///< where the march starts, off the point itself
    const field::TriangleBvh* occluders_;
};

/// The board's rough mesh (every voxel's triangles) in a BVH, for
/// Visibility's ray casts.
std::unique_ptr<field::TriangleBvh> mesh_occluders(const blackboard::Blackboard& board,
                                                   const std::string& embree_config = {});

/// Visibilities found before (VisibilityAhead): none where a point was not marched.
using KnownVisibility = std::function<std::optional<bool>(const glm::dvec3&)>;

/// The visibility of every point of every line, in parallel; `evaluator`
/// gives the calling thread's own evaluator.
/// `stop`, asked before each block of points (from any thread), ends the
/// work early: the points not reached are marked hidden. A point `known`
/// answers for is not marched again.
std::vector<std::vector<bool>> visible_points(const Visibility& visibility,
                                              std::span<const blackboard::FeatureLine* const> lines,
                                              const std::function<field::Evaluator&()>& evaluator,
                                              const std::function<bool()>& stop = nullptr,
                                              const KnownVisibility& known = nullptr);

/// Visibility found ahead of its stage. The points of lines, as they are
/// committed, wait in a queue; while the run lets it (resume() until
/// pause(): the manager's choice and commit, where one thread works alone
/// most of the time), a task of the run's arena marches them to the eye,
/// block by block, on whichever thread is idle; the stage then looks up
/// what was found (KnownVisibility) and marches only the rest. A point's
/// visibility is what Visibility::visible gives whichever thread marches
/// it, and when: the output is the same. So are the run's counts: each point's
/// march keeps its evaluations, and the stage counts those of the points
/// it looks up (the points the lines lose before the stage, to linking and
/// stubs, were marched for nothing and are not counted).
class VisibilityAhead {
public:
    /// A point's visibility and the evaluations its march took.
    struct Known {
        bool visible;
        std::uint32_t evaluations;
    };
    /// @param threads the run's threads: with fewer than 2 nothing is
    ///        marched ahead (no thread is ever idle), and add() keeps nothing
    /// @param stop asked before each block (from any thread): once it says
    ///        so, the blocks not begun are left to the stage
    VisibilityAhead(const Visibility& visibility, const field::Field& field, int threads,
                    std::function<bool()> stop = nullptr);
    /// Cancels what has not begun and waits for the rest.
    ~VisibilityAhead();
    VisibilityAhead(const VisibilityAhead&) = delete;
    VisibilityAhead& operator=(const VisibilityAhead&) = delete;

    /// Queues these points to be marched ahead (a copy is kept), in blocks of 16.
    void add(std::span<const glm::dvec3> points);
    /// Lets the queue be marched (a task starts marching it, block by
    /// block), or stops it after the blocks begun.
    void resume();
    void pause();
    /// Waits for the blocks still queued (this thread marches them too),
    /// then files every point marched.
    void finish();
    /// After finish(): what was marched for a point of the same
    /// coordinates, bit for bit; none if it was not.
    [[nodiscard]] std::optional<Known> known(const glm::dvec3& p) const;
    /// After finish(): the points marched, and those of them marched
    /// before finish() was called.
    [[nodiscard]] std::size_t marched() const { return marched_; }
    [[nodiscard]] std::size_t marched_before_finish() const { return before_finish_; }

private:
    struct Block {
        std::vector<glm::dvec3> points;
        std::vector<char> visible;             ///< 0 hidden, 1 visible, 2 not marched
        std::vector<std::uint32_t> evaluations;  ///< each point's march
    };
    static std::uint64_t hash(const glm::dvec3& p);
    void march(Block& b);
    /// The next block queued (none: the queue is empty).
    Block* next();
    /// Marches queued blocks while not paused.
    void drain();

    const Visibility& visibility_;
    const field::Field& field_;
    std::function<bool()> stop_;
    bool on_ = false;
    std::deque<Block> blocks_;  ///< appended by one thread, under lock_ (the queue: from next_ on)
    std::mutex lock_;
    std::size_t next_ = 0;
    std::atomic<bool> paused_{true}, draining_{false};
    /// The marches' evaluators, counting into no run's counter: nothing the
    /// run decides by its evaluations (budgets, exploration) depends on
    /// when threads were idle.
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators_;
    tbb::task_group tasks_;
    /// finish()'s table: open addressing, each slot 1 + block × 16 + offset
    /// (0: empty), a power of two at least twice the points.
    std::vector<std::atomic<std::uint64_t>> slots_;
    std::atomic<std::size_t> marching_{0};  ///< points marched so far
    std::size_t marched_ = 0, before_finish_ = 0;
};

/// Puts a point near `x` (on the chord between two points of a line of the
/// kind, `along` it, `reach` long) onto the line's feature; none where it
/// fails.
using FeatureSnap = std::function<std::optional<glm::dvec3>(field::Evaluator&, blackboard::FeatureKind,
                                                             const glm::dvec3& x, const glm::dvec3& along, double reach)>;

/// How refine_visibility_changes found its points.
struct RefineStats {
    std::size_t from_outlines = 0;  ///< where an outline in front crosses the segment's image
    std::size_t by_bisection = 0;   ///< elsewhere
};

/// Where a line's visibility changes between two of its points, the point
/// of its feature where it changes is inserted between them as a visible
/// point: the line's visible run then ends where its feature is hidden,
/// not up to a whole step short. Mostly the feature goes behind another
/// part of the surface (a T-junction, as the eye sees it): there a traced
/// outline (silhouette or crease) in front crosses the segment's image.
/// The crossing is refined on the features themselves (the outline's and
/// the line's points there snapped onto their features, and their chords'
/// directions through them met in the image), moved half of
/// 1/2^bisections of the segment towards the visible end, snapped, and
/// checked visible by one march (where it is not, steps towards the
/// visible end and bisection back find it). Elsewhere the segment's chord
/// is bisected `bisections` times, each probe snapped onto the feature and
/// marched to the eye, and the visible end of the final bracket is the
/// point. Where every snap fails, nothing is inserted. The changes are
/// found in parallel over the lines (reading all of them), then inserted;
/// the result does not depend on the threads. Returns the points inserted.
std::size_t refine_visibility_changes(const Visibility& visibility, const field::Camera& camera,
                                      std::span<blackboard::FeatureLine* const> lines,
                                      std::span<std::vector<bool>* const> visible,
                                      const std::function<field::Evaluator&()>& evaluator, const FeatureSnap& snap,
                                      int bisections = 5, const std::function<bool()>& stop = nullptr,
                                      RefineStats* stats = nullptr);

}  // namespace smarticles::engine
