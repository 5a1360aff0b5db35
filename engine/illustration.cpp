#include "engine/illustration.hpp"

#include "agents/behaviour.hpp"
#include "blackboard/mesh.hpp"
#include "blackboard/polygoniser.hpp"
#include "engine/commit.hpp"
#include "engine/pool.hpp"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <span>
#include <stdexcept>

namespace smarticles::engine {

namespace {

using blackboard::Stroke;
using blackboard::StrokeDirection;
using blackboard::StrokeStyle;

/// A random number in [0, 1) keyed to (seed, a, b, c): the same for a
/// stroke on every run and thread count (splitmix64 of the key).
double keyed_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0) {
    std::uint64_t z = seed;
    for (const std::uint64_t k : {a, b, c}) {
        z += 0x9e3779b97f4a7c15ull ^ (k * 0xbf58476d1ce4e5b9ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        z ^= z >> 31;
    }
    return static_cast<double>(z >> 11) * 0x1.0p-53;
}

glm::dvec3 outward(const glm::dvec3& gradient) { return -agents::unit_or_zero(gradient); }

/// A path's points with their outward normals.
struct Path {
    std::vector<glm::dvec3> points, normals;
};

/// A path from the points of a line (SurfacePoint) or of a smarticle's
/// history (SamplePoint), repeated points dropped.
template <typename Point>
Path path_of(const std::vector<Point>& pts) {
    Path p;
    for (const Point& s : pts) {
        if (!p.points.empty() && glm::length(s.position - p.points.back()) < 1e-12) continue;
        p.points.push_back(s.position);
        p.normals.push_back(outward(s.gradient));
    }
    return p;
}

/// One seed of a family: where its path starts (on the surface), and for
/// seek strokes where it goes.
struct Seed {
    glm::dvec3 position{0.0};
    glm::dvec3 target{0.0};
    std::size_t family = 0;
    std::uint64_t key = 0;  ///< the seed's own number within its family (random numbers)
};

class Stage {
public:
    Stage(const IllustrationContext& c, const IllustrationOptions& o) : c_(c), o_(o) {
        for (const field::Light& l : c.model.lights) lights_.push_back(l.position);
        density_.reserve(o.strokes.size());
        for (std::size_t f = 0; f < o.strokes.size(); ++f) {
            const StrokeFamily& fam = o.strokes[f];
            check(fam, f);
            const double spacing = std::max(fam.spacing * c.voxel, 1e-9);
            density_.emplace_back(spacing);
            agents::SteeringSettings s;
            s.direction = fam.direction;
            s.step = fam.step_scale * c.step;
            s.max_steps = fam.steps;
            s.max_normal_angle = fam.max_normal_angle_deg * std::numbers::pi / 180.0;
            s.stop_at_curvature_sign = fam.stop_at_curvature_sign;
            s.wander = fam.wander;
            s.flock = fam.flock;
            s.density_radius = fam.spacing > 0.0 ? spacing : 0.0;
            s.density_limit = fam.spacing > 0.0 ? fam.spacing_limit : 0;
            s.both_ways = fam.seeds != StrokeSeeds::seek && !flocking(fam);
            if (fam.seeds == StrokeSeeds::seek) {
                // The user's own strokes go where they are sent: no
                // start-normal limit, no dense-region stop.
                s.max_normal_angle = 0.0;
                s.density_radius = 0.0;
                s.density_limit = 0;
            }
            steering_.push_back(s);
            agents::TraceSettings ts;
            ts.step = s.step;
            ts.surface_steps = 12;
            ts.criteria.max_steps = 2 * fam.steps + 2;
            ts.criteria.bounds = c.field.support().inflated(c.voxel);
            trace_.push_back(ts);
        }
        for (std::size_t f = 0; f < o.strokes.size(); ++f) steering_[f].density = &density_[f];
    }

    Illustration run() {
        polygonise_finer();
        std::vector<Seed> seeds = make_seeds();
        for (std::size_t begin = 0; begin < seeds.size();) {
            if (out_.tasks >= o_.max_strokes || (c_.stop && c_.stop())) break;
            const std::size_t end = std::min({seeds.size(), begin + o_.batch,
                                              static_cast<std::size_t>(begin + o_.max_strokes - out_.tasks)});
            run_batch(std::span<const Seed>(seeds).subspan(begin, end - begin));
            begin = end;
            // Strokes between two seek paths: their seeds once both paths are known.
            if (end == seeds.size()) append_between(seeds);
        }
        mark_visible();
        shade();
        return std::move(out_);
    }

private:
  private:
    static bool flocking(const StrokeFamily& f) {
        return f.flock.separation != 0.0 || f.flock.alignment != 0.0 || f.flock.cohesion != 0.0;
    }

  public:
    static void check(const StrokeFamily& f, std::size_t i) {
        auto bad = [&](const std::string& what) {
            throw IllustrationError("strokes[" + std::to_string(i) + "] ('" + f.name + "'): " + what);
        };
        if (!(f.density >= 0.0 && f.density <= 1000.0)) bad("density must be from 0 to 1000");
        if (f.steps < 1 || f.steps > 10000) bad("steps must be from 1 to 10000");
        if (!(f.step_scale > 0.0 && f.step_scale <= 10.0)) bad("step_scale must be above 0 and at most 10");
        if (!(f.lighting.lower <= f.lighting.upper)) bad("lighting: lower must not exceed upper");
        if (f.every > 0 && f.half == 0 && f.style != StrokeStyle::dotted && f.style != StrokeStyle::stipple)
            bad("short strokes from a path need half > 0 with every > 0");
    }

    // --- Seeds ---------------------------------------------------------------

    // The finer mesh that seeds strokes and carries the shading.
    void polygonise_finer() {
        if (o_.strokes.empty() && !o_.shade_by_attr && !o_.shade_silhouettes && o_.shading.lines.empty() &&
            o_.shading.primitives.empty())
            return;
        const int res = o_.resolution > 0 ? o_.resolution : std::min(256, 2 * c_.resolution);
        if (res <= c_.resolution) {
            mesh_ = blackboard::collect_mesh(c_.board);
            return;
        }
        blackboard::Blackboard fine(c_.field.bounds(), {64, res});
        blackboard::PolygoniserOptions po;
        po.counter = c_.counter;
        po.curvature = false;  // the strokes sample their own
        if (c_.stop) po.stop = c_.stop;
        blackboard::polygonise(c_.field, fine, po);
        mesh_ = blackboard::collect_mesh(fine);
        spdlog::debug("illustration: a mesh of {} triangles at --res {}", mesh_.triangles.size(), res);
    }

    std::vector<Seed> make_seeds() {
        std::vector<Seed> raw;
        const blackboard::Mesh& mesh = mesh_;
        const double face = c_.voxel * c_.voxel;
        for (std::size_t f = 0; f < o_.strokes.size(); ++f) {
            const StrokeFamily& fam = o_.strokes[f];
            std::uint64_t key = 0;
            switch (fam.seeds) {
            case StrokeSeeds::mesh:
                // Random barycentric points (eq 6.1 with α + β + γ = 1,
                // eq 6.3), as many per triangle as its area asks.
                for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
                    const auto& tri = mesh.triangles[t];
                    const glm::dvec3 a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], cc = mesh.positions[tri[2]];
                    const double area = 0.5 * glm::length(glm::cross(b - a, cc - a));
                    const double want = fam.density * area / face;
                    std::size_t n = static_cast<std::size_t>(want);
                    if (keyed_uniform(c_.seed, f, t, 0xa11) < want - static_cast<double>(n)) ++n;
                    for (std::size_t k = 0; k < n; ++k) {
                        double u = keyed_uniform(c_.seed, f, t, 2 * k + 1), v = keyed_uniform(c_.seed, f, t, 2 * k + 2);
                        if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
                        raw.push_back({a + u * (b - a) + v * (cc - a), {}, f, key++});
                    }
                }
                break;
            case StrokeSeeds::silhouette: {
                // Along each traced silhouette, a seed every 1/density voxels,
                // half a voxel inside it (towards the eye's side, Fig 6.6).
                const double gap = fam.density > 0.0 ? c_.voxel / fam.density : 0.0;
                if (gap <= 0.0) break;
                for (const blackboard::FeatureLine& l : c_.lines) {
                    if (l.kind != blackboard::FeatureKind::silhouette || l.points.size() < 2) continue;
                    double next = gap * keyed_uniform(c_.seed, f, key, 0x5e);
                    double along = 0.0;
                    for (std::size_t i = 1; i < l.points.size(); ++i) {
                        const glm::dvec3 p0 = l.points[i - 1], p1 = l.points[i];
                        const double len = glm::length(p1 - p0);
                        while (next <= along + len) {
                            const glm::dvec3 p = p0 + (next - along) / std::max(len, 1e-300) * (p1 - p0);
                            const glm::dvec3 to_eye = agents::unit_or_zero(c_.model.camera.eye - p);
                            raw.push_back({p + 0.5 * c_.voxel * to_eye, {}, f, key++});
                            next += gap;
                        }
                        along += len;
                    }
                }
                break;
            }
            case StrokeSeeds::seek:
                raw.push_back({fam.start, fam.target, f, key++});
                if (fam.count > 0) raw.push_back({fam.start2, fam.target2, f, key++});
                break;
            }
        }
        // Onto the surface; only seeds that face the eye and that it sees
        // (seek seeds are the user's: kept as given).
        std::vector<char> keep(raw.size(), 0);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, raw.size(), 64), [&](const auto& r) {
            field::Evaluator& ev = c_.evaluator();
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const agents::SurfacePoint s = agents::correct_to_surface(ev, raw[i].position, 12, 1e-10);
                if (std::abs(s.value - c_.field.iso()) > 1e-6) continue;
                raw[i].position = s.position;
                if (o_.strokes[raw[i].family].seeds == StrokeSeeds::seek) {
                    keep[i] = 1;
                    continue;
                }
                const glm::dvec3 n = outward(s.gradient);
                if (glm::dot(n, agents::unit_or_zero(c_.model.camera.eye - s.position)) <= 0.0) continue;
                keep[i] = c_.visibility.visible(ev, s.position) ? 1 : 0;
            }
        });
        std::vector<Seed> seeds;
        for (std::size_t i = 0; i < raw.size(); ++i)
            if (keep[i]) seeds.push_back(raw[i]);
        spdlog::debug("illustration: {} of {} seeds face the eye and are seen", seeds.size(), raw.size());
        return seeds;
    }

    // Strokes between the two seek paths of a family with count > 0 (§5.4.5).
    void append_between(std::vector<Seed>& seeds) {
        if (between_done_) return;
        between_done_ = true;
        for (std::size_t f = 0; f < o_.strokes.size(); ++f) {
            const StrokeFamily& fam = o_.strokes[f];
            if (fam.seeds != StrokeSeeds::seek || fam.count == 0) continue;
            auto it = seek_paths_.find(f);
            if (it == seek_paths_.end() || it->second.size() < 2) continue;
            std::uint64_t key = 2;
            for (const auto& [a, b] : agents::between_pairs(it->second[0], it->second[1], fam.count))
                seeds.push_back({a, b, f, key++});
        }
    }

    // --- Paths -----------------------------------------------------------------

    struct TaskOut {
        std::vector<Path> paths;
        std::vector<blackboard::VoxelKey> touched;
        std::uint64_t steps = 0;
    };

    const agents::BehaviourInfo& behaviour_for(const StrokeFamily& fam) const {
        return c_.behaviours.at(flocking(fam) ? "flock" : "stroke");
    }

    void run_batch(std::span<const Seed> batch) {
        struct Job {
            const Seed* seed;
            std::vector<agents::Smarticle*> members;
            std::uint64_t number;
            agents::SteeringSettings steering;
        };
        std::vector<Job> jobs;
        jobs.reserve(batch.size());
        for (const Seed& s : batch) {
            const StrokeFamily& fam = o_.strokes[s.family];
            Job j{&s, {}, c_.first_task + out_.tasks++, steering_[s.family]};
            if (fam.direction != StrokeDirection::centroid) {
                const agents::BehaviourInfo& b = behaviour_for(fam);
                for (std::size_t m = 0; m < b.team_size; ++m) j.members.push_back(c_.pool.acquire());
            }
            if (fam.seeds == StrokeSeeds::seek) {
                j.steering.direction = StrokeDirection::seek;
                j.steering.target = s.target;
            }
            jobs.push_back(std::move(j));
        }
        std::vector<TaskOut> results(jobs.size());
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, jobs.size(), 1),
            [&](const tbb::blocked_range<std::size_t>& r) {
                field::Evaluator& ev = c_.evaluator();
                for (std::size_t i = r.begin(); i != r.end(); ++i)
                    results[i] = run_task(*jobs[i].seed, jobs[i].members, jobs[i].number, jobs[i].steering, ev);
            },
            tbb::simple_partitioner());
        // Commit in task order: the inboxes, then the strokes (their points
        // join the density the next iterations read).
        std::vector<blackboard::VoxelKey> touched;
        for (const TaskOut& r : results) touched.insert(touched.end(), r.touched.begin(), r.touched.end());
        commit_inboxes(c_.board, std::move(touched));
        for (std::size_t i = 0; i < jobs.size(); ++i) {
            for (agents::Smarticle* m : jobs[i].members) c_.pool.release(m);
            out_.steps += results[i].steps;
            const Seed& s = *jobs[i].seed;
            if (o_.strokes[s.family].seeds == StrokeSeeds::seek && s.key < 2) {
                auto& paths = seek_paths_[s.family];
                if (!results[i].paths.empty()) paths.push_back(results[i].paths.front().points);
            }
            std::uint64_t member = 0;
            for (Path& p : results[i].paths) add_strokes(s, member++, std::move(p));
        }
        ++out_.iterations;
    }

    TaskOut run_task(const Seed& s, const std::vector<agents::Smarticle*>& members, std::uint64_t number,
                     const agents::SteeringSettings& steering, field::Evaluator& ev) const {
        TaskOut out;
        const StrokeFamily& fam = o_.strokes[s.family];
        if (fam.direction == StrokeDirection::centroid) {
            // §6.2.4: a short stroke at the seed along a principal direction,
            // its length shrinking with the curvature there.
            const double length = 2.0 * static_cast<double>(fam.steps) * steering.step;
            out.paths.push_back(path_of(agents::centroid_stroke(ev, s.position, fam.principal, length,
                                                                static_cast<int>(2 * fam.steps + 1))));
            return out;
        }
        const agents::TraceSettings& ts = trace_[s.family];
        const agents::BehaviourInfo& info = behaviour_for(fam);
        const std::uint64_t task_seed = c_.seed * 0x9e3779b97f4a7c15ull + number;
        agents::BehaviourContext context{c_.model.camera, ts, task_seed};
        context.steering = &steering;
        const std::unique_ptr<agents::Behaviour> behaviour = info.make(context);
        for (std::size_t m = 0; m < members.size(); ++m) {
            agents::Smarticle& a = *members[m];
            a.assign(ev, number, static_cast<std::uint32_t>(m));
            a.kind = blackboard::FeatureKind::user;
            a.sample_curvature = false;
            a.criteria = ts.criteria;
        }
        agents::Team team(members);
        const agents::TraceOutcome o = agents::run_team(team, *behaviour, s.position);
        if (members.size() == 1) {
            out.paths.push_back(path_of(o.points));
        } else {
            for (const agents::Smarticle* m : members) out.paths.push_back(path_of(m->history()));
        }
        for (const agents::Smarticle* m : members) {
            out.steps += m->steps();
            out.touched.insert(out.touched.end(), m->log().touched.begin(), m->log().touched.end());
        }
        return out;
    }

    // --- Strokes from paths -----------------------------------------------------

    /// n·l at p with outward normal n: the brightest of the model's lights
    /// (eq 2.26); 1 (lit) without lights.
    double light(const glm::dvec3& p, const glm::dvec3& n) const {
        if (lights_.empty()) return 1.0;
        double best = -1.0;
        for (const glm::dvec3& l : lights_) best = std::max(best, glm::dot(n, agents::unit_or_zero(l - p)));
        return best;
    }

    double facing(const glm::dvec3& p, const glm::dvec3& n) const {
        return glm::dot(n, agents::unit_or_zero(c_.model.camera.eye - p));
    }

    /// §6.2.6: drawn where n·l < lt, or n·l < rand(lt, ut) keyed to (stroke, point).
    bool lit_out(const StrokeFamily& fam, double w, std::uint64_t key, std::uint64_t point) const {
        if (!fam.lighting.enabled) return false;
        if (w < fam.lighting.lower) return false;
        const double r = fam.lighting.lower +
                         (fam.lighting.upper - fam.lighting.lower) * keyed_uniform(c_.seed, key, point, 0x119);
        return !(w < r);
    }

    /// §6.2.5: near the silhouette a stroke stays with probability |n·v| / prune.
    bool pruned(const StrokeFamily& fam, double nv, std::uint64_t key, std::uint64_t point) const {
        if (fam.silhouette_prune <= 0.0 || nv >= fam.silhouette_prune) return false;
        return keyed_uniform(c_.seed, key, point, 0x5a) >= std::max(nv, 0.0) / fam.silhouette_prune;
    }

    void add_strokes(const Seed& s, std::uint64_t member, Path p) {
        const StrokeFamily& fam = o_.strokes[s.family];
        if (p.points.empty()) return;
        const std::uint64_t key = (static_cast<std::uint64_t>(s.family) << 48) ^ (s.key << 8) ^ member;
        auto emit = [&](std::size_t a, std::size_t b, std::uint64_t part) {  // points [a, b)
            if (b <= a) return;
            Stroke st;
            st.style = fam.style;
            // Seek strokes: the two guides (keys 0 and 1) seek, the strokes
            // laid between them are "between".
            st.direction = fam.seeds == StrokeSeeds::seek ? (s.key >= 2 ? StrokeDirection::between : StrokeDirection::seek)
                                                          : fam.direction;
            const bool dots = fam.style == StrokeStyle::dotted || fam.style == StrokeStyle::stipple;
            const std::size_t mid = (a + b) / 2;
            st.light = light(p.points[mid], p.normals[mid]);
            if (!dots) {
                if (b - a < 2) return;
                if (facing(p.points[mid], p.normals[mid]) <= 0.0) return;  // back-facing
                const std::uint64_t k = key * 1315423911ull + part;
                if (fam.seeds != StrokeSeeds::seek &&
                    (lit_out(fam, st.light, k, 0) || pruned(fam, facing(p.points[mid], p.normals[mid]), k, 0)))
                    return;
                st.points.assign(p.points.begin() + static_cast<std::ptrdiff_t>(a), p.points.begin() + static_cast<std::ptrdiff_t>(b));
                st.normals.assign(p.normals.begin() + static_cast<std::ptrdiff_t>(a), p.normals.begin() + static_cast<std::ptrdiff_t>(b));
            } else {
                // Dots: each point chosen on its own by the lighting (darker:
                // denser, §6.2.2 with §6.2.6).
                for (std::size_t i = a; i < b; ++i) {
                    const double nv = facing(p.points[i], p.normals[i]);
                    if (nv <= 0.0) continue;
                    const double w = light(p.points[i], p.normals[i]);
                    if (lit_out(fam, w, key, i) || pruned(fam, nv, key, i)) continue;
                    st.points.push_back(p.points[i]);
                    st.normals.push_back(p.normals[i]);
                }
                if (st.points.empty()) return;
            }
            if (fam.style == StrokeStyle::curved && st.points.size() >= 2) {
                const std::size_t m = st.points.size() / 2;
                const glm::dvec3 dir = agents::unit_or_zero(st.points.back() - st.points.front());
                st.curvature = agents::normal_curvature(c_.evaluator().curvature(st.points[m]), dir);
            }
            for (const glm::dvec3& q : st.points) density_[s.family].add(q);
            st.id = static_cast<std::uint32_t>(out_.strokes.size());
            out_.strokes.push_back(std::move(st));
        };
        const std::size_t n = p.points.size();
        if (fam.every == 0) {
            emit(0, n, 0);
            return;
        }
        // Every n-th step with m either side, from a start keyed to the stroke (§6.2.3, §6.2.5).
        const std::size_t first = static_cast<std::size_t>(keyed_uniform(c_.seed, key, 0, 0x0ff) * static_cast<double>(fam.every));
        std::uint64_t part = 0;
        for (std::size_t i = first; i < n; i += fam.every) {
            const std::size_t a = i >= fam.half ? i - fam.half : 0;
            emit(a, std::min(n, i + fam.half + 1), part++);
        }
    }

    // --- Visibility and shading -----------------------------------------------------

    void mark_visible() {
        auto& strokes = out_.strokes;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, strokes.size(), 16), [&](const auto& r) {
            field::Evaluator& ev = c_.evaluator();
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                Stroke& st = strokes[i];
                st.visible.assign(st.points.size(), false);
                for (std::size_t k = 0; k < st.points.size(); ++k)
                    st.visible[k] = facing(st.points[k], st.normals[k]) > 0.0 && c_.visibility.visible(ev, st.points[k]);
            }
        });
    }

    void shade() {
        ShadingRequest req = o_.shading;
        if (o_.shade_by_attr) {
            const std::vector<std::string> labels = engine::labels(c_.model);
            for (std::size_t i = 0; i < labels.size(); ++i)
                req.primitives.push_back({std::nullopt, labels[i], palette_colour(i), true});
        }
        if (o_.shade_silhouettes)
            for (const blackboard::FeatureLine& l : c_.lines)
                if (l.kind == blackboard::FeatureKind::silhouette && !l.points.empty())
                    req.lines.push_back({l.points, *o_.shade_silhouettes, o_.shade_neighbourhood});
        if (req.lines.empty() && req.primitives.empty()) return;
        // Reaches are in the run's voxels, whatever the mesh's resolution.
        out_.shading = engine::shade(c_.field, c_.model.camera, mesh_, glm::dvec3(c_.voxel), req, c_.evaluator,
                                     c_.visibility);
    }

    const IllustrationContext& c_;
    const IllustrationOptions& o_;
    std::vector<glm::dvec3> lights_;
    blackboard::Mesh mesh_;
    std::vector<agents::StrokeDensity> density_;
    std::vector<agents::SteeringSettings> steering_;
    std::vector<agents::TraceSettings> trace_;
    std::map<std::size_t, std::vector<std::vector<glm::dvec3>>> seek_paths_;
    bool between_done_ = false;
    Illustration out_;
};

}  // namespace

void check_illustration(const IllustrationOptions& options, const field::Model& model, const field::Field& field) {
    if (options.batch < 1) throw IllustrationError("batch: expected at least 1");
    if (options.resolution < 0 || options.resolution > 1024)
        throw IllustrationError("resolution: expected 0 (twice the run's) or from 1 to 1024, got " +
                                std::to_string(options.resolution));
    for (std::size_t i = 0; i < options.strokes.size(); ++i) Stage::check(options.strokes[i], i);
    if (options.shading.lines.empty() && options.shading.primitives.empty()) return;
    field::Evaluator ev(field);
    try {
        check_request(field, model.camera, options.shading, ev);
    } catch (const std::invalid_argument& e) {
        throw IllustrationError(std::string("shading.") + e.what());
    }
}

Illustration illustrate(const IllustrationContext& context, const IllustrationOptions& options) {
    return Stage(context, options).run();
}

}  // namespace smarticles::engine
