// The public behaviour interface through its headers only: the registry's
// rules, the run's checks of the host's tasks, the order of a behaviour's
// calls (begin, propose, settle, terminates, moved, finish, turn), members
// started for the behaviour and brought back before turn(), the field probe
// counted in the run's evaluations, and errors leaving the run.

#include <smarticles/smarticles.hpp>

#include "error_of.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

using namespace smarticles;

namespace {

// A sphere of surface radius rs = 2 · sqrt(1 − cbrt(1/2)) about the origin.
constexpr const char* kSphere = R"({"name": "sphere", "root": {"prim": "point", "center": [0, 0, 0], "radius": 2.0}})";
const double kRadius = 2.0 * std::sqrt(1.0 - std::cbrt(0.5));

using test::error_of;

/// What a Walker saw, shared with the test (one task at a time here).
struct Log {
    std::vector<std::string> calls;
    std::vector<Vec3> member_positions_at_turn;
    Vec3 first{};
    std::size_t proposes = 0;
    std::uint64_t steps_at_end = 0;
    bool started_member_1_at_first = false;
};

/// Walks along the latitude circle through the seed's projection onto the
/// sphere (a plane path) for `moves` steps each way, then stops with `done`.
/// Member 0 only is started by begin(); the others are left to the library.
class Walker final : public Behaviour {
public:
    Walker(Log& log, double step, int moves, bool both, bool retry_once, int extra_evals)
        : log_(log), step_(step), moves_(moves), both_(both), retry_once_(retry_once), extra_evals_(extra_evals) {}

    std::optional<SurfaceSample> begin(Team& team, const Vec3& seed) override {
        log_.calls.push_back("begin");
        for (int i = 0; i < extra_evals_; ++i) (void)team.field().value(seed);
        const SurfaceSample p = team.field().project(seed, 30);  // radially, on a sphere
        if (std::abs(p.value - team.field().iso()) > 1e-9) return std::nullopt;
        z_ = p.position.z;  // the latitude of the start
        team.start(0, p);
        at_ = p;
        log_.first = p.position;
        return p;
    }
    [[nodiscard]] bool both_ways() const override { return both_; }
    void turn(Team& team) override {
        log_.calls.push_back("turn");
        for (std::size_t m = 0; m < team.size(); ++m) log_.member_positions_at_turn.push_back(team.position(m));
        sign_ = -1.0;
        at_ = team.field().sample(team.position(0));
        moved_ = 0;
    }
    Proposal propose(Team& team, std::size_t member) override {
        ++log_.proposes;
        if (member == 1 && log_.calls.size() == 1)
            log_.started_member_1_at_first = team.position(1) == log_.first;  // the library started it there
        // Along the latitude: the tangent (−y, x, 0) · sign, projected back.
        const double r = std::hypot(at_.position.x, at_.position.y);
        const Vec3 t{-at_.position.y / r, at_.position.x / r, 0.0};
        Vec3 x{at_.position.x + sign_ * step_ * t.x, at_.position.y + sign_ * step_ * t.y, z_};
        const double scale = std::sqrt(kRadius * kRadius - z_ * z_) / std::hypot(x.x, x.y);
        x.x *= scale, x.y *= scale;
        Proposal p;
        p.point = team.field().sample(x);
        return p;
    }
    Settled settle(Team&, std::span<Proposal>) override {
        if (retry_once_ && !retried_) {
            retried_ = true;
            return Settled::retry;
        }
        retried_ = false;
        return Settled::ok;
    }
    [[nodiscard]] Termination terminates(const Team&, std::span<const Proposal>) const override {
        return moved_ >= moves_ ? Termination::done : Termination::none;
    }
    void moved(Team&, std::span<const Proposal> props) override {
        log_.calls.push_back("moved");
        at_ = props[0].point;
        ++moved_;
    }
    void finish(Team& team, Termination why) override {
        log_.calls.push_back(why == Termination::done ? "finish done" : "finish other");
        log_.steps_at_end = team.steps(0);
    }

private:
    Log& log_;
    double step_;
    int moves_;
    bool both_, retry_once_;
    int extra_evals_;
    double z_ = 0.0, sign_ = 1.0;
    SurfaceSample at_;
    int moved_ = 0;
    bool retried_ = false;
};

struct Setup {
    int moves = 5;
    bool both = false;
    bool retry_once = false;
    int extra_evals = 0;
    std::size_t team = 1;
};

Result walk(Log& log, const Setup& s, std::uint64_t* evals = nullptr) {
    Behaviours behaviours;
    BehaviourInfo info;
    info.name = "walker";
    info.team_size = s.team;
    info.rank = 5;
    info.samples_curvature = false;
    info.make = [&log, s](const BehaviourContext& c) {
        return std::make_unique<Walker>(log, c.step, s.moves, s.both, s.retry_once, s.extra_evals);
    };
    behaviours.add(std::move(info));
    RunOptions o;
    o.threads = 1;
    o.behaviours = &behaviours;
    o.automatic = false;
    o.tasks = {{"walker", {1.0, 0.0, 0.3}}};
    const Result r = Model::parse(kSphere).run(o);
    if (evals) *evals = r.stats.field_evals;
    return r;
}

const Line* only_user_line(const Result& r) {
    const Line* found = nullptr;
    for (const Line& l : r.lines) {
        if (l.kind != LineKind::user) continue;
        if (found) return nullptr;
        found = &l;
    }
    return found;
}

}  // namespace

