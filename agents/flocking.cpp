#include "agents/flocking.hpp"

#include <cmath>
#include <numbers>
#include <unordered_map>

namespace smarticles::agents {

glm::dvec3 flocking_vector(std::size_t i, std::span<const glm::dvec3> positions,
                           std::span<const glm::dvec3> velocities, std::span<const std::size_t> mates,
                           const FlockWeights& w, double step) {
    if (mates.empty()) return glm::dvec3(0.0);
    glm::dvec3 separation(0.0), velocity(0.0), centre(0.0);
    for (const std::size_t j : mates) {
        const glm::dvec3 away = positions[i] - positions[j];
        const double d2 = glm::dot(away, away);
        if (d2 > 1e-24 * step * step) separation += away / d2;  // eq 5.10
        velocity += velocities[j];
        centre += positions[j];
    }
    const double n = static_cast<double>(mates.size());
    const glm::dvec3 alignment = velocity / n - velocities[i];  // eq 5.11, as a force
    const glm::dvec3 cohesion = centre / n - positions[i];      // eq 5.12, as a force
    return w.separation * (step * step) * separation + w.alignment * alignment + w.cohesion * cohesion;  // eq 5.13
}

namespace {

/// The flock's interim positions in a hashed grid of cell = the
/// neighbourhood radius: a member's flockmates are in the 27 cells round it.
class Neighbourhood {
public:
    Neighbourhood(std::span<const glm::dvec3> points, double radius) : points_(points), radius_(radius) {
        for (std::size_t i = 0; i < points.size(); ++i) cells_[cell(points[i])].push_back(i);
    }
    void mates(std::size_t i, std::vector<std::size_t>& out) const {
        out.clear();
        const Key c = cell(points_[i]);
        for (std::int64_t dk = -1; dk <= 1; ++dk)
            for (std::int64_t dj = -1; dj <= 1; ++dj)
                for (std::int64_t di = -1; di <= 1; ++di) {
                    auto it = cells_.find({c.i + di, c.j + dj, c.k + dk});
                    if (it == cells_.end()) continue;
                    for (const std::size_t j : it->second)
                        if (j != i && glm::length(points_[j] - points_[i]) <= radius_) out.push_back(j);
                }
    }

private:
    struct Key {
        std::int64_t i, j, k;
        friend bool operator==(const Key&, const Key&) = default;
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const {
            const std::uint64_t h = static_cast<std::uint64_t>(k.i) * 73856093ull ^
                                    static_cast<std::uint64_t>(k.j) * 19349663ull ^
                                    static_cast<std::uint64_t>(k.k) * 83492791ull;
            return static_cast<std::size_t>((h ^ (h >> 29)) * 0xbf58476d1ce4e5b9ull);
        }
    };
    Key cell(const glm::dvec3& p) const {
        const glm::dvec3 c = glm::floor(p / radius_);
        return {static_cast<std::int64_t>(c.x), static_cast<std::int64_t>(c.y), static_cast<std::int64_t>(c.z)};
    }
    std::span<const glm::dvec3> points_;
    double radius_;
    std::unordered_map<Key, std::vector<std::size_t>, KeyHash> cells_;
};

class FlockBehaviour final : public Behaviour {
public:
    FlockBehaviour(const field::Camera& camera, const TraceSettings& trace, const SteeringSettings& settings,
                   std::uint64_t seed)
        : camera_(camera), trace_(trace), s_(settings), seed_(seed) {
        Steerer check(camera_, trace_, s_, seed_);  // throws for a direction no path follows
    }

