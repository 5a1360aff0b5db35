// The smarticle's loop (agents/behaviour.hpp): lockstep team steps, the
// actions of §4.2 decided one by one with their reasons, the behaviour
// registry, and the dual tracker's crossing correction.

#include "agents/behaviour.hpp"
#include "agents/dual_tracker.hpp"
#include "tests/util/tree_builder.hpp"

#include "tests/util/agent_scene.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

using namespace smarticles;
using agents::Action;
using agents::Proposal;
using agents::SurfacePoint;
using agents::Termination;

namespace {

const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));

// A team that closes in: each member proposes the point a quarter of the
// way to its mate's position, for a fixed number of steps. Lockstep makes every
// proposal from the step's start, so two members stay symmetric about
// their midpoint; a member that moved before its mate proposed would pull
// the mate past the midpoint.
class CloseIn final : public agents::Behaviour {
public:
    explicit CloseIn(int steps) : steps_(steps) {}
    std::optional<SurfacePoint> begin(agents::Team& team, const glm::dvec3&) override {
        for (std::size_t i = 0; i < team.size(); ++i) {
            const double x = i == 0 ? -1.0 : 1.0;
            team[i].start({{x, 0.0, 0.0}, 0.0, {0.0, 0.0, 1.0}});
        }
        return SurfacePoint{};
    }
    bool both_ways() const override { return false; }
    void turn(agents::Team&) override {}
    Proposal propose(agents::Team& team, std::size_t m) override {
        const glm::dvec3 own = team[m].history().back().position;
        const glm::dvec3 mate = *team[m].mate_position();
        Proposal p;
        p.point = {own + 0.25 * (mate - own), 0.0, {0.0, 0.0, 1.0}};
        p.line_point = p.point;
        return p;
    }
    Termination terminates(const agents::Team&, std::span<const Proposal>) const override {
        return taken_ >= steps_ ? Termination::done : Termination::none;
    }
    void moved(agents::Team&, std::span<const Proposal>) override { ++taken_; }

private:
    int steps_;
    int taken_ = 0;
};

using Scene = test::AgentScene;

field::Model one_sphere() {
    test::TreeBuilder b;
    b.point({0, 0, 0}, 2.0);
    return b.model();
}

}  // namespace

TEST_CASE("a team steps in lockstep: all members propose, then all move") {
    Scene s(one_sphere());
    agents::Smarticle a(1, *s.board, s.traced, *s.ev), b(2, *s.board, s.traced, *s.ev);
    for (agents::Smarticle* m : {&a, &b}) {
        m->sample_curvature = false;
        m->criteria.max_steps = 100;
    }
    agents::Team team({&a, &b});
    CloseIn behaviour(1);
    agents::run_team(team, behaviour, {0, 0, 0});
    REQUIRE(a.history().size() == 2);
    REQUIRE(b.history().size() == 2);
    // Both from (∓1, 0, 0), a quarter of the way to the other's start: ∓0.5
    // (had a moved first, b would have gone to 0.625).
    CHECK(a.history().back().position.x == Approx(-0.5));
    CHECK(b.history().back().position.x == Approx(0.5));
}

TEST_CASE("the loop decides the actions of §4.2 one by one, each with a reason") {
    Scene s(one_sphere());
    agents::Smarticle a(1, *s.board, s.traced, *s.ev), b(2, *s.board, s.traced, *s.ev);
    std::vector<agents::Decision> trace_a, trace_b;
    a.log().trace = &trace_a;
    b.log().trace = &trace_b;
    for (agents::Smarticle* m : {&a, &b}) {
        m->sample_curvature = false;
        m->criteria.max_steps = 100;
    }
    agents::Team team({&a, &b});
    // Noticed before the first step: identified before anything else.
    a.notice({{0.3, 0.0, 0.0}, blackboard::FeatureKind::crease});
    CloseIn behaviour(3);
    agents::run_team(team, behaviour, {0, 0, 0});

    REQUIRE(!trace_a.empty());
    CHECK(trace_a.front().action == Action::identify_feature);
    CHECK(trace_a.front().reason == "noticed a feature point");
    // Each step a member of a team tells its mates before it moves.
    std::size_t moves = 0, communicates = 0;
    for (std::size_t i = 0; i < trace_b.size(); ++i) {
        moves += trace_b[i].action == Action::move;
        communicates += trace_b[i].action == Action::communicate;
        if (trace_b[i].action == Action::move) {
            REQUIRE(i > 0);
            CHECK(trace_b[i - 1].action == Action::communicate);
        }
    }
    CHECK(moves == 3);
    CHECK(communicates == 3);
    // The team stopped for the behaviour's reason.
    CHECK(trace_a.back().action == Action::stop);
    CHECK(trace_a.back().stop == Termination::done);
    for (const auto& d : trace_a) CHECK(!d.reason.empty());
    // The identified point went into its voxel's inbox, with its order key.
    std::size_t inbox = 0;
    s.board->read(s.board->key_of({0.3, 0.0, 0.0}), [&](const blackboard::Voxel& v) { inbox = v.inbox.points.size(); });
    CHECK(inbox == 1);
    CHECK(a.log().actions[static_cast<std::size_t>(Action::identify_feature)] == 1);
}