TEST_CASE("Behaviours::add") {
    Behaviours b;
    for (const char* name : {"silhouette", "crease", "curvature", "explore"}) {
        CAPTURE(name);
        CHECK(b.contains(name));
    }
    CHECK_FALSE(b.contains("walker"));
    auto make = [](const BehaviourContext&) -> std::unique_ptr<Behaviour> { return nullptr; };
    auto message = [&](BehaviourInfo info) {
        const Error e = error_of([&] { b.add(std::move(info)); });
        CHECK(e.kind() == Error::Kind::options);
        return std::string(e.what());
    };
    CHECK(message({.name = "", .make = make}) == "behaviours: a behaviour needs a name");
    CHECK(message({.name = "crease", .make = make}) == "behaviours: 'crease' is registered already");
    CHECK(message({.name = "w", .team_size = 0, .make = make}) == "behaviours: 'w': expected a team size in [1, 16], got 0");
    CHECK(message({.name = "w", .team_size = 17, .make = make}) == "behaviours: 'w': expected a team size in [1, 16], got 17");
    CHECK(message({.name = "w"}) == "behaviours: 'w': needs a factory (BehaviourInfo::make)");
    b.add({.name = "w", .team_size = 16, .make = make});
    CHECK(b.contains("w"));
    const Behaviours copy = b;
    b.add({.name = "v", .make = make});
    CHECK(copy.contains("w"));
    CHECK_FALSE(copy.contains("v"));  // copies share nothing
}

TEST_CASE("Model::run: the host's tasks are checked against the registry") {
    const Model m = Model::parse(kSphere);
    RunOptions o;
    o.automatic = false;
    o.tasks = {{"silhouette", {0, 0, 0}}, {"nothing", {0, 0, 0}}};
    Error e = error_of([&] { (void)m.run(o); });
    CHECK(e.kind() == Error::Kind::options);
    CHECK(e.json_path() == "tasks[1].behaviour");
    CHECK(e.expected() == "the name of a registered path behaviour");
    CHECK(e.got() == "\"nothing\"");
    CHECK(std::string(e.what()) == "tasks[1].behaviour: expected the name of a registered path behaviour, got \"nothing\"");
    o.tasks = {{"polygon_crease", {0, 0, 0}}};
    e = error_of([&] { (void)m.run(o); });
    CHECK(std::string(e.what()) ==
          "tasks[0].behaviour: expected the name of a registered path behaviour, got \"polygon_crease\" (a "
          "polygon-processing role)");
    o.tasks = {{"silhouette", {0, NAN, 0}}};
    e = error_of([&] { (void)m.run(o); });
    CHECK(e.json_path() == "tasks[0].seed");
    // A built-in behaviour by name, alone: one silhouette, closed, from the seed.
    o.tasks = {{"silhouette", {kRadius, 0, 0}}};
    o.threads = 1;
    const Result r = m.run(o);
    CHECK(r.count(LineKind::silhouette) == 1);
    CHECK(r.count(LineKind::crease) == 0);
    CHECK(r.count(LineKind::curvature) == 0);
}

