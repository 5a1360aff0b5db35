#include "engine/manager.hpp"

#include "agents/contour_tracer.hpp"
#include "agents/dual_tracker.hpp"
#include "agents/explorer.hpp"
#include "agents/polygon_processor.hpp"
#include "blackboard/polygoniser.hpp"
#include "blackboard/priority.hpp"
#include "blackboard/update_by_voxel.hpp"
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
#include <optional>
#include <tuple>
#include <unordered_map>
#include <stdexcept>

namespace smarticles::engine {

using agents::SurfacePoint;
using agents::TaskKind;
using blackboard::Blackboard;
using blackboard::FeatureKind;
using blackboard::FeatureLine;
using blackboard::update_by_voxel;
using blackboard::VoxelKey;

namespace {

int rank(FeatureKind k) {
    switch (k) {
    case FeatureKind::silhouette: return 0;
    case FeatureKind::crease: return 1;
    case FeatureKind::curvature: return 2;
    default: return 3;
    }
}

/// The key of the grid cell `cell` wide that holds p, offset by (di, dj, dk).
std::uint64_t cell_key(const glm::dvec3& p, double cell, int di = 0, int dj = 0, int dk = 0) {
    const glm::dvec3 c = glm::floor(p / cell);
    return blackboard::grid_point(static_cast<std::int32_t>(c.x) + di, static_cast<std::int32_t>(c.y) + dj,
                                  static_cast<std::int32_t>(c.z) + dk);
}

/// A place where a feature may be: a rough point, or a point a smarticle
/// identified on its path.
struct Candidate {
    FeatureKind kind;
    glm::dvec3 point;
    double priority;
    std::uint64_t order;
    bool done = false;  ///< tried, or found covered by a traced line
};

/// The candidates in the order of the prioritised task list (§3.5.3): by
/// kind, then Φ, then age. New candidates are sorted and merged in (a
/// stable merge keeps the older first among equals, as one stable sort of
/// all would), tried ones are dropped from the order, and a grid of cells
/// `cell` wide finds those around a point.
class CandidateList {
public:
    explicit CandidateList(double cell) : cell_(cell) {}

