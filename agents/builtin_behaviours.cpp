// The built-in behaviours, registered by name.

#include "agents/behaviour.hpp"
#include "agents/contour_tracer.hpp"
#include "agents/dual_tracker.hpp"
#include "agents/explorer.hpp"
#include "agents/flocking.hpp"
#include "agents/steering.hpp"

namespace smarticles::agents {

void register_polygon_roles(BehaviourRegistry& registry);  // polygon_roles.cpp

void register_builtin_behaviours(BehaviourRegistry& registry) {
    register_polygon_roles(registry);
    // §3.5.3's default order: silhouettes, creases, curvature lines, then
    // under-sampled voxels.
    registry.add({"silhouette", 1, FeatureKind::silhouette, true, 0, true, [](const BehaviourContext& c) {
                      return ContourTracer(ZeroSet::silhouette, c.camera, c.settings).behaviour();
                  }});
    registry.add({"crease", 2, FeatureKind::crease, true, 1, true,
                  [](const BehaviourContext& c) { return DualTracker(c.camera, c.settings).behaviour(c.seed); }});
    registry.add({"curvature", 1, FeatureKind::curvature, true, 2, true, [](const BehaviourContext& c) {
                      return ContourTracer(ZeroSet::mean_curvature, c.camera, c.settings).behaviour();
                  }});
    registry.add({"explore", 1, FeatureKind::user, false, 3, true, [](const BehaviourContext& c) {
                      return Explorer(c.camera, c.settings).behaviour(c.settings.explore_length);
                  }});
    // Strokes (§5.4, §5.5): paths for the illustration, after the outlines;
    // the stroke is the team's line, a flock's strokes its members' histories.
    registry.add({"stroke", 1, FeatureKind::user, false, 20, false, [](const BehaviourContext& c) {
                      return Steering(c.camera, c.settings, steering_settings(c)).behaviour(c.seed);
                  }});
    registry.add({"flock", 6, FeatureKind::user, false, 20, false, [](const BehaviourContext& c) {
                      return Flocking(c.camera, c.settings, steering_settings(c)).behaviour(c.seed);
                  }});
}

const BehaviourRegistry& builtin_behaviours() {
    static const BehaviourRegistry registry = [] {
        BehaviourRegistry r;
        register_builtin_behaviours(r);
        return r;
    }();
    return registry;
}

}  // namespace smarticles::agents
