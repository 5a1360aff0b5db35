#include "engine/batch.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>

namespace smarticles::engine {

std::vector<Task> choose_batch(TaskList& list, const agents::TracedIndex& traced, const BatchRules& rules,
                               std::size_t limit) {
    std::vector<Task> batch;
    const std::size_t most = std::min(rules.size, limit);
    const std::vector<std::size_t>& order = list.order();
    // Whether a committed line covers each candidate: the checks read only
    // committed lines and do not change within the choice, so they run in
    // parallel, a block of the list at a time as the walk reaches it.
    constexpr std::size_t kBlock = 1024;
    std::vector<signed char> covered(order.size(), -1);
    auto is_covered = [&](std::size_t q) {
        if (covered[q] < 0) {
            const std::size_t end = std::min(order.size(), q + kBlock);
            tbb::parallel_for(tbb::blocked_range<std::size_t>(q, end, 64), [&](const tbb::blocked_range<std::size_t>& r) {
                for (std::size_t u = r.begin(); u != r.end(); ++u) {
                    Candidate& c = list[order[u]];
                    const blackboard::FeatureKind kind = c.behaviour->kind;
                    // A small feature's candidate: covered within three
                    // quarters of its step (2 × scale), so that one between
                    // two points of a line traced at that step counts.
                    double radius = c.scale > 0.0 ? std::min(1.5 * c.scale, rules.covered_radius(kind))
                                                  : rules.covered_radius(kind);
                    if (c.covered > 0.0) radius = std::min(radius, c.covered);
                    bool near = !c.done && traced.near(kind, c.point, radius);
                    // A line passes; is it its own part's?
                    if (near && rules.parts_at && rules.other_part_radius)
                        if (const std::optional<double> other = rules.other_part_radius(kind)) {
                            if (!c.parts) c.parts = rules.parts_at(kind, c.point);
                            near = traced.near(kind, c.point, radius, glm::dvec3(0.0), agents::OnPart::on(*c.parts, *other));
                        }
                    covered[u] = static_cast<signed char>(near);
                }
            });
        }
        return covered[q] == 1;
    };
    for (const double radius : {rules.exclusion, rules.fill_exclusion}) {
        if (batch.size() >= rules.few) break;
        for (std::size_t q = 0; q < order.size(); ++q) {
            if (batch.size() >= most) break;
            const std::size_t i = order[q];
            const Candidate& c = list[i];
            if (c.done) continue;
            if (is_covered(q)) {  // already traced: skip
                list.mark_done(i);
                continue;
            }
            const blackboard::FeatureKind kind = c.behaviour->kind;
            const bool crowded = std::any_of(batch.begin(), batch.end(), [&](const Task& t) {
                return t.behaviour->kind == kind && glm::length(t.seed - c.point) < radius;
            });
            if (crowded) continue;
            list.mark_done(i);
            batch.push_back({c.behaviour, c.point, c.priority, c.first_priority, 0, c.scale, c.parts, nullptr, {}});
        }
    }
    return batch;
}

}  // namespace smarticles::engine