TEST_CASE("a silhouette smarticle stops at a committed line of its own part, not at another part's beside it") {
    // A committed silhouette of part 7 along x; the proposal's line point
    // lies 0.06 beside it.
    Scene s(one_sphere());
    std::vector<glm::dvec3> line;
    for (int i = 0; i <= 10; ++i) line.push_back({0.2 * i, 0.0, 0.0});
    s.traced.add(blackboard::FeatureKind::silhouette, line, std::vector<agents::LineParts>(line.size(), {7, 7}));
    agents::Smarticle a(1, *s.board, s.traced, *s.ev);
    a.kind = blackboard::FeatureKind::silhouette;
    a.criteria.traced_radius = 0.1;
    a.start({{0.3, 0.06, 0.0}, 0.0, {0.0, 0.0, 1.0}, 9});
    auto sees = [&](std::uint64_t part) {
        Proposal p;
        p.point = p.line_point = {{0.5, 0.06, 0.0}, 0.0, {0.0, 0.0, 1.0}, part};
        return a.sense(p).traced_nearby;
    };
    CHECK(sees(9));  // parts not told apart: every line counts
    a.criteria.traced_other_part_radius = 0.03;
    CHECK_FALSE(sees(9));
    CHECK(sees(7));
    a.criteria.traced_other_part_radius = 0.07;  // the other part's line within reach
    CHECK(sees(9));
}

TEST_CASE("a path stops at another task's stretch ahead on its part, not at one of another part") {
    // Its own seed at the origin, a rival's at x = 1, ahead: at x = 0.6 the
    // path is nearer the rival's seed than its own. A rival whose parts are
    // not known counts; one whose parts are known counts only on the path's
    // part (a neighbouring ball's silhouette task, whose seed lies ahead,
    // would never trace this ball's arc).
    Scene s(one_sphere());
    agents::Smarticle a(1, *s.board, s.traced, *s.ev);
    a.kind = blackboard::FeatureKind::silhouette;
    a.start({{0.3, 0.0, 0.0}, 0.0, {0.0, 0.0, 1.0}, 9});
    a.criteria.own_seed = glm::dvec3(0.0);
    auto meets = [&](std::optional<agents::LineParts> parts, glm::dvec3 at) {
        const std::vector<agents::Rival> rivals{{glm::dvec3(0.0), agents::LineParts{9, 9}}, {{1.0, 0.0, 0.0}, parts}};
        a.criteria.rivals = &rivals;
        Proposal p;
        p.point = p.line_point = {at, 0.0, {0.0, 0.0, 1.0}, 9};
        const bool ahead = a.sense(p).rival_ahead;
        a.criteria.rivals = nullptr;
        return ahead;
    };
    CHECK(meets(std::nullopt, {0.6, 0.0, 0.0}));
    CHECK(meets(agents::LineParts{9, 9}, {0.6, 0.0, 0.0}));
    CHECK(meets(agents::LineParts{4, 9}, {0.6, 0.0, 0.0}));  // a crease of this part and another
    CHECK_FALSE(meets(agents::LineParts{7, 7}, {0.6, 0.0, 0.0}));
    CHECK_FALSE(meets(agents::LineParts{9, 9}, {0.4, 0.0, 0.0}));  // still nearer its own seed
}

namespace {

// A path given point by point: out from the origin, then, after the turn
// back to it, the other way.
class Scripted final : public agents::Behaviour {
public:
    Scripted(std::vector<glm::dvec3> out, std::vector<glm::dvec3> back) : legs_{std::move(out), std::move(back)} {}
    std::optional<SurfacePoint> begin(agents::Team& team, const glm::dvec3&) override {
        team[0].start(at({0, 0, 0}));
        return SurfacePoint{};
    }
    void turn(agents::Team& team) override {
        team[0].jump(at({0, 0, 0}));
        leg_ = 1;
        k_ = 0;
    }
    Proposal propose(agents::Team&, std::size_t) override {
        Proposal p;
        p.point = p.line_point = at(legs_[leg_][k_]);
        return p;
    }
    Termination terminates(const agents::Team&, std::span<const Proposal>) const override {
        return k_ + 1 >= legs_[leg_].size() ? Termination::done : Termination::none;
    }
    void moved(agents::Team&, std::span<const Proposal>) override { ++k_; }

private:
    static SurfacePoint at(const glm::dvec3& p) { return {p, 0.0, {0.0, 0.0, 1.0}}; }
    std::vector<glm::dvec3> legs_[2];
    std::size_t leg_ = 0, k_ = 0;
};

}  // namespace

