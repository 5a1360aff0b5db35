#pragma once
// A smarticle: an agent Ag = (Sit, Act, Dat, f_Ag) (§2.6.1, §4.3).
//   Sit  what it sees: its voxel on the blackboard, the committed traced
//        lines near it, its team mate (§4.3.3) — see Situation
//   Act  move, stop, report, communicate, identify feature point (§4.3.5)
//   Dat  task, team, history of every sample on its path, behaviour (§4.3.6)
//   f_Ag the decision function: termination criteria checked before each
//        move (§4.3.7) — see Smarticle::decide
//
// Threading: a smarticle runs inside one TBB task with the evaluator it is
// bound to. What it reports (path sub-segments when its path leaves a voxel,
// feature points it identifies) it writes into the voxels' inboxes while it
// runs, under their shards' locks, and it enters and leaves voxels
// (smarticles_present). What it decides on it reads only from what the
// manager committed before the iteration: the voxels' committed data and
// the traced lines, which do not change while it runs. Every inbox entry
// carries an order key (task, member, sequence), so that the manager's
// commit puts the inboxes in one order whatever the threads did
// (docs/architecture.md).

#include "agents/surface_probe.hpp"
#include "blackboard/blackboard.hpp"
#include "blackboard/feature.hpp"
#include "field/box.hpp"

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace smarticles::agents {

using blackboard::FeatureKind;
using blackboard::SamplePoint;
using blackboard::VoxelKey;

using blackboard::LineParts;
/// The parts a line's point lies on.
[[nodiscard]] inline LineParts line_parts(const SurfacePoint& p) { return {p.part, p.other_part.value_or(p.part)}; }

/// Which traced points count for a query by the parts of the surface they
/// lie on: those on the query's part within the query's radius, the others
/// only within `other_radius`. The silhouettes of two balls running side
/// by side closer than a voxel are two lines, not one traced twice, and so
/// are the creases of two pairs of balls; two lines of different parts
/// that coincide (faces of two operands that touch) are still one.
/// Another task of the iteration on a line of the same kind: its seed and,
/// when known, the parts the seed lies on.
struct Rival {
    glm::dvec3 seed{0.0};
    std::optional<LineParts> parts = std::nullopt;
};

struct OnPart {
    std::uint64_t part = 0;
    double other_radius = 0.0;
    /// A second part the points must lie on too (a crease candidate's two).
    std::optional<std::uint64_t> also = std::nullopt;
    [[nodiscard]] bool matches(const LineParts& p) const { return p.has(part) && (!also || p.has(*also)); }
    /// The query for a candidate on `parts`.
    [[nodiscard]] static OnPart on(const LineParts& parts, double other_radius) {
        return {parts.part, other_radius, parts.other != parts.part ? std::optional(parts.other) : std::nullopt};
    }
};

/// A fine spatial grid of points on traced lines, by kind (§2.4.1's "fine
/// spatial grid"): to tell whether a feature was traced already.
///
/// The cells over the model's bounds, when given, are an array (a query
/// looks each of its cells up by index); cells beyond them, or all of them
/// where the array would pass `max_cells`, are in a hash map. Either way
/// the same points answer the same queries.
class TracedIndex {
public:
    explicit TracedIndex(double cell = 1.0) : cell_(cell) {}
    /// @param bounds the region held densely (widened by a cell)
    /// @param max_cells the array's size at most (cells of all kinds)
    TracedIndex(double cell, const field::Box& bounds, std::size_t max_cells = std::size_t{1} << 22);
    /// Adds a point of a line with the line's unit tangent there (zero if unknown).
    void add(FeatureKind kind, const glm::dvec3& p, const glm::dvec3& tangent = glm::dvec3(0.0));
    /// Adds a polyline's points with their tangents and, when given (one
    /// per point), the parts they lie on. Points without a part count for
    /// every query. With `end_reach` (an open line), the points within
    /// that length of line of either end remember the end (near()'s
    /// `past_end`).
    void add(FeatureKind kind, const std::vector<glm::dvec3>& points, std::span<const LineParts> parts = {},
             double end_reach = 0.0);
    /// Whether a point of the kind lies within `radius` of p (radius ≤ cell).
    /// With a direction, only points of lines running along it count (within
    /// 30°), so that a line meeting another at a junction is not taken for it.
    /// With `past_end`, a point by an open line's end (add()'s `end_reach`)
    /// counts only when p lies at most that far beyond the end, along the
    /// line's way out there: a line that ended on a crease does not stand
    /// for the arc that comes out again beyond it.
    [[nodiscard]] bool near(FeatureKind kind, const glm::dvec3& p, double radius,
                            const glm::dvec3& direction = glm::dvec3(0.0),
                            const std::optional<OnPart>& on = std::nullopt,
                            double past_end = std::numeric_limits<double>::infinity()) const;
    /// The same with the distance to the segments between a polyline's
    /// points (add(kind, points)), not to its points: a point between two
    /// of a line's points, a step apart, is as near it as it looks. With a
    /// direction, only segments along it (within 30°) count.
    [[nodiscard]] bool near_line(FeatureKind kind, const glm::dvec3& p, double radius,
                                 const glm::dvec3& direction = glm::dvec3(0.0),
                                 const std::optional<OnPart>& on = std::nullopt) const;
    [[nodiscard]] double cell() const { return cell_; }
    [[nodiscard]] bool empty() const { return cells_.empty() && slots_.empty(); }
    /// Whether the cells over the bounds are an array (false: all hashed).
    [[nodiscard]] bool dense() const { return !dense_.empty(); }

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
    struct Entry;
    /// The cell's entries (null: none yet).
    [[nodiscard]] const std::vector<Entry>* find(const Key& k) const;
    std::vector<Entry>& at(const Key& k);
    /// The array index of a cell, or npos beyond the array.
    [[nodiscard]] std::size_t dense_index(const Key& k) const;
    static constexpr std::uint32_t kNoEnd = 0xffffffffu;
    struct Entry {
        glm::dvec3 position, tangent;
        glm::dvec3 next;  ///< the polyline's next point (position itself at its end or for a single point)
        LineParts parts;
        bool has_parts = false;
        /// The open line's ends it lies by (ends_; kNoEnd: none), first and last.
        std::uint32_t ends[2] = {kNoEnd, kNoEnd};
    };
    /// An open line's end and its unit way out (away from the line).
    struct End {
        glm::dvec3 position, out;
    };
    [[nodiscard]] bool past(const Entry& e, const glm::dvec3& p, double past_end) const;
    /// Whether an entry of the kind in the cells within `reach` of p is
    /// within `radius` by `distance(entry)`, runs along `direction` and
    /// counts by `on`.
    template <class Distance>
    bool any_within(FeatureKind kind, const glm::dvec3& p, double radius, double reach, const glm::dvec3& direction,
                    const std::optional<OnPart>& on, double past_end, Distance distance) const;
    double cell_;
    double longest_ = 0.0;  ///< the longest segment added
    std::unordered_map<Key, std::vector<Entry>, KeyHash> cells_;  ///< beyond the array
    std::int64_t lo_[3] = {0, 0, 0};    ///< the array's first cell
    std::int64_t dims_[3] = {0, 0, 0};  ///< ... and its cells along each axis (per kind)
    std::vector<std::uint32_t> dense_;  ///< 1 + the cell's slot, 0 for none
    std::vector<std::vector<Entry>> slots_;
    std::vector<End> ends_;
};

enum class Action : std::uint8_t { move, stop, report, communicate, identify_feature };
std::string_view to_string(Action a);
inline constexpr std::size_t kActions = 5;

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
    reached_sampled,  ///< entered a voxel that paths sampled before (exploration)
    met_task,       ///< reached the stretch of another task of its iteration (Criteria::rivals)
    done,           ///< the behaviour's own goal reached (a length walked, a target)
};
std::string_view to_string(Termination t);