    std::optional<SurfacePoint> begin(Team& team, const glm::dvec3& seed) override {
        field::Evaluator& ev = team.evaluator();
        const SurfacePoint s0 = correct_to_surface(ev, seed, trace_.surface_steps);
        if (!(std::abs(s0.value - ev.field().iso()) <= 1e-6)) return std::nullopt;
        glm::dvec3 t1, t2;
        tangent_basis(s0.gradient, t1, t2);
        const double spread = s_.flock_spread > 0.0 ? s_.flock_spread : s_.step;
        const std::size_t n = team.size();
        members_.clear();
        members_.reserve(n);
        for (std::size_t i = 0; i < n; ++i) {
            const double a = 2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n);
            const glm::dvec3 at = s0.position + spread * (std::cos(a) * t1 + std::sin(a) * t2);
            members_.emplace_back(camera_, trace_, s_, member_seed(seed_, i));
            members_.back().hold_plane(false);
            if (!members_.back().begin(team[i].evaluator(), at)) return std::nullopt;
        }
        for (std::size_t i = 0; i < n; ++i) {
            Criteria& c = team[i].criteria;
            c.traced_radius = 0.0;
            c.loop_radius = 0.0;
            c.stop_in_sampled = false;
            c.rivals = nullptr;
            team[i].start(members_[i].start());
        }
        positions_.assign(n, glm::dvec3(0.0));
        velocities_.assign(n, glm::dvec3(0.0));
        return members_.front().start();
    }
    [[nodiscard]] bool both_ways() const override { return false; }
    void turn(Team&) override {}

    Proposal propose(Team& team, std::size_t m) override {
        Proposal prop;
        if (const Termination why = members_[m].ended(); why != Termination::none) {
            prop.ended = why;
            return prop;
        }
        // The first stage: steering alone, the interim state.
        Steerer& st = members_[m];
        velocities_[m] = st.steer(team[m].evaluator());
        positions_[m] = st.position().position + velocities_[m];
        prop.point = prop.line_point = {positions_[m], st.position().value, st.position().gradient};
        return prop;
    }

    Settled settle(Team& team, std::span<Proposal> props) override {
        if (stop_all(props)) return Settled::ok;
        // The second stage: flocking over the interim states, then each
        // member's constrained step with its final velocity.
        const double step = s_.step;
        const double radius = s_.flock.radius > 0.0 ? s_.flock.radius : 3.0 * step;
        const Neighbourhood grid(positions_, radius);
        std::vector<glm::dvec3> final_v(props.size());
        std::vector<std::size_t> mates;
        for (std::size_t i = 0; i < props.size(); ++i) {
            grid.mates(i, mates);
            const glm::dvec3 f = flocking_vector(i, positions_, velocities_, mates, s_.flock, step);
            const glm::dvec3 n = unit_or_zero(members_[i].position().gradient);
            glm::dvec3 v = velocities_[i] + f;
            v -= glm::dot(v, n) * n;
            const double l = glm::length(v);
            final_v[i] = l > step ? v * (step / l) : v;
        }
        for (std::size_t i = 0; i < props.size(); ++i) props[i] = members_[i].step(team[i].evaluator(), final_v[i]);
        stop_all(props);
        return Settled::ok;
    }

    void moved(Team&, std::span<const Proposal>) override {
        for (Steerer& m : members_) m.accept();
    }

private:
    /// When one member's path ended, the flock stops with its reason: every
    /// member is told, so that none acts on a proposal first (an interim one
    /// in the first stage).
    static bool stop_all(std::span<Proposal> props) {
        for (const Proposal& p : props)
            if (p.ended != Termination::none) {
                const Termination why = p.ended;
                for (Proposal& q : props) q.ended = why;
                return true;
            }
        return false;
    }

    field::Camera camera_;
    TraceSettings trace_;
    SteeringSettings s_;
    std::uint64_t seed_;
    std::vector<Steerer> members_;
    std::vector<glm::dvec3> positions_, velocities_;  // interim, this step
};

}  // namespace

std::unique_ptr<Behaviour> Flocking::behaviour(std::uint64_t seed) const {
    return std::make_unique<FlockBehaviour>(camera_, trace_, s_, seed);
}

}  // namespace smarticles::agents
