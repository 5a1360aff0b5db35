#include "engine/manager.hpp"

#include "agents/contour_tracer.hpp"
#include "agents/polygon_processor.hpp"
#include "blackboard/polygoniser.hpp"
#include "blackboard/priority.hpp"
#include "engine/batch.hpp"
#include "engine/commit.hpp"
#include "engine/crease_seeds.hpp"
#include "engine/line_linking.hpp"
#include "engine/pool.hpp"
#include "engine/primitive_seeds.hpp"
#include "engine/task_list.hpp"
#include "engine/visibility.hpp"

#include <spdlog/spdlog.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <stdexcept>

namespace smarticles::engine {

using agents::BehaviourInfo;
using blackboard::Blackboard;
using blackboard::FeatureKind;
using blackboard::FeatureLine;
using blackboard::VoxelKey;

namespace {

using clock = std::chrono::steady_clock;
double since(clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); }

/// What one task gave back.
struct TaskResult {
    agents::TraceOutcome outcome;
    std::vector<VoxelKey> touched;
    std::uint64_t steps = 0;
    std::uint64_t evals = 0;  ///< field evaluations of the task
    std::array<std::uint64_t, agents::kActions> actions{};
};

/// The tracing settings of a run: the step from the LOD (2.5 voxels / LOD),
/// the termination criteria from the step and the model's size.
agents::TraceSettings trace_settings(const EngineOptions& opt, double voxel, const field::Field& field,
                                     double flat_curvature_scale, double step = 0.0) {
    const double diag = field.bounds().diagonal();
    agents::TraceSettings ts;
    ts.step = step > 0.0 ? step : 2.5 * voxel / opt.lod;
    ts.crease_angle = opt.crease_angle_deg * std::numbers::pi / 180.0;
    ts.precision = 1e-7 * diag;
    ts.zero_tolerance = 1e-7;
    ts.flat_curvature = flat_curvature_scale / diag;  // as polygon processing
    ts.explore_length = 1.5 * voxel;
    ts.seed_reach = std::min(voxel, 5.0 * ts.step);
    ts.criteria.max_steps = static_cast<std::size_t>(40.0 * diag / ts.step) + 100;
    ts.criteria.loop_radius = 1.5 * ts.step;
    ts.criteria.min_loop_length = 4.0 * ts.step;
    ts.criteria.traced_radius = 0.5 * ts.step;
    // Crease points are exact (Newton onto both parts): a crease traced
    // before is the one a team is on within a small part of a step, while
    // the creases of a third part that passes close to it run beside it
    // closer than half a step.
    ts.crease_traced_radius = 0.15 * ts.step;
    ts.silhouette_other_part_radius = 0.15 * ts.step;
    ts.criteria.rival_margin = 0.25 * ts.step;
    ts.criteria.bounds = field.support().inflated(voxel);
    return ts;
}

// One run of the manager (§3). run() is the seed's loop; each step is a
// method, and the mechanisms live in engine/'s other files.
class Manager {
public:
    Manager(const field::Model& model, const field::Field& field, const EngineOptions& opt)
        : model_(model), field_(field), opt_(opt),
          behaviours_(opt.behaviours ? *opt.behaviours : agents::builtin_behaviours()),
          board_(field.bounds(), {64, opt.resolution}), voxel_(board_.voxel_size()),
          traced_(std::max(covered_radius(FeatureKind::silhouette), 2.5 * voxel_ / opt.lod), field.bounds()),
          // Stamps at half the covered radius: fewer places a line did not
          // reach are checked again (on 2 000 balls 0.36 M checks instead of 0.47 M).
          stamps_(field.bounds(), 0.5 * traced_.cell(), traced_.cell()), barren_(voxel_),
          tasks_(voxel_, field.bounds()), pool_(board_, traced_) {
        for (const UserTask& t : opt.tasks) user_behaviours_.push_back(&behaviours_.at(t.behaviour));
    }

    RunResult run() {
        initialise_blackboard();  // §3.6.4: rough polygonisation, polygon processing, priorities
        list_tasks();             // §3.5.3: the prioritised task list
        charge(RunStage::polygon_processing);
        look_ahead();
        while (stats().tasks < opt_.max_tasks && !should_stop()) {  // §3.4: system iterations
            std::vector<Task> batch = choose();
            if (batch.empty()) break;
            std::vector<TaskResult> results = run_batch(batch);
            commit(batch, results);  // §3.6.3, with §3.5's priorities
            progress(0.15 + 0.7 * static_cast<double>(tasks_.done()) /
                                static_cast<double>(std::max<std::size_t>(1, tasks_.size())),
                     "tracing");
            charge(exploring_ ? RunStage::exploration : RunStage::tracing);
        }
        // §2.4.1; two stretches of a line end at most 2.25 steps apart.
        link_end_points(lines_, 3.0 * ts_.step);
        drop_stubs(lines_);
        charge(RunStage::tracing);
        remove_hidden_lines();                    // §6.2.7
        illustrate();                             // chapter 6
        return finish();
    }

private:
    RunStats& stats() { return result_.stats; }

    /// How near a line traced before a task's line stops (and where its
    /// points are cut away as traced twice): criteria.traced_radius, or on
    /// creases crease_traced_radius.
    static double traced_radius(const agents::TraceSettings& ts, FeatureKind k) {
        return k == FeatureKind::crease && ts.crease_traced_radius > 0.0 ? ts.crease_traced_radius
                                                                         : ts.criteria.traced_radius;
    }