/// Sit: what a smarticle sees before it decides (§4.3.3).
struct Situation {
    // Its voxel on the blackboard, as committed before the iteration.
    VoxelKey voxel;
    bool voxel_known = false;       ///< the voxel is on the blackboard
    bool left_voxel = false;        ///< the proposal lies in another voxel than the path's current one
    std::uint64_t voxel_samples = 0;
    double voxel_priority = 0.0;    ///< Φ
    // The committed traced lines and its own path.
    bool traced_nearby = false;     ///< a committed line of its kind is near the proposal
    bool own_start_nearby = false;  ///< the proposal came back to the path's start
    bool nearing_start = false;     ///< ... and is still closing in on it (closer than the last step, not yet close)
    bool own_path_nearby = false;   ///< the proposal runs into the path's own earlier steps
    bool rival_ahead = false;       ///< the proposal is nearer another task's seed ahead than its own seed
    double travelled = 0.0;         ///< path length so far
    // Its team.
    std::size_t mates = 0;          ///< team mates
    bool mates_informed = true;     ///< the mates know its proposed position (communicated)
    // What it noticed and has not yet identified.
    std::size_t noticed = 0;
};

/// A proposed move, as a behaviour computed it.
struct Proposal {
    SurfacePoint point;               ///< where the member moves
    SurfacePoint line_point;          ///< the point the line records (the leader's proposal)
    bool converged = true;            ///< the correctors held the feature
    bool crease = false;              ///< the step crossed a discontinuity
    Termination ended = Termination::none;  ///< why the feature is lost, when settle() says so
};

