#pragma once
// The manager (§3): initialises the blackboard (rough polygonisation and
// the polygon-processing team, §3.6.4), turns the rough feature points into
// a prioritised task list (§3.5.3's default order: silhouettes, then
// creases, then curvature lines, then under-sampled voxels), hands
// smarticles and teams from a free-smarticle pool (§3.4) to behaviours it
// knows by name (agents/behaviour.hpp), skips features already traced,
// commits what the smarticles wrote into the blackboard, updates the
// priorities from it, and finally removes hidden lines.
//
// Scheduling and determinism (docs/architecture.md): the work runs in
// system iterations. Each iteration takes a batch of tasks chosen from what
// was committed before it and runs every smarticle (or team) of the batch
// as its own oneTBB task, each with its own evaluator; the smarticles write
// their reports into the voxels' inboxes as they go and decide only on
// committed state; then the manager commits the inboxes in key order. The
// batch is chosen without regard to the thread count, so the output is the
// same for any number of threads.

#include "agents/behaviour.hpp"
#include "agents/smarticle.hpp"
#include "engine/illustration.hpp"
#include "blackboard/blackboard.hpp"
#include "blackboard/feature.hpp"
#include "field/field.hpp"
#include "field/model.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles::engine {

/// A task the host asks for: a registered behaviour started at a point.
struct UserTask {
    std::string behaviour;
    glm::dvec3 seed{0.0};
};

/// @brief How a run is done. The defaults are the CLI's.
struct EngineOptions {
    int resolution = 20;           ///< blackboard voxels along the longest axis (--res)
    int lod = 5;                   ///< level of detail 1–10 (--lod): the step is 2.5 voxels / lod
    std::uint64_t seed = 1;        ///< --seed
    double crease_angle_deg = 30.0;
    std::size_t batch = 128;       ///< tasks per system iteration
    std::size_t max_tasks = 20000; ///< budget: tasks over the whole run
    bool explore = true;           ///< explore under-sampled voxels after the outlines
    /// Exploration's budget: a fraction of what the run spent on everything
    /// else; each batch of explorers is as large as what is left of it pays
    /// for (at least one explorer), so that a model with nothing left to
    /// find pays little.
    double explore_budget = 0.25;
    /// Exploration also ends where this many batches of explorers in a row
    /// noticed nothing to trace (0: only the budget ends it).
    std::size_t explore_barren_batches = 2;
    /// Tasks of an iteration that trace one kind share its lines: each stops
    /// where it reaches another's stretch, so every stretch is traced once
    /// (false: each traces its feature until it loops or ends).
    bool share_lines = true;
    /// Silhouette candidates from the skeletons of primitives thinner than a
    /// few voxels, which the rough polygonisation may miss (automatic mode).
    bool primitive_seeds = true;
    /// Crease candidates where the operands of unions, intersections and
    /// differences meet in less than a few voxels (a band, a window, a pin),
    /// which the rough polygonisation may miss (automatic mode).
    bool crease_seeds = true;
    int neighbourhood = 3;         ///< n of the priority neighbourhood (§3.3)
    /// The behaviours the run may schedule (null: the built-in ones). The
    /// automatic run needs "silhouette", "crease", "curvature" and
    /// "explore"; a missing one is not scheduled.
    const agents::BehaviourRegistry* behaviours = nullptr;
    /// The host's own tasks, scheduled with the others by their behaviour's rank.
    std::vector<UserTask> tasks;
    /// Follow the rough features and explore (automatic mode, §3.3); false:
    /// run only `tasks`.
    bool automatic = true;
    /// Keep every smarticle's decisions (RunResult::decisions); for tests.
    bool record_decisions = false;
    /// Budget: field evaluations of the run (0: none). A run over budget
    /// stops at the next check (between system iterations and stages) and
    /// returns what it traced, marked partial.
    std::uint64_t max_evals = 0;
    /// Budget: wall-clock seconds (0: none); as max_evals.
    double time_limit = 0.0;
    /// Set by the host (another thread, a signal handler) to stop the run
    /// gracefully; as max_evals. May be null.
    const std::atomic<bool>* stop = nullptr;
    /// Called with (fraction done, stage) from the manager's thread, with
    /// fractions that never decrease; returning false stops the run as
    /// `stop` does.
    std::function<bool(double, const std::string&)> progress;
    /// Called from the manager's thread for every traced line as it is
    /// committed (before line ends are linked); returning false stops the
    /// run as `stop` does.
    std::function<bool(const blackboard::FeatureLine&)> on_line;
    /// Strokes, stipples and colour accents to lay once the outlines are
    /// traced (empty: outlines only).
    IllustrationOptions illustration;
};