TEST_CASE("a path's own steps next to its start, before and after the turn, are not run into") {
    // The first steps out are short (a tracer's first tries halve the step
    // where the feature turns fast); back from the start, the path passes
    // them within half the loop radius, as it did its last few steps
    // before the turn. A path that bends round onto its earlier steps
    // runs into them, either way, unless it crosses them at more than 60°;
    // one that comes round to its start closes a loop.
    Scene s(one_sphere());
    std::vector<glm::dvec3> out{{0.01, 0, 0}, {0.02, 0, 0}, {0.04, 0, 0}};
    for (int i = 1; i <= 12; ++i) out.push_back({0.04 + 0.1 * i, 0.0, 0.0});
    std::vector<glm::dvec3> back;
    for (int i = 1; i <= 12; ++i) back.push_back({-0.03 * i, 0.0, 0.0});
    auto run = [&](const std::vector<glm::dvec3>& o, const std::vector<glm::dvec3>& b) {
        agents::Smarticle a(1, *s.board, s.traced, *s.ev);
        a.sample_curvature = false;
        a.criteria.max_steps = 100;
        a.criteria.loop_radius = 0.2;  // earlier steps within 0.1 are run into
        a.criteria.min_loop_length = 0.5;
        a.criteria.bounds = field::Box{glm::dvec3(-5.0), glm::dvec3(5.0)};
        agents::Team team({&a});
        Scripted behaviour(o, b);
        return agents::run_team(team, behaviour, {0, 0, 0});
    };
    const agents::TraceOutcome straight = run(out, back);
    CHECK(straight.forward == Termination::done);
    CHECK(straight.backward == Termination::done);

    // Back from the start, then round onto the tenth step out.
    std::vector<glm::dvec3> round = back;
    for (int i = 1; i <= 12; ++i) round.push_back({-0.36 + 0.1 * i, 0.3 - 0.025 * i, 0.0});
    CHECK(run(out, round).backward == Termination::hit_traced);
    // Out, then back along itself.
    std::vector<glm::dvec3> hairpin = out;
    for (int i = 1; i <= 10; ++i) hairpin.push_back({1.24 - 0.1 * i, 0.05, 0.0});
    CHECK(run(hairpin, back).forward == Termination::hit_traced);
    // Out, round, and across its own path at 80°: it goes on.
    std::vector<glm::dvec3> across = out;
    const glm::dvec3 bend(std::cos(80.0 * std::numbers::pi / 180.0), std::sin(80.0 * std::numbers::pi / 180.0), 0.0);
    for (int i = 1; i <= 6; ++i) across.push_back({1.24, 0.1 * i, 0.0});
    for (int i = 1; i <= 12; ++i) across.push_back(glm::dvec3(0.64, -0.5, 0.0) + 0.1 * i * bend);
    CHECK(run(across, back).forward == Termination::done);
    // ... but within 60° of it, it has run into it.
    std::vector<glm::dvec3> slant = out;
    const glm::dvec3 shallow(-std::cos(50.0 * std::numbers::pi / 180.0), -std::sin(50.0 * std::numbers::pi / 180.0), 0.0);
    for (int i = 1; i <= 6; ++i) slant.push_back({1.24, 0.1 * i, 0.0});
    for (int i = 1; i <= 12; ++i) slant.push_back(glm::dvec3(1.24, 0.6, 0.0) + 0.1 * i * shallow);
    CHECK(run(slant, back).forward == Termination::hit_traced);
    // Round a circle back to the start, the first steps short: the path
    // closes the loop there rather than running into its first steps (its
    // last step before the start passes them 0.077 off, nearer than 0.1).
    std::vector<glm::dvec3> loop;
    const double r = 0.3;
    for (double t = 0.004 / r; t < 2.0 * std::numbers::pi + 1.0; t += loop.size() < 3 ? 0.004 / r : 0.1 / r)
        loop.push_back({r * std::sin(t), r - r * std::cos(t), 0.0});
    const agents::TraceOutcome round_trip = run(loop, back);
    CHECK(round_trip.forward == Termination::looped);
    CHECK(round_trip.closed);
}

