#include "engine/task_list.hpp"

#include "engine/line_linking.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>

namespace smarticles::engine {

void TaskList::add(const agents::BehaviourInfo& behaviour, const glm::dvec3& p, double scale,
                   std::optional<agents::LineParts> parts, double covered) {
    push(behaviour, p, refined_scale(behaviour, p, scale), parts, covered);
}

void TaskList::push(const agents::BehaviourInfo& behaviour, const glm::dvec3& p, double scale,
                    std::optional<agents::LineParts> parts, double covered) {
    const std::size_t i = all_.size();
    Candidate c;
    c.behaviour = &behaviour;
    c.point = p;
    c.order = i;
    c.scale = scale;
    c.parts = parts;
    c.covered = covered;
    all_.push_back(c);
    order_.push_back(i);
    grid_.bin(p).push_back(i);
}

double TaskList::refined_scale(const agents::BehaviourInfo& behaviour, const glm::dvec3& p, double scale) const {
    refinements_.around(p, [&](const std::vector<Refinement>& cell) {
        for (const Refinement& r : cell)
            if (r.behaviour == &behaviour && glm::length(r.point - p) <= r.radius)
                scale = scale > 0.0 ? std::min(scale, r.scale) : r.scale;
    });
    return scale;
}

void TaskList::add_small_features(std::span<const agents::BehaviourInfo* const> refined,
                                  const agents::BehaviourInfo& behaviour, std::span<const glm::dvec3> points,
                                  std::span<const double> radii, std::span<const double> scales) {
    if (points.empty()) return;  // no refinement, nothing listed
    // Every refinement first: each candidate listed before takes those
    // that reach it (refine_around's for_each_around, turned round: the
    // candidate looks for the refinements, one candidate per thread) ...
    for (std::size_t q = 0; q < points.size(); ++q)
        for (const agents::BehaviourInfo* t : refined) refinements_.bin(points[q]).push_back({t, points[q], radii[q], scales[q]});
    // (A refinement of an earlier call reaching it again changes nothing:
    // the least scale is the same.)
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, all_.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            Candidate& c = all_[i];
            if (c.done) continue;
            bool reached = false;
            refinements_.around(c.point, [&](const std::vector<Refinement>& cell) {
                for (const Refinement& f : cell)
                    if (f.behaviour == c.behaviour && glm::length(c.point - f.point) <= f.radius) {
                        c.scale = c.scale > 0.0 ? std::min(c.scale, f.scale) : f.scale;
                        reached = true;
                    }
            });
            if (reached) c.clear_at = 0;  // its covered radius changed
        }
    });
    // ... and each new candidate all of them (add's own scan), found in
    // parallel and listed in order.
    std::vector<double> scale(points.size());
    tbb::parallel_for(std::size_t{0}, points.size(),
                      [&](std::size_t q) { scale[q] = refined_scale(behaviour, points[q], scales[q]); });
    for (std::size_t q = 0; q < points.size(); ++q) push(behaviour, points[q], scale[q]);
}

void TaskList::mark_done(std::size_t i) {
    if (!all_[i].done) ++done_;
    all_[i].done = true;
}

