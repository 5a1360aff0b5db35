#include "engine/batch.hpp"

#include <algorithm>

namespace smarticles::engine {

std::vector<Task> choose_batch(TaskList& list, const agents::TracedIndex& traced, const BatchRules& rules,
                               std::size_t limit) {
    std::vector<Task> batch;
    const std::size_t most = std::min(rules.size, limit);
    for (const double radius : {rules.exclusion, rules.fill_exclusion}) {
        if (batch.size() >= rules.few) break;
        for (const std::size_t i : list.order()) {
            if (batch.size() >= most) break;
            const Candidate& c = list[i];
            if (c.done) continue;
            const blackboard::FeatureKind kind = c.behaviour->kind;
            // A small feature's candidate: covered within three quarters of
            // its step (2 × scale), so that one between two points of a line
            // traced at that step counts.
            const double covered =
                c.scale > 0.0 ? std::min(1.5 * c.scale, rules.covered_radius(kind)) : rules.covered_radius(kind);
            if (traced.near(kind, c.point, covered)) {  // already traced: skip
                list.mark_done(i);
                continue;
            }
            const bool crowded = std::any_of(batch.begin(), batch.end(), [&](const Task& t) {
                return t.behaviour->kind == kind && glm::length(t.seed - c.point) < radius;
            });
            if (crowded) continue;
            list.mark_done(i);
            batch.push_back({c.behaviour, c.point, c.priority, c.first_priority, 0, c.scale, nullptr, {}});
        }
    }
    return batch;
}

}  // namespace smarticles::engine
