#include "agents/smarticle.hpp"

#include <algorithm>
#include <cmath>

namespace smarticles::agents {

std::size_t TracedIndex::KeyHash::operator()(const Key& k) const {
    std::uint64_t h = static_cast<std::uint64_t>(k.i) * 73856093ull ^ static_cast<std::uint64_t>(k.j) * 19349663ull ^
                      static_cast<std::uint64_t>(k.k) * 83492791ull ^ k.kind;
    h ^= h >> 29;
    return static_cast<std::size_t>(h * 0xbf58476d1ce4e5b9ull);
}

TracedIndex::Key TracedIndex::key(FeatureKind kind, const glm::dvec3& p) const {
    const glm::dvec3 c = glm::floor(p / cell_);
    return {static_cast<std::int64_t>(c.x), static_cast<std::int64_t>(c.y), static_cast<std::int64_t>(c.z),
            static_cast<std::uint8_t>(kind)};
}

TracedIndex::TracedIndex(double cell, const field::Box& bounds, std::size_t max_cells) : cell_(cell) {
    if (bounds.empty() || !(cell > 0.0)) return;
    const glm::dvec3 lo = glm::floor(bounds.lo / cell) - 1.0, hi = glm::floor(bounds.hi / cell) + 1.0;
    const glm::dvec3 n = hi - lo + 1.0;
    if (!(n.x * n.y * n.z * static_cast<double>(blackboard::kFeatureKinds) <= static_cast<double>(max_cells))) return;
    for (int a = 0; a < 3; ++a) {
        lo_[a] = static_cast<std::int64_t>(lo[a]);
        dims_[a] = static_cast<std::int64_t>(n[a]);
    }
    dense_.assign(static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]) * blackboard::kFeatureKinds, 0);
}

std::size_t TracedIndex::dense_index(const Key& k) const {
    const std::int64_t i = k.i - lo_[0], j = k.j - lo_[1], l = k.k - lo_[2];
    if (dense_.empty() || i < 0 || j < 0 || l < 0 || i >= dims_[0] || j >= dims_[1] || l >= dims_[2])
        return static_cast<std::size_t>(-1);
    return static_cast<std::size_t>(((k.kind * dims_[2] + l) * dims_[1] + j) * dims_[0] + i);
}

const std::vector<TracedIndex::Entry>* TracedIndex::find(const Key& k) const {
    if (const std::size_t d = dense_index(k); d != static_cast<std::size_t>(-1))
        return dense_[d] != 0 ? &slots_[dense_[d] - 1] : nullptr;
    auto it = cells_.find(k);
    return it == cells_.end() ? nullptr : &it->second;
}

std::vector<TracedIndex::Entry>& TracedIndex::at(const Key& k) {
    if (const std::size_t d = dense_index(k); d != static_cast<std::size_t>(-1)) {
        if (dense_[d] == 0) {
            slots_.emplace_back();
            dense_[d] = static_cast<std::uint32_t>(slots_.size());
        }
        return slots_[dense_[d] - 1];
    }
    return cells_[k];
}

void TracedIndex::add(FeatureKind kind, const glm::dvec3& p, const glm::dvec3& tangent) {
    at(key(kind, p)).push_back({p, tangent, p, LineParts{}, false});
}