void TaskList::refresh(const blackboard::Blackboard& board) {
    // Only the candidates whose Φ changed (after a commit, those near where
    // the work was) and the new ones move: the others keep their order,
    // and the moved ones, sorted, are merged in. The same list as sorting
    // all of them, in one pass instead of a sort.
    // Each open candidate's place in the order as a value (rank, Φ, age):
    // the sort and the merge compare these side by side, not through the
    // candidates. The candidates themselves (scattered in memory) are read
    // only in the parallel pass, which also drops the done ones.
    entries_.resize(order_.size());
    moved_.assign(order_.size(), 0);
    // A read is a few nanoseconds: a list of fewer than 16 384 is read by
    // one thread, which does not wake the others.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order_.size(), 16384), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t q = r.begin(); q != r.end(); ++q) {
            Candidate& c = all_[order_[q]];
            if (c.done) {
                moved_[q] = kDropped;
                continue;
            }
            const double before = c.priority;
            if (!c.voxel) c.voxel = board.find(board.key_of(c.point));
            if (c.voxel) c.priority = c.voxel->priority.phi;
            if (!c.refreshed) c.first_priority = c.priority;
            moved_[q] = !c.refreshed || c.priority != before ? kMoved : kStays;
            c.refreshed = true;
            entries_[q] = {c.behaviour->rank, c.priority, c.order, order_[q]};
        }
    });
    // A strict total order (age breaks ties): the same list for any threads.
    auto before = [](const Entry& x, const Entry& y) {
        if (x.rank != y.rank) return x.rank < y.rank;
        if (x.priority != y.priority) return x.priority > y.priority;
        return x.age < y.age;
    };
    stay_.clear();
    move_.clear();
    for (std::size_t q = 0; q < order_.size(); ++q)
        if (moved_[q] != kDropped) (moved_[q] == kMoved ? move_ : stay_).push_back(entries_[q]);
    tbb::parallel_sort(move_.begin(), move_.end(), before);
    entries_.resize(stay_.size() + move_.size());
    std::merge(stay_.begin(), stay_.end(), move_.begin(), move_.end(), entries_.begin(), before);
    order_.resize(entries_.size());
    for (std::size_t q = 0; q < order_.size(); ++q) order_[q] = entries_[q].index;
}

template <class F>
void TaskList::for_each_around(const agents::BehaviourInfo* behaviour, const glm::dvec3& p, double radius, F&& f) {
    grid_.around(p, [&](const std::vector<std::size_t>& cell) {
        for (const std::size_t i : cell)
            if (!all_[i].done && all_[i].behaviour == behaviour && glm::length(all_[i].point - p) <= radius) f(i);
    });
}

void TaskList::mark_around(const agents::BehaviourInfo* behaviour, const glm::dvec3& p, double radius, double scale) {
    for_each_around(behaviour, p, radius, [&](std::size_t i) {
        // A point identified on its line fails with the seed only as close
        // as a line would cover it.
        const Candidate& c = all_[i];
        const double d = glm::length(c.point - p);
        if (c.covered > 0.0 && d > c.covered) return;
        // A small feature's candidate (a wheel's rim beside the hub where a
        // task at the run's step found nothing) is its own.
        if (c.scale > 0.0 && (scale <= 0.0 || c.scale < scale) && d > 2.0 * c.scale) return;
        mark_done(i);
    });
}

void TaskList::refine_around(const agents::BehaviourInfo* behaviour, const glm::dvec3& p, double radius, double scale) {
    refinements_.bin(p).push_back({behaviour, p, radius, scale});
    for_each_around(behaviour, p, radius, [&](std::size_t i) {
        Candidate& c = all_[i];
        c.scale = c.scale > 0.0 ? std::min(c.scale, scale) : scale;
        c.clear_at = 0;  // its covered radius changed
    });
}

std::vector<blackboard::VoxelKey> under_sampled(const blackboard::Blackboard& board,
                                                const std::vector<blackboard::VoxelKey>& keys,
                                                const std::vector<char>& explored, std::size_t limit) {
    std::vector<std::pair<double, std::size_t>> open;
    for (std::size_t i = 0; i < keys.size(); ++i) {
        if (explored[i]) continue;
        board.read(keys[i], [&](const blackboard::Voxel& v) {
            if (v.tallies.samples == 0 && !v.vertices.empty()) open.push_back({-v.priority.phi, i});
        });
    }
    const std::size_t n = std::min(limit, open.size());
    std::partial_sort(open.begin(), open.begin() + static_cast<std::ptrdiff_t>(n), open.end());
    std::vector<blackboard::VoxelKey> out;
    for (std::size_t q = 0; q < n; ++q) out.push_back(keys[open[q].second]);
    return out;
}

}  // namespace smarticles::engine
