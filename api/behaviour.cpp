// The public behaviour interface onto the agents' own: a registered
// smarticles::Behaviour is made into an agents::Behaviour by an adapter that
// converts the value types at each call, starts the members begin() left
// alone, and brings every member back to its start before turn().

#include "api/detail.hpp"

#include "agents/behaviour.hpp"
#include "agents/surface_probe.hpp"

#include <algorithm>
#include <stdexcept>

namespace smarticles {

struct FieldProbe::Impl {
    field::Evaluator* evaluator;
};

// One per Behaviour call: the agents' team and what the adapter keeps of it.
struct Team::Impl {
    Impl(agents::Team& t, std::vector<std::optional<agents::SurfacePoint>>& s, bool begin)
        : team(&t), probe_impl{&t.evaluator()}, probe(probe_impl), starts(&s), in_begin(begin) {}
    Impl(const Impl&) = delete;
    Impl& operator=(const Impl&) = delete;

    agents::Team* team;
    FieldProbe::Impl probe_impl;
    FieldProbe probe;
    std::vector<std::optional<agents::SurfacePoint>>* starts;
    bool in_begin;
};

struct Behaviours::Impl {
    agents::BehaviourRegistry registry;
};

namespace {

SurfaceSample to_public(const agents::SurfacePoint& p) {
    return {api::to_vec3(p.position), p.value, api::to_vec3(p.gradient), api::to_vec3(agents::unit_or_zero(-p.gradient))};
}

agents::SurfacePoint to_internal(const SurfaceSample& s) {
    return {api::to_glm(s.position), s.value, api::to_glm(s.gradient)};
}

// The two enums list the same reasons in the same order.
static_assert(static_cast<int>(Termination::done) == static_cast<int>(agents::Termination::done));
static_assert(static_cast<int>(Termination::looped) == static_cast<int>(agents::Termination::looped));
static_assert(static_cast<int>(Termination::reached_sampled) == static_cast<int>(agents::Termination::reached_sampled));
static_assert(static_cast<int>(Termination::met_task) == static_cast<int>(agents::Termination::met_task));
Termination to_public(agents::Termination t) { return static_cast<Termination>(t); }
agents::Termination to_internal(Termination t) { return static_cast<agents::Termination>(t); }

Proposal to_public(const agents::Proposal& p) {
    return {to_public(p.point), to_public(p.line_point), p.converged, p.crease, to_public(p.ended)};
}

agents::Proposal to_internal(const Proposal& p) {
    agents::Proposal out;
    out.point = to_internal(p.point);
    out.line_point = p.line_point ? to_internal(*p.line_point) : out.point;
    out.converged = p.converged;
    out.crease = p.crease;
    out.ended = to_internal(p.ended);
    return out;
}

class Adapter final : public agents::Behaviour {
public:
    explicit Adapter(std::unique_ptr<smarticles::Behaviour> b) : b_(std::move(b)) {}

    std::optional<agents::SurfacePoint> begin(agents::Team& team, const glm::dvec3& seed) override {
        starts_.assign(team.size(), std::nullopt);
        std::optional<SurfaceSample> first;
        {
            Team::Impl impl(team, starts_, true);
            Team t(impl);
            first = b_->begin(t, api::to_vec3(seed));
        }
        if (!first) return std::nullopt;
        const agents::SurfacePoint p = to_internal(*first);
        for (std::size_t m = 0; m < team.size(); ++m)
            if (!starts_[m]) {
                team[m].start(p);
                starts_[m] = p;
            }
        return p;
    }
    [[nodiscard]] bool both_ways() const override { return b_->both_ways(); }
    void turn(agents::Team& team) override {
        for (std::size_t m = 0; m < team.size(); ++m) team[m].jump(*starts_[m]);
        Team::Impl impl(team, starts_, false);
        Team t(impl);
        b_->turn(t);
    }
    agents::Proposal propose(agents::Team& team, std::size_t member) override {
        Team::Impl impl(team, starts_, false);
        Team t(impl);
        return to_internal(b_->propose(t, member));
    }
    agents::Settled settle(agents::Team& team, std::span<agents::Proposal> proposals) override {
        publish(proposals);
        Team::Impl impl(team, starts_, false);
        Team t(impl);
        const Settled s = b_->settle(t, props_);
        for (std::size_t i = 0; i < proposals.size(); ++i) proposals[i] = to_internal(props_[i]);
        return s == Settled::ok ? agents::Settled::ok : s == Settled::retry ? agents::Settled::retry : agents::Settled::lost;
    }
    [[nodiscard]] agents::Termination terminates(const agents::Team& team,
                                                 std::span<const agents::Proposal> proposals) const override {
        publish(proposals);
        // The public Team is a view for reading here; the const agents'
        // team is not changed through it (terminates() takes it const).
        Team::Impl impl(const_cast<agents::Team&>(team), starts_, false);
        const Team t(impl);
        return to_internal(b_->terminates(t, props_));
    }
    void moved(agents::Team& team, std::span<const agents::Proposal> proposals) override {
        publish(proposals);
        Team::Impl impl(team, starts_, false);
        Team t(impl);
        b_->moved(t, props_);
    }
    void finish(agents::Team& team, agents::Termination why) override {
        Team::Impl impl(team, starts_, false);
        Team t(impl);
        b_->finish(t, to_public(why));
    }

private:
    void publish(std::span<const agents::Proposal> proposals) const {
        props_.resize(proposals.size());
        for (std::size_t i = 0; i < proposals.size(); ++i) props_[i] = to_public(proposals[i]);
    }