    /// How near a line of another part traced before a task's line stops
    /// (and is cut away), when parts are told apart: on silhouettes.
    static std::optional<double> other_part_radius(const agents::TraceSettings& ts, FeatureKind k) {
        if (k != FeatureKind::silhouette || ts.silhouette_other_part_radius <= 0.0) return std::nullopt;
        return ts.silhouette_other_part_radius;
    }

    /// A candidate is covered when a traced line of its kind passes this
    /// close: rough creases are bisected onto the discontinuity, rough
    /// silhouettes and curvature points are interpolated along mesh edges.
    /// (A whole voxel for silhouettes would take one ball's silhouette for
    /// its neighbour's where the two run side by side closer than that: on a
    /// union of 40 balls 3 % of the visible silhouette was never traced. The
    /// parts tell them apart (candidate_other_part_radius). Half a voxel for
    /// every line traced those too, but at --res 80 the locomotive then lost
    /// 5 % of its silhouettes, a long edge no task reached any more.)
    double covered_radius(FeatureKind k) const { return k == FeatureKind::crease ? 0.3 * voxel_ : 1.0 * voxel_; }

    /// ... and a traced line not on the candidate's part (LineParts): a
    /// silhouette of another part, a crease of another pair of parts.
    std::optional<double> candidate_other_part_radius(FeatureKind k) const {
        switch (k) {
        case FeatureKind::silhouette: return 0.15 * voxel_;
        case FeatureKind::crease: return 0.1 * voxel_;
        default: return std::nullopt;
        }
    }

    /// A silhouette point a smarticle identified between two samples of one
    /// part lies on its line within a small part of a step, not a voxel as
    /// a rough point may: a line covers it within three quarters of a step.
    /// (The other arc of the same ball's silhouette, a fifth of a unit away,
    /// covered it within a voxel, and a short arc between two creases was
    /// never traced.)
    double noticed_covered_radius(const blackboard::FeaturePoint& fp) const {
        if (fp.kind == FeatureKind::silhouette && fp.parts) return std::min(0.75 * ts_.step, covered_radius(fp.kind));
        return covered_radius(fp.kind);
    }
    /// ... and only a line of its own part covers it, and not where it lies
    /// more than a quarter of a step beyond the line's open end. (A ball's
    /// silhouette that dips into a neighbour by less than a step comes out
    /// again beyond the crease that ended its line, beside the neighbour's
    /// silhouette, which ends there too: the arc that comes out, between
    /// that crease and the next, is a line of its own, and neither covers
    /// it.)
    std::optional<double> noticed_past_end(FeatureKind k) const {
        if (k != FeatureKind::silhouette) return std::nullopt;
        return 0.25 * ts_.step;
    }
    /// The parts at a candidate's point: a silhouette's, one evaluation; at
    /// a crease point (rough crease points are bisected onto it), the part
    /// there and the other one, which a sample a twentieth of a voxel off
    /// the surface along the first part's normal shows on one side or the
    /// other (outside it for a union, inside for an intersection or a
    /// difference): three evaluations.
    agents::LineParts parts_at(FeatureKind k, const glm::dvec3& p) {
        field::Evaluator& ev = evaluator();
        const field::Sample s = ev.sample(p);
        agents::LineParts parts{s.part, s.part};
        if (k != FeatureKind::crease) return parts;
        const glm::dvec3 n = agents::unit_or_zero(s.gradient);
        for (const double side : {-1.0, 1.0}) {
            const std::uint64_t q = ev.sample(p + side * 0.05 * voxel_ * n).part;
            if (q != s.part) {
                parts.other = q;
                break;
            }
        }
        return parts;
    }

    field::Evaluator& evaluator() {
        auto& ev = evaluators_.local();
        if (!ev) ev = std::make_unique<field::Evaluator>(field_, &evaluations_);
        return *ev;
    }

    // Stopping early (budgets, the host's flag, the callbacks): checked
    // between stages and system iterations; a stopped run skips the tracing
    // still to do but keeps what was traced.
    void stop_for(const char* why) {
        if (result_.partial) return;
        result_.partial = true;
        result_.stop_reason = why;
    }
    void progress(double f, const std::string& stage) {
        shown_ = std::max(shown_, f);
        if (opt_.progress && !opt_.progress(shown_, stage)) stop_for("stopped");
    }
    /// Whether the host's flag asks the run to stop (an interrupt); from any thread.
    bool interrupted() const { return opt_.stop && opt_.stop->load(std::memory_order_relaxed); }
    /// Why the run should stop now (nullptr: it should not); from any thread.
    const char* stop_requested() const {
        if (interrupted()) return "stopped";
        if (opt_.max_evals > 0 && evaluations_.total() >= opt_.max_evals) return "max_evals";
        if (opt_.time_limit > 0.0 && since(t0_) >= opt_.time_limit) return "time_limit";
        return nullptr;
    }
    bool should_stop() {
        if (const char* why = stop_requested()) stop_for(why);
        return result_.partial;
    }
    /// How many explorers the exploration budget still pays for: what is
    /// left of it over what an explorer has cost so far (before the first,
    /// kExplorerCost); 0 once it is spent.
    std::size_t explorers_affordable() {
        constexpr double kExplorerCost = 64.0;  // evaluations; measured 40–60 on balls and the bundled models
        const std::uint64_t explored = stats().stage(RunStage::exploration).field_evals;
        const double left = opt_.explore_budget * static_cast<double>(evaluations_.total() - explored) -
                            static_cast<double>(explored);
        if (!(left > 0.0)) return 0;
        const double cost = explorers_sent_ > 0 ? static_cast<double>(explored) / static_cast<double>(explorers_sent_)
                                                : kExplorerCost;
        return std::max<std::size_t>(1, static_cast<std::size_t>(left / std::max(cost, 1.0)));
    }
    /// Charges the evaluations and time since the last charge to a stage.
    void charge(RunStage stage) {
        const std::uint64_t evals = evaluations_.total();
        const clock::time_point now = clock::now();
        StageStats& s = stats().stages[static_cast<std::size_t>(stage)];
        s.field_evals += evals - charged_evals_;
        s.seconds += std::chrono::duration<double>(now - charged_at_).count();
        charged_evals_ = evals;
        charged_at_ = now;
    }
    double stage_time() {
        const double s = since(stage_start_);
        stage_start_ = clock::now();
        return s;
    }