TEST_CASE("Behaviour: the calls of a path, one way") {
    Log log;
    const Result r = walk(log, {.moves = 5});
    const Line* l = only_user_line(r);
    REQUIRE(l != nullptr);
    CHECK_FALSE(l->closed);
    CHECK(l->stage == Stage::traced);
    CHECK(l->points.size() == 6);  // the start and five moves
    CHECK(l->points.front().position == log.first);
    CHECK(log.calls == std::vector<std::string>{"begin", "moved", "moved", "moved", "moved", "moved", "finish done"});
    CHECK(log.proposes == 6);  // the sixth proposal was stopped by terminates()
    CHECK(log.steps_at_end == 5);
    // On the latitude of the seed's radial projection.
    const double z = 0.3 * kRadius / std::hypot(1.0, 0.3);
    for (const LinePoint& p : l->points) {
        CHECK(std::abs(p.position.z - z) < 1e-12);
        CHECK(std::abs(std::hypot(p.position.x, std::hypot(p.position.y, p.position.z)) - kRadius) < 1e-9);
    }
}

TEST_CASE("Behaviour: both ways, members started for the behaviour and back at the start for turn()") {
    Log log;
    const Result r = walk(log, {.moves = 3, .both = true, .team = 2});
    const Line* l = only_user_line(r);
    REQUIRE(l != nullptr);
    CHECK(l->points.size() == 7);  // three back, the start, three on
    CHECK(l->points[3].position == log.first);
    CHECK(log.calls == std::vector<std::string>{"begin", "moved", "moved", "moved", "finish done", "turn", "moved",
                                                "moved", "moved", "finish done"});
    CHECK(log.started_member_1_at_first);
    REQUIRE(log.member_positions_at_turn.size() == 2);
    CHECK(log.member_positions_at_turn[0] == log.first);
    CHECK(log.member_positions_at_turn[1] == log.first);
    // The two ways go opposite ways round the circle.
    CHECK(l->points[2].position.y * l->points[4].position.y < 0.0);
}

TEST_CASE("Behaviour: settle() asks for a retry, every member proposes again") {
    Log once, twice;
    (void)walk(once, {.moves = 4, .team = 2});
    const Result r = walk(twice, {.moves = 4, .retry_once = true, .team = 2});
    REQUIRE(only_user_line(r) != nullptr);
    CHECK(only_user_line(r)->points.size() == 5);
    CHECK(twice.proposes == 2 * once.proposes);
}

TEST_CASE("FieldProbe: its evaluations count in the run's") {
    Log a, b;
    std::uint64_t plain = 0, more = 0;
    (void)walk(a, {.moves = 4}, &plain);
    (void)walk(b, {.moves = 4, .extra_evals = 100}, &more);
    CHECK(more == plain + 100);
    const Model m = Model::parse(kSphere);
    const SurfaceSample s = m.sample({kRadius, 0, 0});
    CHECK(s.value == Approx(0.5).margin(1e-12));
    CHECK(s.normal.x == Approx(1.0));
    CHECK(s.gradient.x < 0.0);  // the field decreases outwards
}