    void add(FeatureKind kind, const glm::dvec3& p, double priority) {
        const std::size_t i = all_.size();
        all_.push_back({kind, p, priority, i});
        grid_[cell_of(p, 0, 0, 0)].push_back(i);
    }
    /// Merges the candidates added since the last call into the order and
    /// drops the ones marked done.
    void update() {
        auto before = [&](std::size_t a, std::size_t b) {
            const Candidate &x = all_[a], &y = all_[b];
            if (rank(x.kind) != rank(y.kind)) return rank(x.kind) < rank(y.kind);
            return x.priority > y.priority;
        };
        std::erase_if(order_, [&](std::size_t i) { return all_[i].done; });
        const auto mid = static_cast<std::ptrdiff_t>(order_.size());
        for (std::size_t i = merged_; i < all_.size(); ++i)
            if (!all_[i].done) order_.push_back(i);
        merged_ = all_.size();
        std::stable_sort(order_.begin() + mid, order_.end(), before);
        std::inplace_merge(order_.begin(), order_.begin() + mid, order_.end(), before);
    }
    [[nodiscard]] const std::vector<std::size_t>& order() const { return order_; }
    Candidate& operator[](std::size_t i) { return all_[i]; }
    [[nodiscard]] std::size_t size() const { return all_.size(); }
    [[nodiscard]] std::size_t done() const {
        std::size_t n = 0;
        for (const Candidate& c : all_) n += c.done;
        return n;
    }
    /// Marks done the candidates of a kind within `radius` (≤ cell) of p.
    void mark_around(FeatureKind kind, const glm::dvec3& p, double radius) {
        for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    auto it = grid_.find(cell_of(p, di, dj, dk));
                    if (it == grid_.end()) continue;
                    for (const std::size_t i : it->second) {
                        Candidate& c = all_[i];
                        if (!c.done && c.kind == kind && glm::length(c.point - p) <= radius) c.done = true;
                    }
                }
    }

private:
    std::uint64_t cell_of(const glm::dvec3& p, int di, int dj, int dk) const { return cell_key(p, cell_, di, dj, dk); }
    double cell_;
    std::vector<Candidate> all_;
    std::vector<std::size_t> order_;
    std::size_t merged_ = 0;
    std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid_;
};

struct Task {
    TaskKind kind;
    FeatureKind feature;
    glm::dvec3 seed;
    std::uint64_t ids[2] = {0, 0};
    double explore_length = 0.0;
};

struct Result {
    agents::TraceOutcome outcome;
    std::vector<agents::SegmentReport> reports;
    std::vector<blackboard::FeaturePoint> identified;
    std::uint64_t steps = 0;
};

/// The free-smarticle pool (§3.4.1): smarticles return to it when their
/// task is done and are handed out again before new ones are created.
class SmarticlePool {
public:
    std::uint64_t acquire() {
        if (free_.empty()) return created_++;
        const std::uint64_t id = free_.back();
        free_.pop_back();
        return id;
    }
    void release(std::uint64_t id) { free_.push_back(id); }
    [[nodiscard]] std::uint64_t created() const { return created_; }

private:
    std::vector<std::uint64_t> free_;
    std::uint64_t created_ = 0;
};

// Splits a traced line where it runs along lines traced before (two
// smarticles of one iteration may have traced the same feature). Lines that
// only cross or meet it (junctions) keep every point.
std::vector<FeatureLine> new_parts(const agents::TraceOutcome& o, FeatureKind kind, const agents::TracedIndex& traced,
                                   double radius) {
    std::vector<FeatureLine> parts;
    FeatureLine cur{kind, blackboard::Stage::traced, false, {}};
    bool all_kept = true;
    const std::size_t n = o.points.size();
    auto along = [&](std::size_t i) {
        return traced.near(kind, o.points[i].position, radius,
                           o.points[i + 1 < n ? i + 1 : i].position - o.points[i > 0 ? i - 1 : i].position);
    };
    for (std::size_t i = 0; i < n; ++i) {
        const SurfacePoint& p = o.points[i];
        if (along(i)) {
            all_kept = false;
            if (cur.points.size() >= 2) parts.push_back(cur);
            cur.points.clear();
        } else {
            cur.points.push_back(p.position);
        }
    }
    if (cur.points.size() >= 2) parts.push_back(cur);
    if (o.closed && all_kept && parts.size() == 1) parts[0].closed = true;
    // A closed line cut somewhere: its last part continues into its first.
    if (o.closed && !all_kept && parts.size() >= 2 && !along(0) && !along(n - 1)) {
        parts.front().points.insert(parts.front().points.begin(), parts.back().points.begin(), parts.back().points.end());
        parts.pop_back();
    }
    return parts;
}

// Joins open traced lines of one kind whose ends are close (§2.4.1: "link
// the endpoints from any two silhouette chains that are within a certain
// distance"), and closes lines whose own ends meet. Two ends are linked
// when each line heads for the other end (within 60°), nearest pairs first,
// each end at most once: at a junction an end takes the line it continues,
// not whichever came first.
void link_end_points(std::vector<FeatureLine>& lines, double radius) {
    struct End {
        std::size_t line;
        bool back;
    };
    const std::size_t n = lines.size();
    auto open = [&](std::size_t i) { return !lines[i].closed && lines[i].points.size() >= 2; };
    auto point = [&](const End& e) -> const glm::dvec3& {
        const auto& p = lines[e.line].points;
        return e.back ? p.back() : p.front();
    };
    auto outward = [&](const End& e) {
        const auto& p = lines[e.line].points;
        return e.back ? agents::unit_or_zero(p[p.size() - 1] - p[p.size() - 2]) : agents::unit_or_zero(p[0] - p[1]);
    };
    // Candidate pairs through a grid of cells `radius` wide.
    std::vector<End> ends;
    for (std::size_t i = 0; i < n; ++i)
        if (open(i)) {
            ends.push_back({i, false});
            ends.push_back({i, true});
        }
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    auto cell = [&](const glm::dvec3& p, int di, int dj, int dk) { return cell_key(p, radius, di, dj, dk); };
    for (std::size_t e = 0; e < ends.size(); ++e) grid[cell(point(ends[e]), 0, 0, 0)].push_back(static_cast<std::uint32_t>(e));
    struct Pair {
        double distance;
        std::uint32_t a, b;
    };
    std::vector<Pair> pairs;
    constexpr double kCos60 = 0.5;
    for (std::size_t e = 0; e < ends.size(); ++e)
        for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    auto it = grid.find(cell(point(ends[e]), di, dj, dk));
                    if (it == grid.end()) continue;
                    for (const std::uint32_t f : it->second) {
                        if (f <= e) continue;
                        const End &x = ends[e], &y = ends[f];
                        if (lines[x.line].kind != lines[y.line].kind) continue;
                        if (x.line == y.line && lines[x.line].points.size() <= 3) continue;
                        const glm::dvec3 v = point(y) - point(x);
                        const double d = glm::length(v);
                        if (d > radius) continue;
                        const bool heads = d <= 1e-3 * radius || (glm::dot(outward(x), v) >= kCos60 * d &&
                                                                  glm::dot(outward(y), -v) >= kCos60 * d);
                        if (heads) pairs.push_back({d, static_cast<std::uint32_t>(e), f});
                    }
                }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& p, const Pair& q) {
        return std::tie(p.distance, p.a, p.b) < std::tie(q.distance, q.a, q.b);
    });
    constexpr std::uint32_t kNone = ~0u;
    std::vector<std::uint32_t> link(ends.size(), kNone);
    for (const Pair& p : pairs)
        if (link[p.a] == kNone && link[p.b] == kNone) {
            link[p.a] = p.b;
            link[p.b] = p.a;
        }
    // Ends e are 2k (front) and 2k + 1 (back) of the k-th open line.
    std::vector<std::size_t> index_of(n, 0);
    for (std::size_t e = 0; e < ends.size(); e += 2) index_of[ends[e].line] = e;
    std::vector<char> used(n, 0);
    std::vector<FeatureLine> out;
    // Follows the links from line `first`, entered at end `entry`.
    auto chain = [&](std::size_t first, std::uint32_t entry) {
        FeatureLine joined{lines[first].kind, lines[first].stage, false, {}};
        std::size_t line = first;
        std::uint32_t in = entry;
        while (true) {
            used[line] = 1;
            const auto& p = lines[line].points;
            if (ends[in].back) joined.points.insert(joined.points.end(), p.rbegin(), p.rend());
            else joined.points.insert(joined.points.end(), p.begin(), p.end());
            const std::uint32_t exit = in ^ 1u;
            const std::uint32_t next = link[exit];
            if (next == kNone) break;
            if (ends[next].line == first && next == entry) {
                joined.closed = true;
                break;
            }
            if (used[ends[next].line]) break;
            line = ends[next].line;
            in = next;
        }
        out.push_back(std::move(joined));
    };
    for (std::size_t i = 0; i < n; ++i) {
        if (!open(i)) continue;
        const auto f = static_cast<std::uint32_t>(index_of[i]);
        if (!used[i] && link[f] == kNone) chain(i, f);
        else if (!used[i] && link[f + 1] == kNone) chain(i, f + 1);
    }
    for (std::size_t i = 0; i < n; ++i) {  // what is left are loops of lines
        if (!open(i) || used[i]) continue;
        chain(i, static_cast<std::uint32_t>(index_of[i]));
    }
    for (std::size_t i = 0; i < n; ++i)
        if (!open(i)) out.push_back(std::move(lines[i]));
    lines = std::move(out);
}

}  // namespace

