#pragma once
// A smarticle: an agent Ag = (Sit, Act, Dat, f_Ag) (§2.6.1, §4.3).
//   Sit  what it sees: its voxel on the blackboard, the committed traced
//        lines near it, its team mate (§4.3.3) — see Situation
//   Act  move, stop, report, communicate, identify feature point (§4.3.5)
//   Dat  task, team, history of every sample on its path, behaviour (§4.3.6)
//   f_Ag the decision function: termination criteria checked before each
//        move (§4.3.7) — see Smarticle::decide
//
// Threading: a smarticle runs inside one TBB task and owns its evaluator and
// its data. It reads the blackboard and the committed traced lines, which do
// not change while it runs; what it reports (path sub-segments when its path
// leaves a voxel, feature points it identifies) goes to its outbox, which the
// manager commits in a fixed order after the iteration (§3.6.3: smarticles
// talk to the blackboard through the manager).

#include "agents/surface_probe.hpp"
#include "blackboard/blackboard.hpp"
#include "blackboard/feature.hpp"

#include <cstdint>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace smarticles::agents {

using blackboard::FeatureKind;
using blackboard::SamplePoint;
using blackboard::VoxelKey;

/// A fine spatial grid of points on traced lines, by kind (§2.4.1's "fine
/// spatial grid"): to tell whether a feature was traced already.
class TracedIndex {
public:
    explicit TracedIndex(double cell = 1.0) : cell_(cell) {}
    /// Adds a point of a line with the line's unit tangent there (zero if unknown).
    void add(FeatureKind kind, const glm::dvec3& p, const glm::dvec3& tangent = glm::dvec3(0.0));
    /// Adds a polyline's points with their tangents.
    void add(FeatureKind kind, const std::vector<glm::dvec3>& points);
    /// Whether a point of the kind lies within `radius` of p (radius ≤ cell).
    /// With a direction, only points of lines running along it count (within
    /// 30°), so that a line meeting another at a junction is not taken for it.
    [[nodiscard]] bool near(FeatureKind kind, const glm::dvec3& p, double radius,
                            const glm::dvec3& direction = glm::dvec3(0.0)) const;
    [[nodiscard]] double cell() const { return cell_; }
    [[nodiscard]] bool empty() const { return cells_.empty(); }

private:
    struct Key {
        std::int64_t i, j, k;
        std::uint8_t kind;
        friend bool operator==(const Key&, const Key&) = default;
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const;
    };
    Key key(FeatureKind kind, const glm::dvec3& p) const;
    struct Entry {
        glm::dvec3 position, tangent;
    };
    double cell_;
    std::unordered_map<Key, std::vector<Entry>, KeyHash> cells_;
};

enum class Action : std::uint8_t { move, stop, report, communicate, identify_feature };
std::string_view to_string(Action a);

/// Why a path ended.
enum class Termination : std::uint8_t {
    none,
    looped,         ///< came back to its start: a closed outline
    lost,           ///< the correctors could not hold the feature
    hit_crease,     ///< ran into a discontinuity (silhouettes and curvature lines stop there)
    hit_traced,     ///< ran into a line traced before
    feature_ended,  ///< the straddle points no longer straddle (creases)
    max_steps,
    left_model,     ///< left the model's bounds
};
std::string_view to_string(Termination t);

/// The task a smarticle is given by the manager (§3.4, §4.3).
enum class TaskKind : std::uint8_t { trace_silhouette, trace_crease, trace_curvature, explore };

/// Sit: what a smarticle sees before it decides.
struct Situation {
    VoxelKey voxel;
    bool voxel_known = false;      ///< the voxel is on the blackboard
    std::uint64_t voxel_samples = 0;
    bool traced_nearby = false;    ///< a committed line of the task's kind is near the proposal
    bool own_start_nearby = false; ///< the proposal came back to the path's start
    bool nearing_start = false;    ///< ... and is still closing in on it (closer than the last step, not yet close)
    bool own_path_nearby = false;  ///< the proposal runs into the path's own earlier steps
    double travelled = 0.0;        ///< path length so far
};

