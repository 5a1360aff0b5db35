#include "engine/manager.hpp"

#include "agents/polygon_processor.hpp"
#include "blackboard/polygoniser.hpp"
#include "blackboard/priority.hpp"
#include "engine/batch.hpp"
#include "engine/commit.hpp"
#include "engine/line_linking.hpp"
#include "engine/pool.hpp"
#include "engine/task_list.hpp"
#include "engine/visibility.hpp"

#include <spdlog/spdlog.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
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
    std::array<std::uint64_t, agents::kActions> actions{};
};

}  // namespace

RunResult run(const field::Model& model, const field::Field& field, const EngineOptions& opt) {
    if (opt.resolution < 1 || opt.resolution > 1024) throw std::invalid_argument("resolution must be in [1, 1024]");
    if (opt.lod < 1 || opt.lod > 10) throw std::invalid_argument("lod must be in [1, 10]");
    if (opt.batch < 1) throw std::invalid_argument("batch must be at least 1");
    if (field.bounds().empty()) throw std::invalid_argument("the model has no surface (empty bounds)");
    const agents::BehaviourRegistry& behaviours = opt.behaviours ? *opt.behaviours : agents::builtin_behaviours();
    std::vector<const BehaviourInfo*> user_behaviours;
    for (const UserTask& t : opt.tasks) user_behaviours.push_back(&behaviours.at(t.behaviour));
    const auto t0 = clock::now();
    // This run's own evaluations: every evaluator of the run counts here too.
    field::EvaluationCounter evaluations;
    RunResult result;
    RunStats& stats = result.stats;

    // Stopping early (budgets, the host's flag, the callbacks): checked
    // between stages and system iterations; a stopped run skips the tracing
    // still to do but keeps what was traced.
    double shown = 0.0;
    auto progress = [&](double f, const std::string& stage) {
        shown = std::max(shown, f);
        if (opt.progress && !opt.progress(shown, stage) && !result.partial) {
            result.partial = true;
            result.stop_reason = "stopped";
        }
    };
    auto should_stop = [&] {
        if (result.partial) return true;
        if (opt.stop && opt.stop->load(std::memory_order_relaxed)) result.stop_reason = "stopped";
        else if (opt.max_evals > 0 && evaluations.total() >= opt.max_evals) result.stop_reason = "max_evals";
        else if (opt.time_limit > 0.0 && since(t0) >= opt.time_limit) result.stop_reason = "time_limit";
        result.partial = !result.stop_reason.empty();
        return result.partial;
    };
    auto stage_time = [last = t0]() mutable {
        const double s = since(last);
        last = clock::now();
        return s;
    };
    const field::Camera& camera = model.camera;

    // Initialise the blackboard (§3.6.4): the rough polygonisation, then the
    // polygon-processing team; every voxel's priority from what they found.
    progress(0.0, "polygonising");
    Blackboard board(field.bounds(), {64, opt.resolution});
    blackboard::PolygoniserOptions po;
    po.counter = &evaluations;
    blackboard::polygonise(field, board, po);
    spdlog::debug("manager: polygonised in {:.3f} s, {} field evaluations", stage_time(), evaluations.total());
    progress(0.1, "polygon processing");
    agents::PolygonProcessingOptions ppo;
    ppo.crease_angle_deg = opt.crease_angle_deg;
    ppo.counter = &evaluations;
    const agents::RoughFeatures rough = agents::process_polygons(field, board, camera, ppo);
    const std::vector<VoxelKey> keys = board.keys();
    // ψᵈ: the local level of detail, normalised (every voxel the run's LOD).
    tbb::parallel_for(std::size_t{0}, keys.size(), [&](std::size_t i) {
        board.update_existing(keys[i], [&](blackboard::Voxel& v) { v.lod = opt.lod / 10.0; });
    });
    blackboard::update_priorities(board, keys, opt.neighbourhood);
    spdlog::debug("manager: {} voxels, {} rough lines in {:.3f} s, {} field evaluations", keys.size(), rough.lines.size(),
                  stage_time(), evaluations.total());

    const double voxel = board.voxel_size();
    const double diag = field.bounds().diagonal();
    agents::TraceSettings ts;
    ts.step = 2.5 * voxel / opt.lod;
    ts.crease_angle = opt.crease_angle_deg * std::numbers::pi / 180.0;
    ts.precision = 1e-7 * diag;
    ts.zero_tolerance = 1e-7;
    ts.flat_curvature = ppo.flat_curvature_scale / voxel;  // as polygon processing
    ts.explore_length = 1.5 * voxel;
    ts.criteria.max_steps = static_cast<std::size_t>(40.0 * diag / ts.step) + 100;
    ts.criteria.loop_radius = 1.5 * ts.step;
    ts.criteria.min_loop_length = 4.0 * ts.step;
    ts.criteria.traced_radius = 0.5 * ts.step;
    ts.criteria.bounds = field.support().inflated(voxel);
    // A candidate is covered when a traced line of its kind passes this close:
    // rough creases are bisected onto the discontinuity, rough silhouettes and
    // curvature points are interpolated along mesh edges (within a voxel).
    auto covered_radius = [voxel](FeatureKind k) { return k == FeatureKind::crease ? 0.3 * voxel : 1.0 * voxel; };
    // Cells at least as large as every radius the index is asked about.
    agents::TracedIndex traced(std::max(covered_radius(FeatureKind::silhouette), ts.step));
    BatchRules rules{opt.batch, 16, 4.0 * voxel, voxel, covered_radius};

    // The task list: the host's tasks and, in automatic mode, every rough
    // point with the behaviour that traces its kind.
    TaskList tasks(voxel);
    for (std::size_t i = 0; i < opt.tasks.size(); ++i) tasks.add(*user_behaviours[i], opt.tasks[i].seed);
    if (opt.automatic)
        for (const FeatureLine& l : rough.lines)
            if (const BehaviourInfo* b = behaviours.tracer_for(l.kind))
                for (const glm::dvec3& p : l.points) tasks.add(*b, p);
    const BehaviourInfo* explorer = opt.automatic && opt.explore ? behaviours.find("explore") : nullptr;
    std::vector<char> explored(keys.size(), 0);
    std::unordered_map<VoxelKey, std::size_t, blackboard::VoxelKeyHash> key_index;
    for (std::size_t i = 0; i < keys.size(); ++i) key_index[keys[i]] = i;

    SmarticlePool pool(board, traced);
    std::vector<FeatureLine> traced_lines;
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators;
    auto local_evaluator = [&]() -> field::Evaluator& {
        auto& ev = evaluators.local();
        if (!ev) ev = std::make_unique<field::Evaluator>(field, &evaluations);
        return *ev;
    };

    // The system iterations (§3.4): choose a batch from the prioritised task
    // list, run it, commit it, update the priorities from what was done.
    double choose_s = 0.0, run_s = 0.0, commit_s = 0.0;
    while (stats.tasks < opt.max_tasks && !should_stop()) {
        const auto t_choose = clock::now();
        tasks.refresh(board);
        std::vector<Task> batch = choose_batch(tasks, traced, rules, opt.max_tasks - stats.tasks);
        if (batch.empty() && explorer) {
            // Exploration where the priorities point: the under-sampled
            // voxels with the highest Φ, each voxel once.
            for (const VoxelKey& k : under_sampled(board, keys, explored, std::min(opt.batch, opt.max_tasks - stats.tasks))) {
                explored[key_index.at(k)] = 1;
                board.read(k, [&](const blackboard::Voxel& v) {
                    batch.push_back({explorer, v.vertices.front().position, v.priority.phi, v.priority.phi, 0, {}});
                });
            }
        }
        if (batch.empty()) break;
        // A team from the pool for every task.
        for (std::size_t i = 0; i < batch.size(); ++i) {
            batch[i].number = stats.tasks + i;
            for (std::size_t m = 0; m < batch[i].behaviour->team_size; ++m) batch[i].members.push_back(pool.acquire());
        }
        choose_s += since(t_choose);

        // Every team of the batch is a TBB task running the smarticle loop.
        const auto t_run = clock::now();
        std::vector<TaskResult> results(batch.size());
        std::vector<std::vector<agents::Decision>> decisions;
        if (opt.record_decisions) {
            std::size_t members = 0;
            for (const Task& t : batch) members += t.members.size();
            decisions.resize(members);
            std::size_t q = 0;
            for (Task& t : batch)
                for (agents::Smarticle* m : t.members) m->log().trace = &decisions[q++];
        }
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, batch.size(), 1),
            [&](const tbb::blocked_range<std::size_t>& r) {
                field::Evaluator& ev = local_evaluator();
                for (std::size_t i = r.begin(); i != r.end(); ++i) {
                    Task& t = batch[i];
                    const agents::BehaviourContext context{camera, ts, opt.seed * 0x9e3779b97f4a7c15ull + t.number};
                    std::unique_ptr<agents::Behaviour> behaviour = t.behaviour->make(context);
                    for (std::size_t m = 0; m < t.members.size(); ++m) {
                        agents::Smarticle& s = *t.members[m];
                        s.assign(ev, t.number, static_cast<std::uint32_t>(m));
                        s.kind = t.behaviour->kind;
                        s.criteria = ts.criteria;
                    }
                    agents::Team team(t.members);
                    TaskResult& out = results[i];
                    out.outcome = agents::run_team(team, *behaviour, t.seed);
                    for (const agents::Smarticle* s : t.members) {
                        out.steps += s->steps();
                        out.touched.insert(out.touched.end(), s->log().touched.begin(), s->log().touched.end());
                        for (std::size_t a = 0; a < agents::kActions; ++a) out.actions[a] += s->log().actions[a];
                    }
                }
            },
            tbb::simple_partitioner());
        run_s += since(t_run);

        // Commit (§3.6.3): the inboxes in key order; then the lines, task by
        // task; then the identified points no line covers become tasks.
        const auto t_commit = clock::now();
        std::vector<VoxelKey> touched;
        for (const TaskResult& r : results) touched.insert(touched.end(), r.touched.begin(), r.touched.end());
        const Committed committed = commit_inboxes(board, std::move(touched));
        for (std::size_t i = 0; i < batch.size(); ++i) {
            const Task& t = batch[i];
            TaskResult& r = results[i];
            stats.steps += r.steps;
            for (std::size_t a = 0; a < agents::kActions; ++a) stats.actions[a] += r.actions[a];
            result.tasks.push_back({t.behaviour->name, t.seed, t.priority, t.first_priority, stats.iterations,
                                    r.outcome.points.size(), r.outcome.forward, r.outcome.backward});
            for (agents::Smarticle* m : t.members) {
                m->log().trace = nullptr;
                pool.release(m);
            }
            if (!t.behaviour->keeps_line) continue;
            // Nothing to follow here: the candidates right around the seed
            // would fail the same way.
            if (r.outcome.points.size() < 2) tasks.mark_around(t.behaviour, t.seed, voxel);
            spdlog::debug("manager: task {} {} from ({:.3f}, {:.3f}, {:.3f}), phi {:.3f}: {} points, {}{} / {}", t.number,
                          t.behaviour->name, t.seed.x, t.seed.y, t.seed.z, t.priority, r.outcome.points.size(),
                          r.outcome.closed ? "closed, " : "", agents::to_string(r.outcome.forward),
                          agents::to_string(r.outcome.backward));
            for (FeatureLine& part : new_parts(r.outcome, t.behaviour->kind, traced, ts.criteria.traced_radius)) {
                traced.add(part.kind, part.points);
                if (opt.on_line && !opt.on_line(part) && !result.partial) {
                    result.partial = true;
                    result.stop_reason = "stopped";
                }
                traced_lines.push_back(std::move(part));
            }
        }
        for (auto& d : decisions) result.decisions.push_back(std::move(d));
        if (opt.automatic) {
            std::vector<char> fresh(committed.points.size());
            tbb::parallel_for(std::size_t{0}, committed.points.size(), [&](std::size_t q) {
                const blackboard::FeaturePoint& fp = committed.points[q];
                fresh[q] = !traced.near(fp.kind, fp.position, covered_radius(fp.kind));
            });
            for (std::size_t q = 0; q < committed.points.size(); ++q)
                if (fresh[q])
                    if (const BehaviourInfo* b = behaviours.tracer_for(committed.points[q].kind))
                        tasks.add(*b, committed.points[q].position);
        }
        // Priorities follow the work (§3.5): the terms of every voxel whose
        // neighbourhood holds a voxel that changed.
        if (!committed.voxels.empty()) blackboard::update_priorities(board, board.keys(), opt.neighbourhood);
        stats.tasks += batch.size();
        ++stats.iterations;
        commit_s += since(t_commit);
        progress(0.15 + 0.7 * static_cast<double>(tasks.done()) / static_cast<double>(std::max<std::size_t>(1, tasks.size())),
                 "tracing");
    }
    link_end_points(traced_lines, 2.0 * ts.step);
    spdlog::debug("manager: {} tasks in {} iterations, {:.3f} s ({:.3f} choosing, {:.3f} running, {:.3f} committing), "
                  "{} field evaluations",
                  stats.tasks, stats.iterations, stage_time(), choose_s, run_s, commit_s, evaluations.total());

    // Hidden line removal on the field, every point of every line.
    progress(0.85, "hidden lines");
    for (const FeatureLine& l : rough.lines) result.lines.push_back({l, {}});
    for (FeatureLine& l : traced_lines) result.lines.push_back({std::move(l), {}});
    std::vector<const FeatureLine*> lines;
    for (const OutputLine& l : result.lines) lines.push_back(&l.line);
    const Visibility visibility(field, camera, 0.2 * voxel);
    std::vector<std::vector<bool>> visible = visible_points(visibility, lines, local_evaluator);
    for (std::size_t i = 0; i < result.lines.size(); ++i) result.lines[i].visible = std::move(visible[i]);
    spdlog::debug("manager: visibility of {} lines in {:.3f} s", lines.size(), stage_time());

    evaluators.clear();  // their counts are in `evaluations` once they are gone
    stats.field_evals = evaluations.total();
    stats.wall_seconds = since(t0);
    stats.threads = std::min<int>(tbb::this_task_arena::max_concurrency(),
                                  static_cast<int>(tbb::global_control::active_value(
                                      tbb::global_control::max_allowed_parallelism)));
    stats.seed = opt.seed;
    stats.smarticles = pool.created() + 3;  // + the polygon-processing team of three
    stats.voxels = board.size();
    progress(1.0, "done");
    return result;
}

}  // namespace smarticles::engine