void TracedIndex::add(FeatureKind kind, const std::vector<glm::dvec3>& points, std::span<const LineParts> parts,
                      double end_reach) {
    const bool with_parts = parts.size() == points.size();
    // Each end's way out: from the line a quarter of the reach back (the
    // last segment alone may be a bisection's sliver), and how far along
    // the line each point lies from either end.
    std::vector<double> from_first, from_last;
    std::uint32_t ends[2] = {kNoEnd, kNoEnd};
    if (end_reach > 0.0 && points.size() >= 2) {
        from_first.assign(points.size(), 0.0);
        from_last.assign(points.size(), 0.0);
        for (std::size_t i = 1; i < points.size(); ++i)
            from_first[i] = from_first[i - 1] + glm::length(points[i] - points[i - 1]);
        for (std::size_t i = points.size() - 1; i-- > 0;)
            from_last[i] = from_last[i + 1] + glm::length(points[i + 1] - points[i]);
        auto end_at = [&](std::size_t end, std::size_t back) {
            if (const glm::dvec3 out = unit_or_zero(points[end] - points[back]); glm::dot(out, out) > 0.0) {
                ends_.push_back({points[end], out});
                return static_cast<std::uint32_t>(ends_.size() - 1);
            }
            return kNoEnd;
        };
        const std::size_t last = points.size() - 1;
        std::size_t i = 0, j = last;
        while (i < last && from_first[i] < 0.25 * end_reach) ++i;
        while (j > 0 && from_last[j] < 0.25 * end_reach) --j;
        ends[0] = end_at(0, i);
        ends[1] = end_at(last, j);
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
        const glm::dvec3& a = points[i > 0 ? i - 1 : i];
        const glm::dvec3& b = points[i + 1 < points.size() ? i + 1 : i];
        Entry e{points[i], unit_or_zero(b - a), b, with_parts ? parts[i] : LineParts{}, with_parts};
        if (!from_first.empty()) {
            if (from_first[i] <= end_reach) e.ends[0] = ends[0];
            if (from_last[i] <= end_reach) e.ends[1] = ends[1];
        }
        at(key(kind, points[i])).push_back(e);
        longest_ = std::max(longest_, glm::length(b - points[i]));
    }
}

bool TracedIndex::past(const Entry& e, const glm::dvec3& p, double past_end) const {
    for (const std::uint32_t k : e.ends)
        if (k != kNoEnd && glm::dot(p - ends_[k].position, ends_[k].out) > past_end) return true;
    return false;
}

template <class Distance>
bool TracedIndex::any_within(FeatureKind kind, const glm::dvec3& p, double radius, double reach,
                             const glm::dvec3& direction, const std::optional<OnPart>& on, double past_end,
                             Distance distance) const {
    const glm::dvec3 d = unit_or_zero(direction);
    const bool directed = glm::dot(d, d) > 0.0;
    constexpr double kCos30 = 0.8660254037844387;
    // Only the cells the ball of `reach` around p overlaps.
    const Key lo = key(kind, p - reach), hi = key(kind, p + reach);
    for (std::int64_t k = lo.k; k <= hi.k; ++k)
        for (std::int64_t j = lo.j; j <= hi.j; ++j)
            for (std::int64_t i = lo.i; i <= hi.i; ++i) {
                const std::vector<Entry>* cell = find({i, j, k, lo.kind});
                if (!cell) continue;
                for (const Entry& e : *cell) {
                    const double r = distance(e);
                    if (r > radius) continue;
                    if (on && e.has_parts && !on->matches(e.parts) && r > on->other_radius) continue;
                    if (past_end < std::numeric_limits<double>::infinity() && past(e, p, past_end)) continue;
                    if (!directed || glm::dot(e.tangent, e.tangent) == 0.0 || std::abs(glm::dot(e.tangent, d)) >= kCos30)
                        return true;
                }
            }
    return false;
}

bool TracedIndex::near(FeatureKind kind, const glm::dvec3& p, double radius, const glm::dvec3& direction,
                       const std::optional<OnPart>& on, double past_end) const {
    return any_within(kind, p, radius, radius, direction, on, past_end,
                      [&](const Entry& e) { return glm::length(e.position - p); });
}

bool TracedIndex::near_line(FeatureKind kind, const glm::dvec3& p, double radius, const glm::dvec3& direction,
                            const std::optional<OnPart>& on) const {
    // A segment that passes within radius of p starts within radius plus
    // the longest segment of it.
    return any_within(kind, p, radius, radius + longest_, direction, on, std::numeric_limits<double>::infinity(),
                      [&](const Entry& e) { return distance_to_segment(p, e.position, e.next); });
}

std::string_view to_string(Action a) {
    switch (a) {
    case Action::move: return "move";
    case Action::stop: return "stop";
    case Action::report: return "report";
    case Action::communicate: return "communicate";
    case Action::identify_feature: return "identify feature point";
    }
    return "?";
}

std::string_view to_string(Termination t) {
    switch (t) {
    case Termination::none: return "none";
    case Termination::looped: return "looped";
    case Termination::lost: return "lost";
    case Termination::hit_crease: return "hit a crease";
    case Termination::hit_traced: return "hit a traced line";
    case Termination::feature_ended: return "feature ended";
    case Termination::max_steps: return "max steps";
    case Termination::left_model: return "left the model";
    case Termination::reached_sampled: return "reached a sampled voxel";
    case Termination::met_task: return "met another task";
    case Termination::done: return "done";
    }
    return "?";
}