RunResult run(const field::Model& model, const field::Field& field, const EngineOptions& opt) {
    if (opt.resolution < 1 || opt.resolution > 1024) throw std::invalid_argument("resolution must be in [1, 1024]");
    if (opt.lod < 1 || opt.lod > 10) throw std::invalid_argument("lod must be in [1, 10]");
    if (opt.batch < 1) throw std::invalid_argument("batch must be at least 1");
    if (field.bounds().empty()) throw std::invalid_argument("the model has no surface (empty bounds)");
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t evals0 = field.evaluations();
    // Stopping early (budgets, the host's flag, the progress callback): the
    // run checks between stages and system iterations and, once stopped,
    // skips the tracing still to do but keeps what was traced.
    RunResult result;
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
        else if (opt.max_evals > 0 && field.evaluations() - evals0 >= opt.max_evals) result.stop_reason = "max_evals";
        else if (opt.time_limit > 0.0 &&
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >= opt.time_limit)
            result.stop_reason = "time_limit";
        result.partial = !result.stop_reason.empty();
        return result.partial;
    };
    const field::Camera& camera = model.camera;

    // Initialise the blackboard (§3.6.4).
    progress(0.0, "polygonising");
    Blackboard board(field.bounds(), {64, opt.resolution});
    blackboard::polygonise(field, board);
    auto stage_time = [&, last = t0]() mutable {
        const auto now = std::chrono::steady_clock::now();
        const double s = std::chrono::duration<double>(now - last).count();
        last = now;
        return s;
    };
    spdlog::debug("manager: polygonised in {:.3f} s, {} field evaluations", stage_time(), field.evaluations() - evals0);
    progress(0.1, "polygon processing");
    agents::PolygonProcessingOptions ppo;
    ppo.crease_angle_deg = opt.crease_angle_deg;
    const agents::RoughFeatures rough = agents::process_polygons(field, board, camera, ppo);
    const std::vector<VoxelKey> keys = board.keys();
    blackboard::update_priorities(board, keys, opt.neighbourhood);
    spdlog::debug("manager: {} voxels, {} rough lines in {:.3f} s, {} field evaluations", keys.size(), rough.lines.size(),
                  stage_time(), field.evaluations() - evals0);

    const double voxel = board.voxel_size();
    const double diag = field.bounds().diagonal();
    agents::TraceSettings ts;
    ts.step = 2.5 * voxel / opt.lod;
    ts.crease_angle = opt.crease_angle_deg * std::numbers::pi / 180.0;
    ts.precision = 1e-7 * diag;
    ts.zero_tolerance = 1e-7;
    ts.flat_curvature = ppo.flat_curvature_scale / voxel;  // as polygon processing
    ts.criteria.max_steps = static_cast<std::size_t>(40.0 * diag / ts.step) + 100;
    ts.criteria.loop_radius = 1.5 * ts.step;
    ts.criteria.min_loop_length = 4.0 * ts.step;
    ts.criteria.traced_radius = 0.5 * ts.step;
    ts.criteria.bounds = field.support().inflated(voxel);
    // A candidate is covered when a traced line of its kind passes this close:
    // rough creases are bisected onto the discontinuity, rough silhouettes and
    // curvature points are interpolated along mesh edges (within a voxel).
    auto skip_radius_of = [&](FeatureKind k) { return k == FeatureKind::crease ? 0.3 * voxel : 1.0 * voxel; };
    const double exclusion = 4.0 * voxel;    // one task per feature neighbourhood and iteration
    // Cells at least as large as every radius the index is asked about.
    agents::TracedIndex traced(std::max(skip_radius_of(FeatureKind::silhouette), ts.step));

    auto priority_at = [&](const glm::dvec3& p) {
        double phi = 0.0;
        board.read(board.key_of(p), [&](const blackboard::Voxel& v) { phi = v.priority.phi; });
        return phi;
    };
    CandidateList candidates(voxel);
    for (const FeatureLine& l : rough.lines)
        for (const glm::dvec3& p : l.points) candidates.add(l.kind, p, priority_at(p));

    std::vector<Task> explore_queue;
    bool explore_planned = !opt.explore;
    SmarticlePool pool;
    std::vector<FeatureLine> traced_lines;
    RunStats stats;
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators;
    const agents::ContourTracer silhouettes(agents::ZeroSet::silhouette, camera, ts);
    const agents::ContourTracer curvature(agents::ZeroSet::mean_curvature, camera, ts);
    const agents::DualTracker creases(camera, ts);
    const agents::Explorer explorer(camera, ts);

    // Where the tracing stage's time goes: choosing batches, running them,
    // committing their results (logged with -v).
    double choose_s = 0.0, run_s = 0.0, commit_s = 0.0;
    using clock = std::chrono::steady_clock;
    auto since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
    while (stats.tasks < opt.max_tasks && !should_stop()) {
        auto t_choose = clock::now();
        candidates.update();
        std::vector<Task> batch;
        // One task per feature neighbourhood: a batch that would hold fewer
        // than kFew tasks (the last candidates crowd around junctions and
        // small features) is filled again with a neighbourhood of one voxel,
        // so that the cores have work; the rule does not depend on them.
        constexpr std::size_t kFew = 16;
        for (const double radius : {exclusion, voxel}) {
            if (batch.size() >= kFew) break;
            for (const std::size_t i : candidates.order()) {
                if (batch.size() >= opt.batch || stats.tasks + batch.size() >= opt.max_tasks) break;
                Candidate& c = candidates[i];
                if (c.done) continue;
                if (traced.near(c.kind, c.point, skip_radius_of(c.kind))) {  // already traced: skip
                    c.done = true;
                    continue;
                }
                bool crowded = false;
                for (const Task& t : batch)
                    crowded = crowded || (t.feature == c.kind && glm::length(t.seed - c.point) < radius);
                if (crowded) continue;
                c.done = true;
                const TaskKind kind = c.kind == FeatureKind::silhouette ? TaskKind::trace_silhouette
                                      : c.kind == FeatureKind::crease   ? TaskKind::trace_crease
                                                                        : TaskKind::trace_curvature;
                batch.push_back({kind, c.kind, c.point});
            }
        }
        if (batch.empty()) {
            if (!explore_planned) {
                // Under-sampled voxels: on the surface, never visited by a path.
                explore_planned = true;
                std::vector<std::pair<double, VoxelKey>> under;
                for (const VoxelKey& k : keys)
                    board.read(k, [&](const blackboard::Voxel& v) {
                        if (v.tallies.samples == 0 && !v.vertices.empty()) under.push_back({-v.priority.phi, k});
                    });
                std::stable_sort(under.begin(), under.end(),
                                 [](const auto& a, const auto& b) { return a.first < b.first; });
                for (const auto& entry : under) {
                    const VoxelKey k = entry.second;
                    glm::dvec3 start(0.0);
                    board.read(k, [&](const blackboard::Voxel& v) { start = v.vertices.front().position; });
                    Task t{TaskKind::explore, FeatureKind::user, start};
                    t.explore_length = 1.5 * voxel;
                    explore_queue.push_back(t);
                }
                std::reverse(explore_queue.begin(), explore_queue.end());  // consumed from the back
            }
            while (!explore_queue.empty() && batch.size() < opt.batch && stats.tasks + batch.size() < opt.max_tasks) {
                batch.push_back(explore_queue.back());
                explore_queue.pop_back();
            }
            if (batch.empty()) break;
        }
        // Assign smarticles from the pool: one each, two for a crease team.
        for (Task& t : batch) {
            t.ids[0] = pool.acquire();
            if (t.kind == TaskKind::trace_crease) t.ids[1] = pool.acquire();
        }

        choose_s += since(t_choose);
        const auto t_run = clock::now();
        // Every smarticle (team) of the batch is a TBB task.
        std::vector<Result> results(batch.size());
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, batch.size(), 1),
            [&](const tbb::blocked_range<std::size_t>& r) {
                auto& ev = evaluators.local();
                if (!ev) ev = std::make_unique<field::Evaluator>(field);
                for (std::size_t i = r.begin(); i != r.end(); ++i) {
                    const Task& t = batch[i];
                    Result& out = results[i];
                    agents::Smarticle a(t.ids[0], board, traced, *ev);
                    a.task = t.kind;
                    a.criteria = ts.criteria;
                    switch (t.kind) {
                    case TaskKind::trace_silhouette:
                        a.kind = FeatureKind::silhouette;
                        out.outcome = silhouettes.trace(a, t.seed);
                        break;
                    case TaskKind::trace_curvature:
                        a.kind = FeatureKind::curvature;
                        out.outcome = curvature.trace(a, t.seed);
                        break;
                    case TaskKind::trace_crease: {
                        agents::Smarticle b(t.ids[1], board, traced, *ev);
                        a.kind = b.kind = FeatureKind::crease;
                        a.task = b.task = t.kind;
                        b.criteria = ts.criteria;
                        a.team = b.team = static_cast<int>(t.ids[0]);
                        std::mt19937_64 rng(opt.seed * 0x9e3779b97f4a7c15ull + t.ids[0]);
                        out.outcome = creases.trace(a, b, t.seed, rng);
                        out.steps += b.steps();
                        auto rb = b.take_reports();
                        auto ib = b.take_identified();
                        out.reports.insert(out.reports.end(), rb.begin(), rb.end());
                        out.identified.insert(out.identified.end(), ib.begin(), ib.end());
                        break;
                    }
                    case TaskKind::explore:
                        a.kind = FeatureKind::user;
                        a.criteria.traced_radius = 0.0;
                        a.criteria.loop_radius = 0.0;
                        explorer.explore(a, t.seed, t.explore_length);
                        break;
                    }
                    out.steps += a.steps();
                    auto ra = a.take_reports();
                    auto ia = a.take_identified();
                    out.reports.insert(out.reports.begin(), ra.begin(), ra.end());
                    out.identified.insert(out.identified.begin(), ia.begin(), ia.end());
                }
            },
            tbb::simple_partitioner());

        run_s += since(t_run);
        const auto t_commit = clock::now();
        // Commit in task order (§3.6.3: the manager collates the reports).
        // The path reports go to their voxels in parallel, each voxel's in
        // task order, which is what committing them one by one would give.
        std::vector<std::pair<VoxelKey, agents::SegmentReport*>> reports;
        for (Result& r : results)
            for (agents::SegmentReport& rep : r.reports) reports.push_back({rep.voxel, &rep});
        update_by_voxel(board, reports, [](blackboard::Voxel& v, agents::SegmentReport* rep) {
            ++v.tallies.smarticles_visited;
            v.tallies.samples += rep->segment.steps.size();
            for (const auto& st : rep->segment.steps) {
                v.path_stats.add(st.value, glm::length(st.gradient), st.mean_curvature);
                v.add_gradient_direction(st.gradient);
            }
            v.segments.push_back(std::move(rep->segment));
        });
        for (std::size_t i = 0; i < batch.size(); ++i) {
            Result& r = results[i];
            stats.steps += r.steps;
            if (batch[i].kind != TaskKind::explore && r.outcome.points.size() < 2) {
                // Nothing to trace here: the candidates right around the seed
                // would fail the same way.
                candidates.mark_around(batch[i].feature, batch[i].seed, voxel);
            }
            if (batch[i].kind != TaskKind::explore) {
                spdlog::debug("manager: task {} {} from ({:.3f}, {:.3f}, {:.3f}): {} points, {}{} / {}", stats.tasks + i,
                              blackboard::to_string(batch[i].feature), batch[i].seed.x, batch[i].seed.y, batch[i].seed.z,
                              r.outcome.points.size(), r.outcome.closed ? "closed, " : "",
                              agents::to_string(r.outcome.forward), agents::to_string(r.outcome.backward));
                for (FeatureLine& part : new_parts(r.outcome, batch[i].feature, traced, ts.criteria.traced_radius)) {
                    traced.add(part.kind, part.points);
                    if (opt.on_line && !opt.on_line(part) && !result.partial) {
                        result.partial = true;
                        result.stop_reason = "stopped";
                    }
                    traced_lines.push_back(std::move(part));
                }
            }
            pool.release(batch[i].ids[0]);
            if (batch[i].kind == TaskKind::trace_crease) pool.release(batch[i].ids[1]);
        }
        // Feature points identified on the paths: onto the blackboard, and
        // those no line of the batch or before covers become candidates,
        // in task order.
        std::vector<const blackboard::FeaturePoint*> found;
        for (const Result& r : results)
            for (const blackboard::FeaturePoint& fp : r.identified) found.push_back(&fp);
        std::vector<char> fresh(found.size());
        std::vector<double> phi(found.size());
        tbb::parallel_for(std::size_t{0}, found.size(), [&](std::size_t q) {
            fresh[q] = !traced.near(found[q]->kind, found[q]->position, skip_radius_of(found[q]->kind));
            if (fresh[q]) phi[q] = priority_at(found[q]->position);
        });
        std::vector<std::pair<VoxelKey, const blackboard::FeaturePoint*>> points;
        for (const auto* fp : found) points.push_back({board.key_of(fp->position), fp});
        update_by_voxel(board, points, [](blackboard::Voxel& v, const blackboard::FeaturePoint* fp) {
            v.feature_points.push_back(*fp);
            ++v.tallies.feature_points;
        });
        for (std::size_t q = 0; q < found.size(); ++q)
            if (fresh[q]) candidates.add(found[q]->kind, found[q]->position, phi[q]);
        stats.tasks += batch.size();
        ++stats.iterations;
        commit_s += since(t_commit);
        const std::size_t done = candidates.done();
        progress(0.15 + 0.7 * static_cast<double>(done) / static_cast<double>(std::max<std::size_t>(1, candidates.size())),
                 "tracing");
    }
    link_end_points(traced_lines, 2.0 * ts.step);
    spdlog::debug("manager: {} tasks in {} iterations, {:.3f} s ({:.3f} choosing, {:.3f} running, {:.3f} committing), "
                  "{} field evaluations",
                  stats.tasks, stats.iterations, stage_time(), choose_s, run_s, commit_s, field.evaluations() - evals0);

    // Hidden line removal on the field, every point of every line.
    progress(0.85, "hidden lines");
    for (const FeatureLine& l : rough.lines) result.lines.push_back({l, {}});
    for (FeatureLine& l : traced_lines) result.lines.push_back({std::move(l), {}});
    std::vector<std::pair<std::size_t, std::size_t>> refs;
    for (std::size_t i = 0; i < result.lines.size(); ++i) {
        result.lines[i].visible.assign(result.lines[i].line.points.size(), false);
        for (std::size_t j = 0; j < result.lines[i].line.points.size(); ++j) refs.push_back({i, j});
    }
    const Visibility visibility(field, camera, 0.2 * voxel);
    std::vector<char> vis(refs.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, refs.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
        auto& ev = evaluators.local();
        if (!ev) ev = std::make_unique<field::Evaluator>(field);
        for (std::size_t k = r.begin(); k != r.end(); ++k)
            vis[k] = visibility.visible(*ev, result.lines[refs[k].first].line.points[refs[k].second]);
    });
    for (std::size_t k = 0; k < refs.size(); ++k) result.lines[refs[k].first].visible[refs[k].second] = vis[k] != 0;

    spdlog::debug("manager: visibility of {} points in {:.3f} s", refs.size(), stage_time());
    stats.field_evals = field.evaluations() - evals0;
    stats.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats.threads = std::min<int>(tbb::this_task_arena::max_concurrency(),
                                  static_cast<int>(tbb::global_control::active_value(
                                      tbb::global_control::max_allowed_parallelism)));
    stats.seed = opt.seed;
    stats.smarticles = pool.created() + 3;  // + the polygon-processing team of three
    stats.voxels = board.size();
    result.stats = stats;
    progress(1.0, "done");
    return result;
}

}  // namespace smarticles::engine