/// A line of the result with its per-point visibility (SPEC §5.1).
struct OutputLine {
    blackboard::FeatureLine line;
    std::vector<bool> visible;
};

/// The stages of a run, in the order they run; tracing and exploration
/// alternate in the system iterations.
enum class RunStage : std::uint8_t { polygonise, polygon_processing, tracing, exploration, visibility, illustration };
inline constexpr std::size_t kRunStages = 6;
/// The stage's name in features.json's `stats.stages`.
std::string_view to_string(RunStage s);

/// What one stage cost.
struct StageStats {
    std::uint64_t field_evals = 0;
    double seconds = 0.0;
};

struct RunStats {
    std::uint64_t field_evals = 0;
    double wall_seconds = 0.0;
    int threads = 1;
    std::uint64_t seed = 1;
    std::uint64_t smarticles = 0;  ///< distinct smarticles the pool created
    std::uint64_t steps = 0;       ///< smarticle steps
    std::size_t voxels = 0;
    std::size_t tasks = 0;         ///< tasks run
    std::size_t iterations = 0;    ///< system iterations
    /// Decisions taken, by action (agents::Action: move, stop, report,
    /// communicate, identify feature point).
    std::array<std::uint64_t, agents::kActions> actions{};
    /// Points on the paths of every line-tracing task (before overlaps with
    /// lines traced earlier are cut away); points_kept: the points of the
    /// traced lines the run returns. Their ratio is the tracing's waste.
    std::uint64_t points_traced = 0;
    std::uint64_t points_kept = 0;
    /// Evaluations and seconds by stage (RunStage); they add up to the run's.
    std::array<StageStats, kRunStages> stages{};
    [[nodiscard]] const StageStats& stage(RunStage s) const { return stages[static_cast<std::size_t>(s)]; }
};

/// A task as it ran: which behaviour, from where, its first candidate's
/// priority when it was chosen, and what became of it.
struct TaskRecord {
    std::string behaviour;
    glm::dvec3 seed{0.0};
    double priority = 0.0;        ///< Φ of its seed's voxel when the task was chosen
    double first_priority = 0.0;  ///< ... when its candidate was first listed
    std::size_t iteration = 0;
    std::size_t points = 0;  ///< points of its path's line (0: nothing found)
    std::size_t kept = 0;    ///< ... of them kept in the traced lines (not traced before)
    std::uint64_t field_evals = 0;  ///< evaluations its team spent
    agents::Termination forward = agents::Termination::none, backward = agents::Termination::none;
};

struct RunResult {
    std::vector<OutputLine> lines;  ///< rough lines first, then traced ones
    std::vector<blackboard::Stroke> strokes;  ///< the illustration's strokes, with visibility
    std::vector<blackboard::ShadedTriangle> shading;  ///< colour accents, in painter's order
    RunStats stats;
    /// The run stopped before it was done (budget, `stop`, or the progress
    /// callback); `lines` hold what was traced until then, with visibility.
    bool partial = false;
    std::string stop_reason;  ///< why, when partial: "max_evals", "time_limit", "stopped"
    std::vector<TaskRecord> tasks;  ///< every task, in the order they were chosen
    /// Every decision of every smarticle, task by task (with record_decisions).
    std::vector<std::vector<agents::Decision>> decisions;
};

/// @brief Runs the smarticle system on a model (automatic mode, §3.3: trace
/// all identified outlines).
/// @throw std::invalid_argument for options out of range
RunResult run(const field::Model& model, const field::Field& field, const EngineOptions& options = {});

}  // namespace smarticles::engine