TEST_CASE("a path that leaves a voxel reports its sub-segment there before it moves on") {
    Scene s(one_sphere());
    agents::Smarticle a(1, *s.board, s.traced, *s.ev), b(2, *s.board, s.traced, *s.ev);
    for (agents::Smarticle* m : {&a, &b}) m->sample_curvature = false;
    agents::Team team({&a, &b});
    CloseIn behaviour(4);
    agents::run_team(team, behaviour, {0, 0, 0});
    // a walks −1 → −0.5 → −0.25 → −0.125 → −0.0625: the segments in the inboxes hold every
    // sample of its path exactly once.
    std::size_t samples = 0, segments = 0;
    for (const blackboard::VoxelKey& k : s.board->keys())
        s.board->read(k, [&](const blackboard::Voxel& v) {
            for (const auto& [order, seg] : v.inbox.segments)
                if (seg.smarticle == 1) {
                    samples += seg.steps.size();
                    ++segments;
                    for (const auto& st : seg.steps) CHECK(s.board->key_of(st.position) == k);
                }
            CHECK(v.tallies.smarticles_present == 0);  // everyone left when the path ended
        });
    CHECK(samples == a.history().size());
    CHECK(segments >= 2);
    CHECK(a.log().actions[static_cast<std::size_t>(Action::report)] + 1 == segments);  // + the stop's report
}

TEST_CASE("behaviours are registered and found by name") {
    const agents::BehaviourRegistry& builtin = agents::builtin_behaviours();
    for (const char* name : {"silhouette", "crease", "curvature", "explore"}) CHECK(builtin.find(name) != nullptr);
    CHECK(builtin.at("crease").team_size == 2);
    // The first team's roles, in the order their lines are written.
    std::vector<std::string> roles;
    for (const agents::BehaviourInfo* r : builtin.polygon_roles()) roles.push_back(r->name);
    CHECK(roles == std::vector<std::string>{"polygon_silhouette", "polygon_crease", "polygon_curvature"});
    CHECK(builtin.tracer_for(blackboard::FeatureKind::silhouette)->name == "silhouette");  // a path behaviour, not the role
    CHECK(builtin.tracer_for(blackboard::FeatureKind::crease)->name == "crease");
    CHECK(builtin.tracer_for(blackboard::FeatureKind::user) == nullptr);  // explorers keep no lines
    CHECK_THROWS_WITH(builtin.at("nope"), Catch::Contains("no behaviour named 'nope'"));

    agents::BehaviourRegistry r;
    agents::register_builtin_behaviours(r);
    r.add({"close_in", 2, blackboard::FeatureKind::user, true, 5, false,
           [](const agents::BehaviourContext&) { return std::make_unique<CloseIn>(1); }});
    CHECK(r.find("close_in") != nullptr);
    CHECK_THROWS_WITH(r.add({"close_in", 1, blackboard::FeatureKind::user, true, 5, false, r.at("close_in").make}),
                      Catch::Contains("registered already"));
    CHECK_THROWS(r.add({"empty", 0, blackboard::FeatureKind::user, true, 5, false, r.at("close_in").make}));
}

TEST_CASE("the crossing correction puts a side that crossed the crease back on its own part") {
    // Two spheres of iso radius r meeting in the plane x = 0.
    const double R = 1.0, r = kIsoRadius * R, c = 0.6 * r;
    test::TreeBuilder b;
    b.op(field::NodeKind::union_, {b.point({-c, 0, 0}, R), b.point({c, 0, 0}, R)});
    Scene s(b.model());
    agents::TraceSettings ts;
    ts.step = 0.05;
    ts.precision = 1e-9;
    const agents::DualTracker tracker(s.model.camera, ts);
    field::Evaluator& ev = *s.ev;
    auto on_sphere = [&](double centre_x, double angle) {
        // A point of the sphere centred at (centre_x, 0, 0), at `angle` in the xz-plane.
        return agents::correct_to_surface(ev, {centre_x + r * std::cos(angle), 0.0, r * std::sin(angle)}, 20);
    };
    // The crease circle lies at x = 0, radius sqrt(r² − c²). The straddle
    // points start either side of it (left on the left sphere, just off the
    // crease), then the left one is moved across onto the right sphere.
    const double a0 = std::acos(c / r);  // the crease's angle seen from the right sphere's centre
    const SurfacePoint from_left = on_sphere(-c, std::numbers::pi - a0 - 0.05);
    const SurfacePoint from_right = on_sphere(c, a0 + 0.05);
    SurfacePoint left = on_sphere(c, a0 + 0.02);   // crossed: on the right sphere now
    SurfacePoint right = on_sphere(c, a0 + 0.08);  // stayed on its own part
    REQUIRE(left.position.x > 0.0);
    tracker.cross_back(ev, from_left, from_right, left, right);
    CHECK(left.position.x < 0.0);  // back on the left sphere
    CHECK(std::abs(glm::length(left.position - glm::dvec3(-c, 0, 0)) - r) < 1e-6);
    CHECK(right.position.x > 0.0);
    CHECK(std::abs(glm::length(right.position - glm::dvec3(c, 0, 0)) - r) < 1e-6);
}