Smarticle::Smarticle(std::uint64_t id, blackboard::Blackboard& board, const TracedIndex& traced,
                     field::Evaluator& evaluator)
    : id_(id), board_(board), traced_(traced), ev_(&evaluator) {}

Smarticle::Smarticle(std::uint64_t id, blackboard::Blackboard& board, const TracedIndex& traced)
    : id_(id), board_(board), traced_(traced), ev_(nullptr) {}

void Smarticle::assign(field::Evaluator& evaluator, std::uint64_t task, std::uint32_t member) {
    ev_ = &evaluator;
    order_base_ = inbox_order(task, member);
    sequence_ = 0;
    mates_.clear();
    history_.clear();
    own_cells_.clear();
    noticed_.clear();
    told_.reset();
    segment_begin_ = 0;
    turned_at_ = 0;
    travelled_ = 0.0;
    in_voxel_ = false;
    std::vector<Decision>* trace = log_.trace;
    log_ = {};
    log_.trace = trace;
}

std::uint64_t Smarticle::own_cell(const glm::dvec3& p, int di, int dj, int dk) const {
    const double cell = std::max(criteria.loop_radius, 1e-12);
    const auto c = glm::floor(p / cell);
    return blackboard::grid_point(static_cast<std::int32_t>(c.x) + di, static_cast<std::int32_t>(c.y) + dj,
                                  static_cast<std::int32_t>(c.z) + dk);
}

void Smarticle::index_own(std::size_t i) {
    if (criteria.loop_radius > 0.0) own_cells_[own_cell(history_[i].position)].push_back(static_cast<std::uint32_t>(i));
}

SamplePoint Smarticle::record(const SurfacePoint& p) {
    if (!sample_curvature) return {p.position, p.value, p.gradient, 0.0, 0.0};
    const field::Curvature k = ev_->curvature(p.position);
    return {p.position, p.value, p.gradient, k.mean, k.gaussian};
}

// Entering (+1) or leaving (−1) a voxel: a live count, under the shard's
// lock; additions commute, so the count is exact whatever the order.
void Smarticle::enter(const VoxelKey& k, int delta) {
    board_.update(k, [&](blackboard::Voxel& v) { v.tallies.smarticles_present += delta; });
}

void Smarticle::start(const SurfacePoint& p) {
    if (in_voxel_) stop();
    own_cells_.clear();
    history_.clear();
    segment_begin_ = 0;
    turned_at_ = 0;
    travelled_ = 0.0;
    segment_voxel_ = board_.key_of(p.position);
    enter(segment_voxel_, +1);
    in_voxel_ = true;
    history_.push_back(record(p));
    index_own(0);
}

void Smarticle::jump(const SurfacePoint& p) {
    stop();
    travelled_ = 0.0;
    segment_voxel_ = board_.key_of(p.position);
    enter(segment_voxel_, +1);
    in_voxel_ = true;
    segment_begin_ = history_.size();
    turned_at_ = history_.size();
    told_.reset();
    history_.push_back(record(p));
    index_own(history_.size() - 1);
}

bool Smarticle::rival_ahead(const Proposal& proposal) const {
    // The line's point, with the member's own heading (a crease team's
    // members walk beside the line).
    const glm::dvec3& p = proposal.line_point.position;
    const glm::dvec3 heading = unit_or_zero(proposal.point.position - history_.back().position);
    const double own = glm::length(p - criteria.own_seed);
    constexpr double kCos30 = 0.8660254037844386;
    for (const Rival& rival : *criteria.rivals) {
        const glm::dvec3& r = rival.seed;
        if (r == criteria.own_seed || (rival.parts && !rival.parts->has(proposal.line_point.part))) continue;
        const glm::dvec3 to = r - p;
        const double d = glm::length(to);
        if (d <= own + criteria.rival_margin && glm::dot(to, heading) >= kCos30 * d) return true;
    }
    return false;
}