    void initialise_blackboard() {
        progress(0.0, "polygonising");
        blackboard::PolygoniserOptions po;
        po.counter = &evaluations_;
        po.stop = [this] { return stop_requested() != nullptr; };
        blackboard::polygonise(field_, board_, po);
        charge(RunStage::polygonise);
        spdlog::debug("manager: polygonised in {:.3f} s, {} field evaluations", stage_time(), evaluations_.total());
        // The rough mesh is made: its BVH is built beside the polygon
        // processing, which leaves a thread idle at times (it reads the
        // voxels' triangles, which nothing changes from now on).
        occluder_build_.run([this] { occluders_ = mesh_occluders(board_, field_.embree_config()); });
        ts_ = trace_settings(opt_, voxel_, field_, agents::PolygonProcessingOptions{}.flat_curvature_scale);
        if (should_stop()) return;  // stopped while polygonising: no rough lines, no tracing
        progress(0.1, "polygon processing");
        agents::PolygonProcessingOptions ppo;
        ppo.crease_angle_deg = opt_.crease_angle_deg;
        ppo.counter = &evaluations_;
        ppo.behaviours = &behaviours_;
        ppo.stop = [this] { return result_.partial || stop_requested() != nullptr; };
        rough_ = agents::process_polygons(field_, board_, model_.camera, ppo);
        keys_ = board_.keys();
        // ψᵈ: the local level of detail, normalised (every voxel the run's LOD).
        tbb::parallel_for(std::size_t{0}, keys_.size(), [&](std::size_t i) {
            board_.update_existing(keys_[i], [&](blackboard::Voxel& v) { v.lod = opt_.lod / 10.0; });
        });
        blackboard::update_priorities(board_, keys_, opt_.neighbourhood);
        spdlog::debug("manager: {} voxels, {} rough lines in {:.3f} s, {} field evaluations", keys_.size(),
                      rough_.lines.size(), stage_time(), evaluations_.total());
    }

    // The host's tasks and, in automatic mode, every rough point with the
    // behaviour that traces its kind.
    void list_tasks() {
        for (std::size_t i = 0; i < opt_.tasks.size(); ++i) tasks_.add(*user_behaviours_[i], opt_.tasks[i].seed);
        if (opt_.automatic)
            for (const FeatureLine& l : rough_.lines)
                if (const BehaviourInfo* b = behaviours_.tracer_for(l.kind))
                    for (const glm::dvec3& p : l.points) tasks_.add(*b, p);
        // Primitives too thin for the voxels: seeds from their skeletons.
        if (opt_.automatic && opt_.primitive_seeds)
            if (const BehaviourInfo* b = behaviours_.tracer_for(FeatureKind::silhouette)) {
                PrimitiveSeedRules rules;
                rules.voxel = voxel_;
                rules.min_scale = ts_.step / 16.0;  // settings_for's finest step is ts_.step / 8
                const PrimitiveSeeds seeds =
                    primitive_seeds(field_, model_.camera, [this]() -> field::Evaluator& { return evaluator(); }, rules);
                add_small_feature_seeds(*b, seeds.points, seeds.scales);
                spdlog::debug("manager: {} seeds from {} small primitives", seeds.points.size(), seeds.primitives);
            }
        // Creases where operands meet in less than the voxels resolve.
        if (opt_.automatic && opt_.crease_seeds)
            if (const BehaviourInfo* b = behaviours_.tracer_for(FeatureKind::crease)) {
                CreaseSeedRules rules;
                rules.voxel = voxel_;
                rules.crease_angle = ts_.crease_angle;
                rules.min_scale = ts_.step / 16.0;  // settings_for's finest step is ts_.step / 8
                const CreaseSeeds seeds =
                    crease_seeds(field_, [this]() -> field::Evaluator& { return evaluator(); }, rules);
                add_small_feature_seeds(*b, seeds.points, seeds.scales);
                spdlog::debug("manager: {} crease seeds from {} operand pairs", seeds.points.size(), seeds.pairs);
            }
        explorer_ = opt_.automatic && opt_.explore ? behaviours_.find("explore") : nullptr;
        explored_.assign(keys_.size(), 0);
        for (std::size_t i = 0; i < keys_.size(); ++i) key_index_[keys_[i]] = i;
    }

