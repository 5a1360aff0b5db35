#pragma once
// Choosing a system iteration's batch of tasks from the task list, in the
// list's order: a candidate a committed line of its kind already covers is
// skipped (done), and one task per feature neighbourhood, so that two tasks
// of a batch do not start on the same feature. The choice reads only what
// was committed before the iteration and does not depend on the threads.

#include "engine/task_list.hpp"

#include <functional>
#include <optional>
#include <vector>

namespace smarticles::engine {

/// A task: a behaviour, the seed it starts from, and its team.
struct Task {
    const agents::BehaviourInfo* behaviour = nullptr;
    glm::dvec3 seed{0.0};
    double priority = 0.0;                   ///< its candidate's Φ when chosen
    double first_priority = 0.0;             ///< ... and when it was first listed
    std::uint64_t number = 0;                ///< the run's task number (the inbox order key)
    double scale = 0.0;                      ///< its candidate's feature size (Candidate::scale)
    std::optional<agents::LineParts> parts;  ///< the parts at its seed, when known (Candidate::parts)
    const agents::TraceSettings* settings = nullptr;  ///< its step and criteria (the manager's)
    std::vector<agents::Smarticle*> members; ///< from the free pool
};

/// When lines of each kind were last committed near each place: a dense
/// grid over the model's bounds for each kind, each cell the latest epoch
/// of a committed line of the kind whose box, widened by the largest
/// covered radius, overlaps it (points beyond the bounds count in the
/// border cells). A candidate checked at an epoch and found not covered is
/// still not covered while its kind's stamp at its cell is older: only
/// lines of its own kind cover it, and only within that radius.
class LineStamps {
public:
    LineStamps() = default;
    /// Cells of `cell` across; a line's box is widened by `reach`, the
    /// largest covered radius (a finer grid than the radius stamps fewer
    /// candidates' places that no line came within reach of). Off (every
    /// place always changed) where the grids would pass `max_cells` (of
    /// all kinds).
    LineStamps(const field::Box& bounds, double cell, double reach, std::size_t max_cells = std::size_t{1} << 24);
    void stamp(blackboard::FeatureKind kind, const field::Box& line_box, std::uint64_t epoch);
    /// The latest epoch stamped near p for the kind (all ones when off).
    [[nodiscard]] std::uint64_t at(blackboard::FeatureKind kind, const glm::dvec3& p) const;

private:
    [[nodiscard]] glm::ivec3 cell_of(const glm::dvec3& p) const;
    [[nodiscard]] std::size_t index(blackboard::FeatureKind kind, const glm::ivec3& c) const;
    glm::dvec3 lo_{0.0};
    double cell_ = 1.0, reach_ = 1.0;
    glm::ivec3 dims_{0};
    std::vector<std::uint32_t> stamps_;  ///< by kind, then cell (off from the epoch 2³² − 1 on)
};

struct BatchRules {
    std::size_t size = 128;    ///< tasks per iteration at most
    /// A batch that would hold fewer than this many tasks (the last
    /// candidates crowd around junctions and small features) is filled again
    /// with the smaller neighbourhood, so that the cores have work; the rule
    /// does not depend on them.
    std::size_t few = 16;
    double exclusion = 1.0;    ///< one task per feature neighbourhood of this radius ...
    double fill_exclusion = 0.25;  ///< ... or this one when filling again
    /// How close a committed line of the candidate's kind covers it.
    std::function<double(blackboard::FeatureKind)> covered_radius;
    /// Where a candidate's kind tells parts apart (silhouettes, creases): a
    /// line not on the candidate's parts covers it only within this, and
    /// `parts_at` gives the parts at a point of the kind (field evaluations;
    /// the candidate keeps them). Empty or nullopt: every part covers.
    std::function<std::optional<double>(blackboard::FeatureKind)> other_part_radius;
    std::function<agents::LineParts(blackboard::FeatureKind, const glm::dvec3&)> parts_at;
    /// With stamps, a candidate found not covered at an earlier epoch is
    /// checked again only where a line was committed near it since; this
    /// choice's checks are of `epoch` (later than every stamp so far).
    const LineStamps* stamps = nullptr;
    std::uint64_t epoch = 0;
    /// Where set for a kind, a point identified on its line
    /// (Candidate::covered) is covered only by lines of its own part, and
    /// by a line's points by its open end only when it lies at most this
    /// far beyond the end (TracedIndex::near's `past_end`).
    std::function<std::optional<double>(blackboard::FeatureKind)> noticed_past_end = nullptr;
};

/// Takes at most `limit` tasks from the list (marking them done) into a batch.
std::vector<Task> choose_batch(TaskList& list, const agents::TracedIndex& traced, const BatchRules& rules,
                               std::size_t limit);

}  // namespace smarticles::engine