/// A proposed move, as a behaviour computed it.
struct Proposal {
    SurfacePoint point;
    bool converged = true;  ///< the correctors held the feature
    bool crease = false;    ///< the step crossed a discontinuity
};

/// What the smarticle reports when its path leaves a voxel.
struct SegmentReport {
    VoxelKey voxel;
    blackboard::PathSegment segment;
};

/// Termination criteria of a task (§4.3.7, §5.4.4).
struct Criteria {
    std::size_t max_steps = 4000;
    double loop_radius = 0.0;     ///< closes a loop when back within this of the start
    double min_loop_length = 0.0; ///< ... after travelling at least this far
    double traced_radius = 0.0;   ///< stops within this of a committed line of its kind (0: never)
    field::Box bounds;            ///< stops outside these
};

class Smarticle {
public:
    Smarticle(std::uint64_t id, const blackboard::Blackboard& board, const TracedIndex& traced,
              field::Evaluator& evaluator);

    // Dat
    std::uint64_t id() const { return id_; }
    TaskKind task = TaskKind::trace_silhouette;
    FeatureKind kind = FeatureKind::silhouette;  ///< the feature it traces
    int team = -1;                               ///< team id, -1 when alone
    const Smarticle* mate = nullptr;             ///< its team mate (communicate)
    Criteria criteria;
    [[nodiscard]] const std::vector<SamplePoint>& history() const { return history_; }
    [[nodiscard]] std::uint64_t steps() const { return steps_; }

    field::Evaluator& evaluator() { return ev_; }
    const blackboard::Blackboard& board() const { return board_; }

    /// Starts a path at p (the first sample of the history).
    void start(const SurfacePoint& p);
    /// Continues the path from p without travelling there (tracing the other
    /// way from a seed): reports the current sub-segment first.
    void jump(const SurfacePoint& p);
    /// Sit: its view of the blackboard and the traced lines around a proposal.
    Situation sense(const Proposal& proposal) const;
    /// f_Ag: the action for a proposal in a situation, and why it stops.
    std::pair<Action, Termination> decide(const Situation& sit, const Proposal& proposal) const;
    /// move: appends the sample, reporting the sub-segment of the voxel it left.
    void move(const SurfacePoint& p);
    /// stop: reports what is left of the path.
    void stop();
    /// identify feature point: a point the manager may turn into a task.
    void identify(const blackboard::FeaturePoint& p) { identified_.push_back(p); }
    /// communicate: the team mate's last position (nullopt when alone).
    std::optional<glm::dvec3> mate_position() const;

    // The outbox, committed by the manager.
    std::vector<SegmentReport> take_reports() { return std::move(reports_); }
    std::vector<blackboard::FeaturePoint> take_identified() { return std::move(identified_); }

private:
    void report_segment(std::size_t begin, std::size_t end);
    /// A history sample of p: its value, gradient and curvature (§4.3.6).
    SamplePoint record(const SurfacePoint& p);

    std::uint64_t id_;
    const blackboard::Blackboard& board_;
    const TracedIndex& traced_;
    field::Evaluator& ev_;
    std::vector<SamplePoint> history_;
    std::size_t segment_begin_ = 0;
    VoxelKey segment_voxel_;
    double travelled_ = 0.0;
    std::uint64_t steps_ = 0;
    std::vector<SegmentReport> reports_;
    std::vector<blackboard::FeaturePoint> identified_;
    // The fine spatial grid of its own path (§2.4.1): history indices by cell.
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> own_cells_;
    std::uint64_t own_cell(const glm::dvec3& p, int di = 0, int dj = 0, int dk = 0) const;
    void index_own(std::size_t i);
};

}  // namespace smarticles::agents