    // Seeds on features smaller than the voxels, each with its feature's
    // size; the rough candidates around each (and the points identified
    // there later) lie on the same small feature and take its step too.
    void add_small_feature_seeds(const BehaviourInfo& b, const std::vector<glm::dvec3>& points,
                                 const std::vector<double>& scales) {
        std::vector<const BehaviourInfo*> tracers;
        for (const FeatureKind k : {FeatureKind::silhouette, FeatureKind::crease, FeatureKind::curvature})
            if (const BehaviourInfo* t = behaviours_.tracer_for(k)) tracers.push_back(t);
        std::vector<double> radii(points.size());
        for (std::size_t q = 0; q < points.size(); ++q) radii[q] = std::min(voxel_, 10.0 * scales[q]);
        tasks_.add_small_features(tracers, b, points, radii, scales);
    }

    // The next batch from the task list; when no outline is left, explorers
    // where the priorities point: the under-sampled voxels with the highest
    // Φ, each voxel once. Every task gets its team from the free pool.
    std::vector<Task> choose() {
        const auto t = clock::now();
        tasks_.refresh(board_);
        // Tasks of a batch share their lines (share_lines): each gets at
        // least six steps of its line.
        const BatchRules rules{opt_.batch, 16, 4.0 * voxel_, std::max(voxel_, 6.0 * ts_.step),
                               [this](FeatureKind k) { return covered_radius(k); },
                               [this](FeatureKind k) { return candidate_other_part_radius(k); },
                               [this](FeatureKind k, const glm::dvec3& p) { return parts_at(k, p); },
                               &stamps_, stats().iterations + 1,
                               [this](FeatureKind k) { return noticed_past_end(k); }};
        const std::size_t left = opt_.max_tasks - stats().tasks;
        std::vector<Task> batch = choose_batch(tasks_, traced_, rules, left);
        const std::size_t affordable = batch.empty() && explorer_ && !exploration_barren() ? explorers_affordable() : 0;
        exploring_ = affordable > 0;
        if (exploring_)
            for (const VoxelKey& k : under_sampled(board_, keys_, explored_, std::min({opt_.batch, left, affordable}))) {
                ++explorers_sent_;
                explored_[key_index_.at(k)] = 1;
                board_.read(k, [&](const blackboard::Voxel& v) {
                    batch.push_back({explorer_, v.vertices.front().position, v.priority.phi, v.priority.phi, 0, 0.0, std::nullopt, nullptr, {}});
                });
            }
        for (std::size_t i = 0; i < batch.size(); ++i) {
            batch[i].number = stats().tasks + i;
            batch[i].settings = &settings_for(batch[i]);
            for (std::size_t m = 0; m < batch[i].behaviour->team_size; ++m) batch[i].members.push_back(pool_.acquire());
        }
        choose_s_ += since(t);
        return batch;
    }

