#pragma once
// Flocking (§5.5): a team of smarticles, each steered along its own path
// (agents/steering.hpp), that separate, align and cohere. Each step has two
// stages inside the team's lockstep loop:
//   propose  each member's steering alone: an interim velocity v′ and
//            position p′ = p + v′ (eqs 5.5–5.7)
//   settle   the flocking vector from the interim states of the member's
//            flockmates, those within the neighbourhood radius, found in a
//            hashed grid of that cell over the interim positions,
//              f = ω_s f^s + ω_a f^a + ω_c f^c          (eq 5.13)
//            added to v′ (within v_max, in the tangent plane); the final
//            point p + v is corrected to the surface, and the member's
//            constrained step (§5.4.4) applies to it.
// The members start on a ring round the seed in its tangent plane, each
// corrected to the surface, with the steering direction there as their
// first velocity. A path-following flock's planes give its members their
// steering direction but do not hold them (Fig 5.11: holding them would end
// the strokes where flocking takes them off the plane). A flock goes one way; each member's path is its
// Smarticle::history(), in order. The team stops as a whole when one
// member's path ends (the loop's rule), that member's last step landed at
// its region's boundary.

#include "agents/steering.hpp"

namespace smarticles::agents {

/// The flocking vector of one member (eqs 5.10–5.13) from the interim
/// positions and velocities of the flock and the indices of its flockmates.
/// Eq 5.10's separation Σ(p_i − p_j)/|p_i − p_j|² is scaled by v_max², so
/// that its weight is a plain number (a mate one step away pushes one step
/// at weight 1) at every level of detail; eqs 5.11–5.12 are read as forces,
/// alignment towards the mean velocity (mean v_j − v_i) and cohesion towards
/// the mean position (mean p_j − p_i), so that a weight of 1 takes the
/// member's velocity to its mates' mean and its step towards their centre.
glm::dvec3 flocking_vector(std::size_t member, std::span<const glm::dvec3> positions,
                           std::span<const glm::dvec3> velocities, std::span<const std::size_t> mates,
                           const FlockWeights& weights, double step);

/// Steered flocks (§5.5), a team of any size.
class Flocking {
public:
    Flocking(const field::Camera& camera, const TraceSettings& trace, const SteeringSettings& settings)
        : camera_(camera), trace_(trace), s_(settings) {}
    /// The behaviour of one task: each member's wander drawn from its own
    /// seed, member_seed(seed, member).
    /// @throw std::invalid_argument as Steerer
    std::unique_ptr<Behaviour> behaviour(std::uint64_t seed) const;

private:
    field::Camera camera_;
    TraceSettings trace_;
    SteeringSettings s_;
};

}  // namespace smarticles::agents