/// A decision of f_Ag: the action and why.
struct Decision {
    Action action = Action::move;
    Termination stop = Termination::none;  ///< for Action::stop
    std::string_view reason;               ///< a fixed text, for logs and tests
};

/// Termination criteria of a task (§4.3.7, §5.4.4).
struct Criteria {
    std::size_t max_steps = 4000;
    double loop_radius = 0.0;     ///< closes a loop when back within this of the start
    double min_loop_length = 0.0; ///< ... after travelling at least this far
    double traced_radius = 0.0;   ///< stops within this of a committed line of its kind (0: never)
    /// With a value: a committed line of another part than the line
    /// point's (SurfacePoint::part) stops it only within this.
    std::optional<double> traced_other_part_radius;
    bool stop_in_sampled = false; ///< stops on entering a voxel that paths sampled before
    /// Each stretch traced once: the seeds of the iteration's other tasks
    /// that trace this kind (null: none). A path stops where it is nearer
    /// one of them, lying ahead of it (within 30° of its heading), than its
    /// own seed: two tasks on one line meet half-way, and each traces up to
    /// the other's stretch (the seeds' Voronoi cells along the line). A
    /// seed whose parts are known counts only where the path's line point
    /// lies on one of them: a neighbouring ball's silhouette task does not
    /// take this ball's arc that it will never trace.
    const std::vector<Rival>* rivals = nullptr;
    glm::dvec3 own_seed{0.0};
    /// How much nearer its own seed a point must be to stay its own: no
    /// point of either path lies this close to the half-way mark (so two
    /// stretches never share a point there).
    double rival_margin = 0.0;
    field::Box bounds;            ///< stops outside these
};

/// What a smarticle did: decisions by action, steps, voxels it wrote to.
struct SmarticleLog {
    std::array<std::uint64_t, kActions> actions{};
    std::uint64_t steps = 0;
    std::vector<VoxelKey> touched;   ///< voxels whose inbox it wrote to (may repeat)
    std::vector<Decision>* trace = nullptr;  ///< every decision, when set (tests, debugging)
};

class Smarticle {
public:
    Smarticle(std::uint64_t id, blackboard::Blackboard& board, const TracedIndex& traced,
              field::Evaluator& evaluator);
    /// A smarticle for the free pool: it gets its evaluator with each task (assign).
    Smarticle(std::uint64_t id, blackboard::Blackboard& board, const TracedIndex& traced);

    // Dat
    std::uint64_t id() const { return id_; }
    FeatureKind kind = FeatureKind::silhouette;  ///< the feature it traces
    Criteria criteria;
    [[nodiscard]] const std::vector<SamplePoint>& history() const { return history_; }
    [[nodiscard]] std::uint64_t steps() const { return log_.steps; }
    [[nodiscard]] const SmarticleLog& log() const { return log_; }
    SmarticleLog& log() { return log_; }
    /// Needs curvature in its samples (mean and Gaussian curvature, §4.3.6).
    bool sample_curvature = true;

