#include "agents/behaviour.hpp"

#include <algorithm>
#include <stdexcept>

namespace smarticles::agents {

namespace {

/// Identifies what a member noticed and has not identified yet: the same
/// decision function, with nothing proposed.
void identify_noticed(Smarticle& m) {
    Situation sit;
    sit.noticed = m.noticed();
    Proposal none;
    while (sit.noticed > 0) {
        const Decision d = m.decide(sit, none);
        if (d.action != Action::identify_feature) break;
        m.act(d, none, sit);
    }
}

// One way of a path: step after step until the team stops.
Termination walk(Team& team, Behaviour& b, std::vector<SurfacePoint>& line) {
    const std::size_t n = team.size();
    std::vector<Proposal> props(n);
    std::vector<Situation> sits(n);
    std::vector<Decision> decisions(n);
    constexpr int kMaxRetries = 64;  // settle() shortens the step each retry; this only bounds a faulty behaviour
    while (true) {
        // Propose, in lockstep: every member from the state at the start of
        // the step; nobody moves before all have proposed.
        Settled settled = Settled::retry;
        for (int r = 0; r < kMaxRetries && settled == Settled::retry; ++r) {
            for (std::size_t i = 0; i < n; ++i) props[i] = b.propose(team, i);
            settled = b.settle(team, props);
        }
        if (settled != Settled::ok && props[0].ended == Termination::none) props[0].ended = Termination::lost;
        if (const Termination own = b.terminates(team, props); own != Termination::none && props[0].ended == Termination::none)
            props[0].ended = own;
        // Sense, decide, act: each member, the leader first, acts until it
        // decides to move or to stop; the team stops as soon as one member
        // decides to, and moves only when every member decided to move.
        bool stop = false;
        Termination why = Termination::none;
        for (std::size_t i = 0; i < n && !stop; ++i) {
            sits[i] = team[i].sense(props[i]);
            for (std::size_t k = 0; k <= kActions; ++k) {
                decisions[i] = team[i].decide(sits[i], props[i]);
                if (decisions[i].action == Action::move || decisions[i].action == Action::stop) break;
                team[i].act(decisions[i], props[i], sits[i]);
            }
            if (decisions[i].action == Action::stop && !stop) {
                stop = true;
                why = decisions[i].stop;
            }
        }
        if (stop) {
            if (why == Termination::looped) line.push_back(props[0].line_point);  // the last point before the start
            return why;
        }
        for (std::size_t i = 0; i < n; ++i) team[i].act(decisions[i], props[i], sits[i]);
        line.push_back(props[0].line_point);
        b.moved(team, props);
    }
}

}  // namespace

TraceOutcome run_team(Team& team, Behaviour& b, const glm::dvec3& seed) {
    TraceOutcome out;
    std::vector<const Smarticle*> all;
    for (std::size_t i = 0; i < team.size(); ++i) all.push_back(&team[i]);
    for (std::size_t i = 0; i < team.size(); ++i) {
        std::vector<const Smarticle*> mates;
        for (std::size_t j = 0; j < team.size(); ++j)
            if (j != i) mates.push_back(all[j]);
        team[i].set_team(std::move(mates));
    }
    const std::optional<SurfacePoint> first = b.begin(team, seed);
    if (!first) {
        out.forward = out.backward = Termination::lost;
        for (std::size_t i = 0; i < team.size(); ++i) identify_noticed(team[i]);
        return out;
    }
    std::vector<SurfacePoint> fwd, bwd;
    out.forward = walk(team, b, fwd);
    b.finish(team, out.forward);
    if (out.forward == Termination::looped) {
        out.closed = true;
    } else if (b.both_ways()) {
        b.turn(team);
        out.backward = walk(team, b, bwd);
        b.finish(team, out.backward);
    }
    // What the members noticed at the ends is identified; then they stop.
    for (std::size_t i = 0; i < team.size(); ++i) {
        identify_noticed(team[i]);
        Situation sit;
        team[i].act({Action::stop, out.closed ? Termination::looped : out.forward, "the path ended"}, {}, sit);
    }
    out.points.assign(bwd.rbegin(), bwd.rend());
    out.points.push_back(*first);
    out.points.insert(out.points.end(), fwd.begin(), fwd.end());
    return out;
}

void BehaviourRegistry::add(BehaviourInfo info) {
    if (info.name.empty()) throw std::invalid_argument("a behaviour needs a name");
    if (info.team_size == 0) throw std::invalid_argument("behaviour '" + info.name + "': a team needs a member");
    if (!info.make == !info.make_role)
        throw std::invalid_argument("behaviour '" + info.name + "': needs one factory, of a path behaviour or of a polygon role");
    const std::string name = info.name;
    if (!by_name_.emplace(name, std::move(info)).second)
        throw std::invalid_argument("behaviour '" + name + "' is registered already");
}

const BehaviourInfo* BehaviourRegistry::find(std::string_view name) const {
    auto it = by_name_.find(name);
    return it == by_name_.end() ? nullptr : &it->second;
}

const BehaviourInfo& BehaviourRegistry::at(std::string_view name) const {
    if (const BehaviourInfo* b = find(name)) return *b;
    throw std::out_of_range("no behaviour named '" + std::string(name) + "' is registered");
}

const BehaviourInfo* BehaviourRegistry::tracer_for(FeatureKind kind) const {
    const BehaviourInfo* best = nullptr;
    for (const auto& [name, info] : by_name_)
        if (info.make && info.kind == kind && info.keeps_line && (!best || info.rank < best->rank)) best = &info;
    return best;
}

std::vector<const BehaviourInfo*> BehaviourRegistry::polygon_roles() const {
    std::vector<const BehaviourInfo*> out;
    for (const auto& [name, info] : by_name_)
        if (info.make_role) out.push_back(&info);
    std::stable_sort(out.begin(), out.end(), [](const BehaviourInfo* a, const BehaviourInfo* b) { return a->rank < b->rank; });
    return out;
}

std::vector<std::string> BehaviourRegistry::names() const {
    std::vector<std::string> out;
    for (const auto& [name, info] : by_name_) out.push_back(name);
    return out;
}

}  // namespace smarticles::agents