Situation Smarticle::sense(const Proposal& proposal) const {
    Situation s;
    const glm::dvec3& p = proposal.point.position;
    s.voxel = board_.key_of(p);
    s.left_voxel = s.voxel != segment_voxel_;
    // Committed data only: the inbox is not read before the manager's commit.
    s.voxel_known = board_.read(s.voxel, [&](const blackboard::Voxel& v) {
        s.voxel_samples = v.tallies.samples;
        s.voxel_priority = v.priority.phi;
    });
    s.travelled = travelled_ + (history_.empty() ? 0.0 : glm::length(p - history_.back().position));
    s.mates = mates_.size();
    s.mates_informed = mates_.empty() || (told_ && *told_ == p);
    s.noticed = noticed_.size();
    // The line's point against the committed lines (a crease team's
    // members walk beside theirs), with the member's own heading.
    if (criteria.traced_radius > 0.0)
        s.traced_nearby = traced_.near_line(
            kind, proposal.line_point.position, criteria.traced_radius,
            history_.empty() ? glm::dvec3(0.0) : p - history_.back().position,
            criteria.traced_other_part_radius
                ? std::optional<OnPart>(OnPart{proposal.line_point.part, *criteria.traced_other_part_radius})
                : std::nullopt);
    if (criteria.rivals && !history_.empty()) s.rival_ahead = rival_ahead(proposal);
    if (!history_.empty() && criteria.loop_radius > 0.0) {
        const double to_start = glm::length(p - history_.front().position);
        s.own_start_nearby = to_start <= criteria.loop_radius;
        s.nearing_start = s.own_start_nearby && to_start > criteria.loop_radius / 3.0 &&
                          to_start < glm::length(history_.back().position - history_.front().position);
        // Its own earlier steps, leaving out the last few along the path
        // (where it just was) and those within the loop radius of the
        // start (coming back there closes a loop instead: a path whose
        // first steps were short would otherwise run into them before it
        // reached the start). After the turn back to the start the path
        // runs on through the start into the first direction's steps:
        // those next to the start are where it just was too. And only
        // where the path there runs along the step (within 60°, either
        // way): where it crosses its own path the feature goes on (a
        // shell's silhouette that passes its own path at 80° where a spike
        // stands on the body stopped there, two steps short of the
        // crossing; within 30°, as for committed lines, a crease team's
        // sides on a circle of a dozen steps ran past their start).
        const std::size_t n = history_.size();
        const glm::dvec3 start = history_.front().position;
        const glm::dvec3 heading = unit_or_zero(p - history_.back().position);
        auto along = [&](std::size_t i) { return i >= turned_at_ ? n - i : (n - turned_at_) + i; };
        auto runs_along = [&](std::size_t i) {
            // The path's direction at i, from its neighbours on the same leg.
            const std::size_t first = i >= turned_at_ ? turned_at_ : 0, end = i >= turned_at_ ? n : turned_at_;
            const std::size_t a = i > first ? i - 1 : i, b = i + 1 < end ? i + 1 : i;
            const glm::dvec3 t = unit_or_zero(history_[b].position - history_[a].position);
            constexpr double kCos60 = 0.5;
            return glm::dot(t, t) == 0.0 || glm::dot(heading, heading) == 0.0 || std::abs(glm::dot(t, heading)) >= kCos60;
        };
        for (int dk = -1; dk <= 1 && !s.own_path_nearby; ++dk)
            for (int dj = -1; dj <= 1 && !s.own_path_nearby; ++dj)
                for (int di = -1; di <= 1 && !s.own_path_nearby; ++di) {
                    auto it = own_cells_.find(own_cell(p, di, dj, dk));
                    if (it == own_cells_.end()) continue;
                    for (const std::uint32_t i : it->second)
                        if (i > 0 && i != turned_at_ && along(i) > 8 &&
                            glm::length(history_[i].position - p) <= 0.5 * criteria.loop_radius &&
                            glm::length(history_[i].position - start) > criteria.loop_radius && runs_along(i))
                            s.own_path_nearby = true;
                }
    }
    return s;
}