    // Every team of the batch is a TBB task running the smarticle's loop.
    std::vector<TaskResult> run_batch(std::vector<Task>& batch) {
        const auto t0 = clock::now();
        std::vector<TaskResult> results(batch.size());
        // Each stretch traced once: the line-tracing tasks of a kind share
        // their line between them (Criteria::rivals).
        // Where parts tell lines apart (silhouettes, creases), each seed's
        // parts (one evaluation for a silhouette, three for a crease, where
        // the candidate did not know them already), found in parallel.
        for (auto& seeds : rivals_) seeds.clear();
        if (opt_.share_lines) {
            tbb::parallel_for(std::size_t{0}, batch.size(), [&](std::size_t i) {
                Task& t = batch[i];
                const FeatureKind k = t.behaviour->kind;
                if (t.behaviour->keeps_line && !t.parts && candidate_other_part_radius(k)) t.parts = parts_at(k, t.seed);
            });
            for (const Task& t : batch)
                if (t.behaviour->keeps_line) rivals_[static_cast<std::size_t>(t.behaviour->kind)].push_back({t.seed, t.parts});
        }
        if (opt_.record_decisions) {
            std::size_t q = decisions_.size();
            for (const Task& t : batch) decisions_.resize(decisions_.size() + t.members.size());
            for (Task& t : batch)
                for (agents::Smarticle* m : t.members) m->log().trace = &decisions_[q++];
        }
        // The tasks have the threads; between batches, the visibility ahead.
        ahead_->pause();
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, batch.size(), 1),
            [&](const tbb::blocked_range<std::size_t>& r) {
                field::Evaluator& ev = evaluator();
                for (std::size_t i = r.begin(); i != r.end(); ++i) results[i] = run_task(batch[i], ev);
            },
            tbb::simple_partitioner());
        ahead_->resume();
        run_s_ += since(t0);
        return results;
    }

    /// The tracing settings of a task: the run's, with a shorter step on a
    /// feature narrower than the step allows (a thin primitive's).
    const agents::TraceSettings& settings_for(const Task& t) {
        const double step = t.scale > 0.0 ? std::max(ts_.step / 8.0, 2.0 * t.scale) : ts_.step;
        if (step >= ts_.step) return ts_;
        auto [it, fresh] = scaled_settings_.try_emplace(step);
        if (fresh)
            it->second = trace_settings(opt_, voxel_, field_, agents::PolygonProcessingOptions{}.flat_curvature_scale, step);
        return it->second;
    }

    TaskResult run_task(Task& t, field::Evaluator& ev) const {
        const agents::TraceSettings& ts = *t.settings;
        const agents::BehaviourContext context{model_.camera, ts, opt_.seed * 0x9e3779b97f4a7c15ull + t.number};
        const std::unique_ptr<agents::Behaviour> behaviour = t.behaviour->make(context);
        for (std::size_t m = 0; m < t.members.size(); ++m) {
            agents::Smarticle& s = *t.members[m];
            s.assign(ev, t.number, static_cast<std::uint32_t>(m));
            s.kind = t.behaviour->kind;
            s.sample_curvature = t.behaviour->samples_curvature;
            s.criteria = ts.criteria;
            s.criteria.traced_radius = traced_radius(ts, s.kind);
            s.criteria.traced_other_part_radius = other_part_radius(ts, s.kind);
            if (opt_.share_lines && t.behaviour->keeps_line) {
                s.criteria.rivals = &rivals_[static_cast<std::size_t>(t.behaviour->kind)];
                s.criteria.own_seed = t.seed;
            }
        }
        agents::Team team(t.members);
        TaskResult out;
        const std::uint64_t evals0 = ev.evaluations();
        out.outcome = agents::run_team(team, *behaviour, t.seed);
        out.evals = ev.evaluations() - evals0;
        for (const agents::Smarticle* s : t.members) {
            out.steps += s->steps();
            out.touched.insert(out.touched.end(), s->log().touched.begin(), s->log().touched.end());
            for (std::size_t a = 0; a < agents::kActions; ++a) out.actions[a] += s->log().actions[a];
        }
        return out;
    }

    // The voxels' inboxes in key order, then the priorities they change,
    // beside the lines, task by task; then the identified points no line
    // covers become tasks. The board's work and the lines' touch nothing of
    // each other's: the lines' serial loop runs while the board's parallel
    // work takes the other threads.
    void commit(const std::vector<Task>& batch, std::vector<TaskResult>& results) {
        const auto t0 = clock::now();
        std::vector<VoxelKey> touched;
        for (const TaskResult& r : results) touched.insert(touched.end(), r.touched.begin(), r.touched.end());
        Committed committed;
        tbb::task_group board_work;
        board_work.run([&] {
            committed = commit_inboxes(board_, std::move(touched));
            changed_ = committed.voxels;
        });
        // Each line's points against the lines committed before the batch,
        // in parallel; in task order, only against the batch's own lines
        // committed before it, where they come near (new_parts asks both
        // as one: a point runs along a line of either).
        std::vector<std::vector<char>> along(batch.size());
        tbb::parallel_for(std::size_t{0}, batch.size(), [&](std::size_t i) {
            const Task& t = batch[i];
            if (!t.behaviour->keeps_line) return;
            const FeatureKind kind = t.behaviour->kind;
            mark_running_along(results[i].outcome, kind, traced_, traced_radius(*t.settings, kind),
                               other_part_radius(*t.settings, kind), along[i]);
        });
        BatchLines own(traced_.cell());
        for (std::size_t i = 0; i < batch.size(); ++i) commit_task(batch[i], results[i], along[i], own);
        add_continuations();
        board_work.wait();
        board_work.run([&] { update_priorities(); });  // §3.5: priorities follow the work
        if (opt_.automatic) {
            std::vector<char> fresh(committed.points.size());
            tbb::parallel_for(std::size_t{0}, committed.points.size(), [&](std::size_t q) {
                const blackboard::FeaturePoint& fp = committed.points[q];
                // A point beside a line of other parts than its own is fresh.
                std::optional<agents::OnPart> on;
                const std::optional<double> past_end = noticed_past_end(fp.kind);
                if (const std::optional<double> other = candidate_other_part_radius(fp.kind); other && fp.parts)
                    on = agents::OnPart::on(*fp.parts, past_end ? 0.0 : *other);
                fresh[q] = !traced_.near(fp.kind, fp.position, noticed_covered_radius(fp), glm::dvec3(0.0), on,
                                         past_end.value_or(std::numeric_limits<double>::infinity())) &&
                           !barren_.near(fp.kind, fp.position, 0.1 * voxel_);
            });
            std::size_t added = 0;
            for (std::size_t q = 0; q < committed.points.size(); ++q)
                if (fresh[q])
                    if (const BehaviourInfo* b = behaviours_.tracer_for(committed.points[q].kind)) {
                        tasks_.add(*b, committed.points[q].position, 0.0, committed.points[q].parts,
                                   noticed_covered_radius(committed.points[q]));
                        ++added;
                    }
            // Explorers go to the most promising voxels no path sampled
            // first: where batches of them in a row (two by default) noticed
            // nothing to trace, the voxels left promise less, and
            // exploration ends. (One such batch is not enough: on a ball with
            // small bumps the batch after a barren one still found bumps'
            // creases.)
            if (exploring_) {
                barren_batches_ = added == 0 ? barren_batches_ + 1 : 0;
                if (exploration_barren())
                    spdlog::debug("manager: exploration ends: {} batches of explorers in a row noticed nothing to trace",
                                  barren_batches_);
            }
        }
        board_work.wait();
        stats().tasks += batch.size();
        ++stats().iterations;
        commit_s_ += since(t0);
    }

    /// The lines a batch has committed so far, and the box of each.
    struct BatchLines {
        explicit BatchLines(double cell) : index(cell) {}
        agents::TracedIndex index;
        std::vector<std::pair<FeatureKind, field::Box>> boxes;
        /// Whether a line of the kind within `reach` of `box` was committed.
        [[nodiscard]] bool near(FeatureKind kind, const field::Box& box, double reach) const {
            const field::Box wide = box.inflated(reach);
            return std::any_of(boxes.begin(), boxes.end(),
                               [&](const auto& b) { return b.first == kind && wide.overlaps(b.second); });
        }
    };

    void commit_task(const Task& t, TaskResult& r, std::vector<char>& along, BatchLines& own) {
        stats().steps += r.steps;
        if (t.behaviour->keeps_line) stats().points_traced += r.outcome.points.size();
        for (std::size_t a = 0; a < agents::kActions; ++a) stats().actions[a] += r.actions[a];
        result_.tasks.push_back({t.behaviour->name, t.seed, t.priority, t.first_priority, stats().iterations,
                                 r.outcome.points.size(), 0, r.evals, r.outcome.forward, r.outcome.backward});
        for (agents::Smarticle* m : t.members) {
            m->log().trace = nullptr;
            pool_.release(m);
        }
        if (!t.behaviour->keeps_line) return;
        // Nothing to follow here: the candidates right around the seed would
        // fail the same way.
        if (r.outcome.points.size() < 2) {
            double around = t.scale > 0.0 ? std::min(t.scale, voxel_) : voxel_;
            // A first snap that landed on a line traced before: the
            // candidates around the seed, as far as the snap went, would
            // land there too.
            if (r.outcome.points.size() == 1)
                around = std::max(around, 1.0 * glm::length(r.outcome.points[0].position - t.seed));
            tasks_.mark_around(t.behaviour, t.seed, around, t.scale);
        }
        if (opt_.automatic) continue_met_ends(t, r.outcome);
        // Against the lines traced so far, at this task's own step: two
        // small features closer than the run's step are both kept.
        std::size_t kept = 0;
        const FeatureKind kind = t.behaviour->kind;
        const double radius = traced_radius(*t.settings, kind);
        field::Box box;
        for (const agents::SurfacePoint& p : r.outcome.points) box.extend(p.position);
        if (own.near(kind, box, radius))
            mark_running_along(r.outcome, kind, own.index, radius, other_part_radius(*t.settings, kind), along);
        for (NewPart& part : new_parts(r.outcome, kind, std::move(along))) {
            kept += part.line.points.size();
            traced_.add(kind, part.line.points, part.surface_parts, part.line.closed ? 0.0 : ts_.step);
            ahead_->add(part.line.points);
            own.index.add(kind, part.line.points, part.surface_parts);
            field::Box b;
            for (const glm::dvec3& p : part.line.points) b.extend(p);
            own.boxes.push_back({kind, b});
            stamps_.stamp(kind, b, stats().iterations + 1);
            if (opt_.on_line && !opt_.on_line(part.line)) stop_for("stopped");
            lines_.push_back(std::move(part.line));
        }
        result_.tasks.back().kept = kept;
        if (kept == 0) barren_.add(t.behaviour->kind, t.seed);
        spdlog::debug("manager: task {} {} from ({:.3f}, {:.3f}, {:.3f}), phi {:.3f}, step {:.3g}: {} points ({} kept), {} evaluations, {}{} / {}",
                      t.number, t.behaviour->name, t.seed.x, t.seed.y, t.seed.z, t.priority, t.settings->step,
                      r.outcome.points.size(), kept, r.evals, r.outcome.closed ? "closed, " : "",
                      agents::to_string(r.outcome.forward), agents::to_string(r.outcome.backward));
    }

    // A path that stopped where another task's stretch begins expects that
    // task's path there. Where it did not come (its seed did not lead onto
    // this line), a candidate a step beyond the end continues the line in a
    // later iteration. Checked after the whole batch is committed.
    void continue_met_ends(const Task& t, const agents::TraceOutcome& o) {
        if (o.points.size() < 2) return;
        const auto& p = o.points;
        const double step = t.settings->step;
        auto end = [&](bool back) {
            const glm::dvec3 e = back ? p.back().position : p.front().position;
            const glm::dvec3 out = agents::unit_or_zero(back ? p[p.size() - 1].position - p[p.size() - 2].position
                                                             : p[0].position - p[1].position);
            met_ends_.push_back({t.behaviour, e, out, step, t.scale});
        };
        if (o.forward == agents::Termination::met_task) end(true);
        if (o.backward == agents::Termination::met_task) end(false);
    }
    void add_continuations() {
        for (const MetEnd& m : met_ends_) {
            const FeatureKind kind = m.behaviour->kind;
            const double reach = std::min(m.step, traced_.cell());
            if (traced_.near(kind, m.end + 2.0 * m.step * m.outward, reach)) continue;  // the other stretch is there
            tasks_.add(*m.behaviour, m.end + m.step * m.outward, m.scale > 0.0 ? std::min(m.scale, 0.25 * m.step) : 0.25 * m.step);
        }
        met_ends_.clear();
    }

    // Every voxel's terms again (each depends on its neighbourhood), then
    // the task list reads them (refresh, at the next choice).
    void update_priorities() {
        const auto t0 = clock::now();
        // The terms are local (maxima over the neighbourhood, §3.3): only
        // the voxels with a changed one within n take new ones.
        if (!changed_.empty())
            blackboard::update_priorities_around(board_, changed_, opt_.neighbourhood, &priority_scratch_);
        priorities_s_ += since(t0);
    }

    void remove_hidden_lines() {
        spdlog::debug("manager: {} tasks in {} iterations, {:.3f} s ({:.3f} choosing, {:.3f} running, {:.3f} "
                      "committing, with {:.3f} of priorities beside it), {} field evaluations",
                      stats().tasks, stats().iterations, stage_time(), choose_s_, run_s_, commit_s_, priorities_s_,
                      evaluations_.total());
        progress(0.85, "hidden lines");
        for (const FeatureLine& l : rough_.lines) result_.lines.push_back({l, {}});
        for (FeatureLine& l : lines_) result_.lines.push_back({std::move(l), {}});
        std::vector<const FeatureLine*> lines;
        for (const OutputLine& l : result_.lines) lines.push_back(&l.line);
        // What was marched ahead is this stage's: its evaluations, and its
        // points are not marched again.
        ahead_->finish();
        std::atomic<std::uint64_t> ahead_evaluations{0};
        const Visibility& visibility = *visibility_;
        std::vector<std::vector<bool>> visible = visible_points(
            visibility, lines, [this]() -> field::Evaluator& { return evaluator(); },
            // Budgets leave the lines traced so far their visibility; only
            // the host's flag (an interrupt) cuts this stage short, and the
            // points not reached are then hidden.
            [this] { return interrupted(); },
            [&](const glm::dvec3& p) -> std::optional<bool> {
                const std::optional<VisibilityAhead::Known> k = ahead_->known(p);
                if (!k) return std::nullopt;
                ahead_evaluations.fetch_add(k->evaluations, std::memory_order_relaxed);
                return k->visible;
            });
        evaluations_.add(ahead_evaluations.load());
        should_stop();
        for (std::size_t i = 0; i < result_.lines.size(); ++i) result_.lines[i].visible = std::move(visible[i]);
        // Where a traced line goes behind the surface, its visible run ends
        // where it does (to a thirty-second of a step), not at its last
        // visible point, up to a step short.
        std::vector<FeatureLine*> traced;
        std::vector<std::vector<bool>*> flags;
        for (OutputLine& l : result_.lines)
            if (l.line.stage == blackboard::Stage::traced) {
                traced.push_back(&l.line);
                flags.push_back(&l.visible);
            }
        RefineStats how;
        const std::size_t changes = refine_visibility_changes(
            visibility, model_.camera, traced, flags, [this]() -> field::Evaluator& { return evaluator(); },
            [this](field::Evaluator& ev, FeatureKind k, const glm::dvec3& x, const glm::dvec3& along, double reach) {
                return snap_to_feature(ev, k, x, along, reach);
            },
            5, [this] { return interrupted(); }, &how);
        should_stop();
        for (const FeatureLine* l : traced) stats().points_kept += l->points.size();
        spdlog::debug("manager: visibility of {} lines in {:.3f} s ({} points marched ahead, {} of them while tracing, "
                      "{} evaluations of them in the lines; {} points where it changes: {} where an outline crosses, {} by bisection)",
                      lines.size(), stage_time(), ahead_->marched(), ahead_->marched_before_finish(),
                      ahead_evaluations.load(), changes, how.from_outlines, how.by_bisection);
    }

    /// A point of a line's chord put onto its feature: a silhouette's or a
    /// curvature line's by the tracer's corrector, a crease's by the
    /// discontinuity between two points either side of the chord (a
    /// quarter of its segment off); none farther than the segment.
    std::optional<glm::dvec3> snap_to_feature(field::Evaluator& ev, FeatureKind k, const glm::dvec3& x,
                                              const glm::dvec3& along, double reach) const {
        std::optional<glm::dvec3> out;
        if (k == FeatureKind::silhouette || k == FeatureKind::curvature) {
            const agents::ContourTracer tracer(
                k == FeatureKind::silhouette ? agents::ZeroSet::silhouette : agents::ZeroSet::mean_curvature,
                model_.camera, ts_);
            if (const auto q = tracer.snap(ev, x, along, nullptr, reach)) out = q->position;
        } else if (k == FeatureKind::crease) {
            const agents::SurfacePoint m = agents::correct_to_surface(ev, x, ts_.surface_steps);
            const glm::dvec3 side = agents::unit_or_zero(glm::cross(along, m.gradient));
            if (glm::dot(side, side) == 0.0) return std::nullopt;
            const double off = 0.25 * reach;
            const agents::SurfacePoint a = agents::correct_to_surface(ev, x + off * side, ts_.surface_steps);
            const agents::SurfacePoint b = agents::correct_to_surface(ev, x - off * side, ts_.surface_steps);
            if (const auto d = agents::locate_crease(ev, a, b, ts_))
                out = d->point.position;
        }
        if (out && !(glm::length(*out - x) <= reach)) out.reset();
        return out;
    }

    /// The threads this run has: its arena's, within the process's limit.
    static int run_threads() {
        return std::min<int>(tbb::this_task_arena::max_concurrency(),
                             static_cast<int>(tbb::global_control::active_value(
                                 tbb::global_control::max_allowed_parallelism)));
    }

    // Hidden lines found while the tracing leaves threads idle: the rough
    // lines now, each traced line as it is committed (VisibilityAhead).
    void look_ahead() {
        visibility_ = std::make_unique<Visibility>(field_, model_.camera, 0.2 * voxel_, &occluders());
        ahead_ = std::make_unique<VisibilityAhead>(*visibility_, field_, run_threads(), [this] { return interrupted(); });
        for (const FeatureLine& l : rough_.lines) ahead_->add(l.points);
        ahead_->resume();
    }

    // The rough mesh's triangles in a BVH, for the visibility test's ray
    // casts (its build begun once the mesh was made).
    const field::TriangleBvh& occluders() {
        occluder_build_.wait();
        return *occluders_;
    }

    // Strokes, stipples and colour accents (§5.4–5.5, chapter 6), once the
    // outlines are traced and their visibility known.
    void illustrate() {
        charge(RunStage::visibility);
        if (opt_.illustration.empty() || result_.partial) return;
        progress(0.9, "illustration");
        std::vector<FeatureLine> traced;
        for (const OutputLine& l : result_.lines)
            if (l.line.stage == blackboard::Stage::traced) traced.push_back(l.line);
        const IllustrationContext context{model_, field_, board_, traced_, behaviours_, pool_, *visibility_, ts_.step,
                                          voxel_, opt_.seed, stats().tasks, opt_.resolution, &evaluations_, traced,
                                          [this]() -> field::Evaluator& { return evaluator(); },
                                          [this] { return should_stop(); }};
        Illustration ill = engine::illustrate(context, opt_.illustration);
        stats().tasks += ill.tasks;
        stats().steps += ill.steps;
        stats().iterations += ill.iterations;
        result_.strokes = std::move(ill.strokes);
        result_.shading = std::move(ill.shading);
        spdlog::debug("manager: {} strokes and {} shaded triangles from {} tasks in {:.3f} s", result_.strokes.size(),
                      result_.shading.size(), ill.tasks, stage_time());
    }

    RunResult finish() {
        evaluators_.clear();  // their counts are in evaluations_ once they are gone
        charge(RunStage::illustration);
        RunStats& s = stats();
        s.field_evals = evaluations_.total();
        s.wall_seconds = since(t0_);
        s.threads = run_threads();
        s.seed = opt_.seed;
        s.smarticles = pool_.created() + rough_roles();
        s.voxels = board_.size();
        result_.decisions = std::move(decisions_);
        progress(1.0, "done");
        return std::move(result_);
    }
    std::size_t rough_roles() const { return behaviours_.polygon_roles().size(); }  // the first team

    const field::Model& model_;
    const field::Field& field_;
    const EngineOptions& opt_;
    const agents::BehaviourRegistry& behaviours_;
    std::vector<const BehaviourInfo*> user_behaviours_;
    const clock::time_point t0_ = clock::now();
    clock::time_point stage_start_ = t0_;
    // This run's own evaluations: every evaluator of the run counts here too.
    field::EvaluationCounter evaluations_;
    RunResult result_;
    double shown_ = 0.0;
    std::uint64_t charged_evals_ = 0;
    clock::time_point charged_at_ = t0_;
    bool exploring_ = false;  // the current batch is exploration
    std::size_t barren_batches_ = 0;  // batches of explorers in a row that noticed nothing to trace
    /// Enough of them (EngineOptions::explore_barren_batches): no more explorers.
    bool exploration_barren() const {
        return opt_.explore_barren_batches > 0 && barren_batches_ >= opt_.explore_barren_batches;
    }
    struct MetEnd {
        const BehaviourInfo* behaviour;
        glm::dvec3 end, outward;
        double step, scale;
    };
    std::vector<MetEnd> met_ends_;  // this batch's path ends at another task's stretch
    std::map<double, agents::TraceSettings> scaled_settings_;  // by step (settings_for)
    std::array<std::vector<agents::Rival>, blackboard::kFeatureKinds> rivals_;  // the batch's seeds by kind

    Blackboard board_;
    double voxel_;
    agents::RoughFeatures rough_;
    std::vector<VoxelKey> keys_;
    agents::TraceSettings ts_;
    agents::TracedIndex traced_;
    LineStamps stamps_;  // where lines were committed, by iteration (BatchRules::stamps)
    /// The seeds of line-tracing tasks that kept no point: a point identified
    /// there again is not a task again (a crease end noticed by each of the
    /// tasks it starts would start them without end).
    agents::TracedIndex barren_;
    TaskList tasks_;
    SmarticlePool pool_;
    const BehaviourInfo* explorer_ = nullptr;
    std::vector<char> explored_;
    std::size_t explorers_sent_ = 0;
    std::unordered_map<VoxelKey, std::size_t, blackboard::VoxelKeyHash> key_index_;
    std::vector<FeatureLine> lines_;
    std::vector<std::vector<agents::Decision>> decisions_;
    std::vector<VoxelKey> changed_;  // the voxels the last commit changed, sorted
    blackboard::PriorityScratch priority_scratch_;
    std::unique_ptr<field::TriangleBvh> occluders_;
    tbb::task_group occluder_build_;  // builds occluders_ (after the members it reads)
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators_;
    // The run's hidden-line test (the visibility stage's, the marches
    // ahead's and the illustration's), and the marches ahead: last, for
    // they read the members above until they are gone.
    std::unique_ptr<Visibility> visibility_;
    std::unique_ptr<VisibilityAhead> ahead_;
    double choose_s_ = 0.0, run_s_ = 0.0, commit_s_ = 0.0, priorities_s_ = 0.0;  // where the tracing stage's time goes (-v)
};

}  // namespace

std::string_view to_string(RunStage s) {
    switch (s) {
        case RunStage::polygonise: return "polygonise";
        case RunStage::polygon_processing: return "polygon_processing";
        case RunStage::tracing: return "tracing";
        case RunStage::exploration: return "exploration";
        case RunStage::visibility: return "visibility";
        case RunStage::illustration: return "illustration";
    }
    return "?";
}

RunResult run(const field::Model& model, const field::Field& field, const EngineOptions& opt) {
    if (opt.resolution < 1 || opt.resolution > 1024) throw std::invalid_argument("resolution must be in [1, 1024]");
    if (opt.lod < 1 || opt.lod > 10) throw std::invalid_argument("lod must be in [1, 10]");
    if (opt.batch < 1) throw std::invalid_argument("batch must be at least 1");
    if (field.bounds().empty()) throw std::invalid_argument("the model has no surface (empty bounds)");
    check_illustration(opt.illustration, model, field);
    return Manager(model, field, opt).run();
}

}  // namespace smarticles::engine