    field::Evaluator& evaluator() { return *ev_; }
    const blackboard::Blackboard& board() const { return board_; }

    /// A new task for a smarticle from the free pool: its evaluator, its
    /// team (mates, itself included, in member order) and its order key.
    void assign(field::Evaluator& evaluator, std::uint64_t task, std::uint32_t member);
    /// Its team mates (itself excluded).
    void set_team(std::vector<const Smarticle*> mates) { mates_ = std::move(mates); }
    [[nodiscard]] std::size_t mates() const { return mates_.size(); }

    /// Starts a path at p (the first sample of the history); enters its voxel.
    void start(const SurfacePoint& p);
    /// Continues the path from p without travelling there (tracing the other
    /// way from a seed): reports the current sub-segment first.
    void jump(const SurfacePoint& p);

    /// A feature point it perceived (sense); it identifies it when it decides to.
    void notice(const blackboard::FeaturePoint& p) { noticed_.push_back(p); }
    [[nodiscard]] std::size_t noticed() const { return noticed_.size(); }
    /// What it noticed and has not identified yet.
    [[nodiscard]] const std::vector<blackboard::FeaturePoint>& noticed_points() const { return noticed_; }

    /// Sit: its view of the blackboard, the traced lines and its team around a proposal.
    Situation sense(const Proposal& proposal) const;
    /// f_Ag: the next action for a proposal in a situation, and why.
    Decision decide(const Situation& sit, const Proposal& proposal) const;
    /// Carries out a decision (move, report, communicate, identify); for
    /// stop, reports what is left of the path and leaves its voxel. Updates
    /// `sit` to what the action changed.
    void act(const Decision& d, const Proposal& proposal, Situation& sit);
    /// stop: reports what is left of the path and leaves its voxel.
    void stop();

    /// communicate: the position it last told its team (its last sample when
    /// it did not tell one since).
    [[nodiscard]] std::optional<glm::dvec3> told_position() const;
    /// communicate: a team mate's told position (nullopt when alone).
    std::optional<glm::dvec3> mate_position(std::size_t mate = 0) const;

private:
    void report_segment(std::size_t begin, std::size_t end);
    void enter(const VoxelKey& k, int delta);
    /// A history sample of p: its value, gradient and curvature (§4.3.6).
    SamplePoint record(const SurfacePoint& p);
    std::uint64_t next_order() { return order_base_ | sequence_++; }

    std::uint64_t id_;
    blackboard::Blackboard& board_;
    const TracedIndex& traced_;
    field::Evaluator* ev_;
    std::vector<const Smarticle*> mates_;
    std::uint64_t order_base_ = 0;
    std::uint64_t sequence_ = 0;
    std::vector<SamplePoint> history_;
    std::size_t segment_begin_ = 0;
    std::size_t turned_at_ = 0;  ///< history index of the start after the turn (0 before it)
    VoxelKey segment_voxel_;
    bool in_voxel_ = false;
    double travelled_ = 0.0;
    std::optional<glm::dvec3> told_;
    std::vector<blackboard::FeaturePoint> noticed_;
    SmarticleLog log_;
    // The fine spatial grid of its own path (§2.4.1): history indices by cell.
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> own_cells_;
    std::uint64_t own_cell(const glm::dvec3& p, int di = 0, int dj = 0, int dk = 0) const;
    /// Whether the proposal's line point lies nearer another task's seed,
    /// ahead of its heading, than its own seed (Criteria::rivals).
    bool rival_ahead(const Proposal& proposal) const;
    void index_own(std::size_t i);
};

/// The order key of an inbox entry: task, member, then the smarticle's own
/// sequence (at most 2^20 entries a task member).
constexpr std::uint64_t inbox_order(std::uint64_t task, std::uint32_t member) {
    return (task << 24) | (static_cast<std::uint64_t>(member & 0xfu) << 20);
}

}  // namespace smarticles::agents
