#pragma once
// Exploring an under-sampled voxel (§3.5.3's third priority, §5.6): a
// smarticle follows the surface on the horizontal plane through its start
// (path following, §5.4.3 eq 5.8: direction ∇f × up, corrected to the
// surface and to the plane) across the voxel and a little beyond, sampling
// as it goes, and identifies feature points along its path: a discontinuity
// where the straddle function fires between two steps (located by §5.6.2's
// bisection), a silhouette where n·V changes sign (§5.6.1), a curvature
// sign change where the mean curvature its history holds for every step
// changes sign off flat parts (§5.6). The manager turns
// the identified points that no traced line covers into tracing tasks, so
// that features the rough polygonisation missed are found.

#include "agents/behaviour.hpp"

namespace smarticles::agents {

class Explorer {
public:
    Explorer(const field::Camera& camera, const TraceSettings& settings) : camera_(camera), s_(settings) {}

    /// Walks from `start` for at most `length` both ways along the contour,
    /// through the smarticle's loop (run_team).
    void explore(Smarticle& sm, const glm::dvec3& start, double length) const;

    /// The behaviour of one task, walking at most `length` each way.
    std::unique_ptr<Behaviour> behaviour(double length) const;

    /// Notices a mean-curvature sign change between the last two samples of
    /// the smarticle's history.
    void identify_curvature(Smarticle& sm) const;
    const field::Camera& camera() const { return camera_; }
    const TraceSettings& settings() const { return s_; }

private:

    const field::Camera& camera_;
    const TraceSettings& s_;
};

}  // namespace smarticles::agents