    std::unique_ptr<smarticles::Behaviour> b_;
    // Scratch of the calls (one task, one thread), hence mutable for terminates().
    mutable std::vector<std::optional<agents::SurfacePoint>> starts_;
    mutable std::vector<Proposal> props_;
};

[[noreturn]] void bad(const std::string& what) { throw Error(Error::Kind::options, what); }

}  // namespace

// --- FieldProbe ---------------------------------------------------------------

double FieldProbe::iso() const { return impl_->evaluator->field().iso(); }

Box FieldProbe::bounds() const {
    const field::Box& b = impl_->evaluator->field().bounds();
    return Box{api::to_vec3(b.lo), api::to_vec3(b.hi)};
}

SurfaceSample FieldProbe::sample(const Vec3& p) {
    const glm::dvec3 x = api::to_glm(p);
    const field::Sample s = impl_->evaluator->sample(x);
    return to_public(agents::SurfacePoint{x, s.value, s.gradient});
}

double FieldProbe::value(const Vec3& p) { return impl_->evaluator->value(api::to_glm(p)); }

SurfaceSample FieldProbe::project(const Vec3& p, int steps, double tolerance) {
    return to_public(agents::correct_to_surface(*impl_->evaluator, api::to_glm(p), std::max(steps, 0), tolerance));
}

double FieldProbe::mean_curvature(const Vec3& p) {
    const field::Curvature c = impl_->evaluator->curvature(api::to_glm(p));
    return c.valid ? c.mean : 0.0;
}

SurfaceSample Model::sample(const Vec3& p) const {
    // A point query: one Embree query for the primitives around p, no
    // region cache to build for a single point.
    field::Evaluator ev(*impl_->field, field::Restriction::point_query);
    const glm::dvec3 x = api::to_glm(p);
    const field::Sample s = ev.sample(x);
    return to_public(agents::SurfacePoint{x, s.value, s.gradient});
}

// --- Team ---------------------------------------------------------------------

std::size_t Team::size() const { return impl_->team->size(); }

FieldProbe& Team::field() { return impl_->probe; }

namespace {
agents::Smarticle& member_of(const Team::Impl& impl, std::size_t member, const char* call) {
    if (member >= impl.team->size())
        bad(std::string(call) + ": no member " + std::to_string(member) + " in a team of " + std::to_string(impl.team->size()));
    return (*impl.team)[member];
}
}  // namespace

void Team::start(std::size_t member, const SurfaceSample& p) {
    if (!impl_->in_begin) bad("Team::start: members start in Behaviour::begin() only");
    const agents::SurfacePoint s = to_internal(p);
    member_of(*impl_, member, "Team::start").start(s);
    (*impl_->starts)[member] = s;
}

Vec3 Team::position(std::size_t member) const {
    const auto& history = member_of(*impl_, member, "Team::position").history();
    return history.empty() ? Vec3{} : api::to_vec3(history.back().position);
}

std::uint64_t Team::steps(std::size_t member) const { return member_of(*impl_, member, "Team::steps").steps(); }

void Team::notice(std::size_t member, LineKind kind, const Vec3& position) {
    member_of(*impl_, member, "Team::notice").notice({api::to_glm(position), api::to_internal(kind)});
}

// --- Behaviours ---------------------------------------------------------------

Behaviours::Behaviours() : impl_(std::make_unique<Impl>()) { agents::register_builtin_behaviours(impl_->registry); }
Behaviours::~Behaviours() = default;
Behaviours::Behaviours(const Behaviours& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
Behaviours& Behaviours::operator=(const Behaviours& other) {
    if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
    return *this;
}
Behaviours::Behaviours(Behaviours&&) noexcept = default;
Behaviours& Behaviours::operator=(Behaviours&&) noexcept = default;

void Behaviours::add(BehaviourInfo info) {
    if (info.name.empty()) bad("behaviours: a behaviour needs a name");
    if (impl_->registry.find(info.name)) bad("behaviours: '" + info.name + "' is registered already");
    // A member's inbox entries carry its number in four bits (agents/smarticle.hpp).
    if (info.team_size < 1 || info.team_size > 16)
        bad("behaviours: '" + info.name + "': expected a team size in [1, 16], got " + std::to_string(info.team_size));
    if (!info.make) bad("behaviours: '" + info.name + "': needs a factory (BehaviourInfo::make)");
    agents::BehaviourInfo in;
    in.name = info.name;
    in.team_size = info.team_size;
    in.kind = api::to_internal(info.kind);
    in.keeps_line = info.keeps_line;
    in.rank = info.rank;
    in.samples_curvature = info.samples_curvature;
    in.make = [make = std::move(info.make), name = info.name](const agents::BehaviourContext& c) -> std::unique_ptr<agents::Behaviour> {
        const BehaviourContext context{api::to_public(c.camera), c.settings.step, c.settings.zero_tolerance, c.seed};
        std::unique_ptr<smarticles::Behaviour> b = make(context);
        if (!b) throw Error(Error::Kind::options, "behaviours: '" + name + "': the factory returned no behaviour");
        return std::make_unique<Adapter>(std::move(b));
    };
    try {
        impl_->registry.add(std::move(in));
    } catch (const std::invalid_argument& e) {
        bad(std::string("behaviours: ") + e.what());
    }
}

bool Behaviours::contains(std::string_view name) const { return impl_->registry.find(name) != nullptr; }

std::vector<std::string> Behaviours::names() const { return impl_->registry.names(); }

namespace api {

const agents::BehaviourRegistry& registry(const Behaviours& b) { return b.impl().registry; }

}  // namespace api
}  // namespace smarticles