// f_Ag (§4.3.7): the first action that applies, in this order. Feature
// points it noticed are identified first (they stay valid whether it moves
// or not); then the termination criteria; then, before moving, the report
// of the voxel it leaves and its team's information; then the move.
Decision Smarticle::decide(const Situation& sit, const Proposal& proposal) const {
    auto stop_for = [](Termination t, std::string_view why) { return Decision{Action::stop, t, why}; };
    if (sit.noticed > 0) return {Action::identify_feature, Termination::none, "noticed a feature point"};
    if (proposal.ended != Termination::none) return stop_for(proposal.ended, "the behaviour lost its feature");
    if (!proposal.converged) return stop_for(Termination::lost, "the correctors did not converge");
    if (proposal.crease) return stop_for(Termination::hit_crease, "the step crossed a discontinuity");
    if (!criteria.bounds.empty() && !criteria.bounds.contains(proposal.point.position))
        return stop_for(Termination::left_model, "outside the model's bounds");
    // A loop closes at its closest approach to the start: the closing
    // segment then spans at most a third of the loop radius or one step.
    if (sit.own_start_nearby && sit.travelled >= criteria.min_loop_length && !sit.nearing_start)
        return stop_for(Termination::looped, "back at its start");
    if (sit.own_path_nearby) return stop_for(Termination::hit_traced, "ran into its own path");
    if (sit.traced_nearby) return stop_for(Termination::hit_traced, "ran into a committed line");
    if (sit.rival_ahead) return stop_for(Termination::met_task, "reached another task's stretch");
    if (criteria.stop_in_sampled && sit.left_voxel && sit.voxel_samples > 0)
        return stop_for(Termination::reached_sampled, "entered a voxel sampled before");
    if (history_.size() >= criteria.max_steps) return stop_for(Termination::max_steps, "step limit");
    if (sit.left_voxel) return {Action::report, Termination::none, "its path leaves the voxel"};
    if (!sit.mates_informed) return {Action::communicate, Termination::none, "its team moves together"};
    return {Action::move, Termination::none, "on the feature"};
}

void Smarticle::act(const Decision& d, const Proposal& proposal, Situation& sit) {
    ++log_.actions[static_cast<std::size_t>(d.action)];
    if (log_.trace) log_.trace->push_back(d);
    switch (d.action) {
    case Action::identify_feature:
        // Into the inbox of the voxel that holds each point.
        for (const blackboard::FeaturePoint& fp : noticed_) {
            const VoxelKey k = board_.key_of(fp.position);
            const std::uint64_t order = next_order();
            board_.update(k, [&](blackboard::Voxel& v) { v.inbox.points.push_back({order, fp}); });
            log_.touched.push_back(k);
        }
        noticed_.clear();
        sit.noticed = 0;
        break;
    case Action::report:
        // The path leaves the voxel: its sub-segment there (§4.3.1).
        report_segment(segment_begin_, history_.size());
        segment_begin_ = history_.size();
        enter(segment_voxel_, -1);
        segment_voxel_ = sit.voxel;
        enter(segment_voxel_, +1);
        sit.left_voxel = false;
        break;
    case Action::communicate:
        told_ = proposal.point.position;
        sit.mates_informed = true;
        break;
    case Action::move: {
        travelled_ += glm::length(proposal.point.position - history_.back().position);
        ++log_.steps;
        history_.push_back(record(proposal.point));
        index_own(history_.size() - 1);
        break;
    }
    case Action::stop: stop(); break;
    }
}

void Smarticle::stop() {
    if (segment_begin_ < history_.size()) report_segment(segment_begin_, history_.size());
    segment_begin_ = history_.size();
    if (in_voxel_) enter(segment_voxel_, -1);
    in_voxel_ = false;
}

void Smarticle::report_segment(std::size_t begin, std::size_t end) {
    blackboard::PathSegment seg;
    seg.smarticle = id_;
    seg.kind = kind;
    seg.steps.assign(history_.begin() + static_cast<std::ptrdiff_t>(begin),
                     history_.begin() + static_cast<std::ptrdiff_t>(end));
    const std::uint64_t order = next_order();
    board_.update(segment_voxel_, [&](blackboard::Voxel& v) { v.inbox.segments.push_back({order, std::move(seg)}); });
    log_.touched.push_back(segment_voxel_);
}

std::optional<glm::dvec3> Smarticle::told_position() const {
    if (told_) return told_;
    if (history_.empty()) return std::nullopt;
    return history_.back().position;
}

std::optional<glm::dvec3> Smarticle::mate_position(std::size_t mate) const {
    if (mate >= mates_.size()) return std::nullopt;
    return mates_[mate]->told_position();
}

}  // namespace smarticles::agents