TEST_CASE("Behaviour: errors leave the run") {
    const Model m = Model::parse(kSphere);
    Behaviours behaviours;
    struct Starter final : Behaviour {
        std::optional<SurfaceSample> begin(Team& team, const Vec3& seed) override { return team.field().project(seed); }
        Proposal propose(Team& team, std::size_t) override {
            team.start(0, team.field().sample(team.position(0)));  // only begin() may start
            return {};
        }
        void moved(Team&, std::span<const Proposal>) override {}
    };
    behaviours.add({.name = "starter", .make = [](const BehaviourContext&) { return std::make_unique<Starter>(); }});
    behaviours.add({.name = "none", .make = [](const BehaviourContext&) { return std::unique_ptr<Behaviour>(); }});
    struct Stranger final : Behaviour {
        std::optional<SurfaceSample> begin(Team& team, const Vec3& seed) override {
            (void)team.position(1);  // a team of one
            return team.field().project(seed);
        }
        Proposal propose(Team&, std::size_t) override { return {}; }
        void moved(Team&, std::span<const Proposal>) override {}
    };
    behaviours.add({.name = "stranger", .make = [](const BehaviourContext&) { return std::make_unique<Stranger>(); }});
    RunOptions o;
    o.behaviours = &behaviours;
    o.automatic = false;
    o.tasks = {{"starter", {kRadius, 0, 0}}};
    CHECK(std::string(error_of([&] { (void)m.run(o); }).what()) == "Team::start: members start in Behaviour::begin() only");
    o.tasks = {{"none", {kRadius, 0, 0}}};
    CHECK(std::string(error_of([&] { (void)m.run(o); }).what()) == "behaviours: 'none': the factory returned no behaviour");
    o.tasks = {{"stranger", {kRadius, 0, 0}}};
    CHECK(std::string(error_of([&] { (void)m.run(o); }).what()) == "Team::position: no member 1 in a team of 1");
    // The model runs on after a run ended by an error.
    o.tasks = {{"silhouette", {kRadius, 0, 0}}};
    CHECK(m.run(o).count(LineKind::silhouette) == 1);
}

TEST_CASE("Team::notice: a feature point noticed is followed in the automatic run") {
    // A behaviour that only notices a point of kind user where it starts;
    // the automatic run follows it with the tracer of that kind, the walker.
    struct Noticer final : Behaviour {
        explicit Noticer(bool n) : notice(n) {}
        std::optional<SurfaceSample> begin(Team& team, const Vec3& seed) override {
            const SurfaceSample p = team.field().project(seed, 30);
            if (notice) team.notice(0, LineKind::user, p.position);
            return p;
        }
        Proposal propose(Team& team, std::size_t) override {
            Proposal p;
            p.point = team.field().sample(team.position(0));
            p.converged = false;  // nothing to follow: the path ends at once
            return p;
        }
        void moved(Team&, std::span<const Proposal>) override {}
        bool notice;
    };
    const Model m = Model::parse(kSphere);
    for (const bool notice : {true, false}) {
        CAPTURE(notice);
        Log log;
        Behaviours behaviours;
        behaviours.add({.name = "noticer", .keeps_line = false, .rank = -1,
                        .make = [notice](const BehaviourContext&) { return std::make_unique<Noticer>(notice); }});
        behaviours.add({.name = "walker", .rank = 5, .samples_curvature = false, .make = [&log](const BehaviourContext& c) {
                            return std::make_unique<Walker>(log, c.step, 3, false, false, 0);
                        }});
        RunOptions o;
        o.threads = 1;
        o.behaviours = &behaviours;
        o.tasks = {{"noticer", {1.0, 0.0, 0.3}}};
        const Result r = m.run(o);
        CHECK(r.count(LineKind::user) == (notice ? 1u : 0u));
        CHECK(r.count(LineKind::silhouette) >= 1);  // the automatic run's own lines
        if (notice) {
            const Line* l = only_user_line(r);
            REQUIRE(l != nullptr);
            CHECK(l->points.size() == 4);
            CHECK(std::abs(l->points.front().position.z - 0.3 * kRadius / std::hypot(1.0, 0.3)) < 1e-9);
        }
    }
}
