#include "engine/batch.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <limits>

namespace smarticles::engine {

LineStamps::LineStamps(const field::Box& bounds, double cell, double reach, std::size_t max_cells)
    : lo_(bounds.lo), cell_(cell), reach_(reach) {
    if (bounds.empty() || !(cell > 0.0)) return;
    const glm::dvec3 n = glm::ceil(bounds.extent() / cell) + 1.0;
    if (!(n.x * n.y * n.z * blackboard::kFeatureKinds <= static_cast<double>(max_cells))) return;
    dims_ = glm::ivec3(n);
    stamps_.assign(blackboard::kFeatureKinds * static_cast<std::size_t>(dims_.x) * dims_.y * dims_.z, 0);
}

glm::ivec3 LineStamps::cell_of(const glm::dvec3& p) const {
    const glm::dvec3 c = glm::floor((p - lo_) / cell_);
    return glm::clamp(glm::ivec3(glm::clamp(c, glm::dvec3(-1.0), glm::dvec3(dims_))), glm::ivec3(0), dims_ - 1);
}

std::size_t LineStamps::index(blackboard::FeatureKind kind, const glm::ivec3& c) const {
    return ((static_cast<std::size_t>(kind) * dims_.z + c.z) * dims_.y + c.y) * dims_.x + c.x;
}

void LineStamps::stamp(blackboard::FeatureKind kind, const field::Box& line_box, std::uint64_t epoch) {
    if (stamps_.empty() || line_box.empty()) return;
    if (epoch >= std::numeric_limits<std::uint32_t>::max()) {  // beyond what a cell holds: off
        stamps_ = {};
        return;
    }
    const field::Box wide = line_box.inflated(reach_);
    const glm::ivec3 a = cell_of(wide.lo), b = cell_of(wide.hi);
    for (int k = a.z; k <= b.z; ++k)
        for (int j = a.y; j <= b.y; ++j)
            for (int i = a.x; i <= b.x; ++i) {
                std::uint32_t& s = stamps_[index(kind, {i, j, k})];
                s = std::max(s, static_cast<std::uint32_t>(epoch));
            }
}

std::uint64_t LineStamps::at(blackboard::FeatureKind kind, const glm::dvec3& p) const {
    if (stamps_.empty()) return ~std::uint64_t{0};
    return stamps_[index(kind, cell_of(p))];
}

namespace {

/// |a − b| < r, as glm::length(a − b) < r decides it, without the square
/// root where the squares are clear of rounding (the walk's crowding test
/// runs some fourteen million times on 2 000 balls).
bool closer_than(const glm::dvec3& a, const glm::dvec3& b, double r) {
    const glm::dvec3 d = a - b;
    const double d2 = glm::dot(d, d), r2 = r * r;
    if (d2 < r2 * (1.0 - 1e-9)) return true;
    if (d2 > r2 * (1.0 + 1e-9)) return false;
    return glm::length(d) < r;
}

}  // namespace

std::vector<Task> choose_batch(TaskList& list, const agents::TracedIndex& traced, const BatchRules& rules,
                               std::size_t limit) {
    std::vector<Task> batch;
    const std::size_t most = std::min(rules.size, limit);
    const std::vector<std::size_t>& order = list.order();
    // Whether a committed line covers each candidate: the checks read only
    // committed lines and do not change within the choice, so they run in
    // parallel, a block of the list at a time as the walk reaches it.
    // The blocks grow (1 024, 2 048, 4 096 candidates): a batch that
    // fills early checks few beyond what it walked, one that walks the
    // whole list (most of it crowded out) starts few parallel loops.
    // The checks also copy what the walk reads of each candidate into
    // an array in the walk's order: the walk, on one thread, then reads
    // memory in sequence instead of the candidates where they lie.
    struct Walked {
        glm::dvec3 point;
        double scale;
        std::size_t kind;
        bool done, covered;
    };
    std::vector<Walked> walked(order.size());
    std::size_t checked = 0, block = 1024;
    auto check_through = [&](std::size_t q) {
        if (q < checked) return;
        const std::size_t end = std::min(order.size(), q + block);
        block = std::min<std::size_t>(2 * block, 4096);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(q, end, 128), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t u = r.begin(); u != r.end(); ++u) {
                Candidate& c = list[order[u]];
                const blackboard::FeatureKind kind = c.behaviour->kind;
                Walked& w = walked[u];
                w = {c.point, c.scale, static_cast<std::size_t>(kind), c.done, false};
                if (c.done) continue;
                // Not covered before, and no line committed near since.
                if (rules.stamps && c.clear_at > 0 && rules.stamps->at(kind, c.point) < c.clear_at) continue;
                // A small feature's candidate: covered within three
                // quarters of its step (2 × scale), so that one between
                // two points of a line traced at that step counts.
                double radius = c.scale > 0.0 ? std::min(1.5 * c.scale, rules.covered_radius(kind))
                                              : rules.covered_radius(kind);
                double past_end = std::numeric_limits<double>::infinity();
                bool own_part = false;
                if (c.covered > 0.0) {
                    radius = std::min(radius, c.covered);
                    if (rules.noticed_past_end)
                        if (const std::optional<double> e = rules.noticed_past_end(kind)) {
                            past_end = *e;
                            own_part = true;
                        }
                }
                bool near = traced.near(kind, c.point, radius, glm::dvec3(0.0), std::nullopt, past_end);
                // A line passes; is it its own part's?
                if (near && rules.parts_at && rules.other_part_radius)
                    if (const std::optional<double> other = rules.other_part_radius(kind)) {
                        if (!c.parts) c.parts = rules.parts_at(kind, c.point);
                        const agents::OnPart on = agents::OnPart::on(*c.parts, own_part ? 0.0 : *other);
                        near = traced.near(kind, c.point, radius, glm::dvec3(0.0), on, past_end);
                    }
                w.covered = near;
                if (!near && rules.stamps) c.clear_at = rules.epoch;
            }
        });
        checked = end;
    };
    // The batch's seeds by kind, side by side (the walk compares most of
    // the list with them).
    std::array<std::vector<glm::dvec3>, blackboard::kFeatureKinds> seeds;
    std::array<std::vector<double>, blackboard::kFeatureKinds> scales;
    for (const bool filling : {false, true}) {
        const double radius = filling ? rules.fill_exclusion : rules.exclusion;
        if (batch.size() >= rules.few) break;
        for (std::size_t q = 0; q < order.size(); ++q) {
            if (batch.size() >= most) break;
            check_through(q);
            Walked& w = walked[q];
            if (w.done) continue;
            if (w.covered) {  // already traced: skip
                list.mark_done(order[q]);
                w.done = true;
                continue;
            }
            const std::vector<glm::dvec3>& near = seeds[w.kind];
            const std::vector<double>& near_scales = scales[w.kind];
            bool crowded = false;
            for (std::size_t k = 0; k < near.size() && !crowded; ++k) {
                // When filling, two small features' seeds crowd each other
                // only within six of their own steps (2 × scale each).
                const double r = filling && w.scale > 0.0 && near_scales[k] > 0.0
                                     ? std::min(radius, 12.0 * std::max(w.scale, near_scales[k]))
                                     : radius;
                crowded = closer_than(near[k], w.point, r);
            }
            if (crowded) continue;
            const std::size_t i = order[q];
            const Candidate& c = list[i];
            list.mark_done(i);
            w.done = true;
            seeds[w.kind].push_back(c.point);
            scales[w.kind].push_back(c.scale);
            batch.push_back({c.behaviour, c.point, c.priority, c.first_priority, 0, c.scale, c.parts, nullptr, {}});
        }
    }
    return batch;
}

}  // namespace smarticles::engine

