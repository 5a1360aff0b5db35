#pragma once
// Hidden line removal on the implicit surface itself (§6.2.7, SPEC §3): a
// point is visible when the segment from it to the eye stays outside the
// surface. The segment is marched on the field (f > iso anywhere on it means
// hidden), from just off the point to where it leaves the field's support,
// with steps of a fraction of a voxel, an eighth as long within a step of
// the surface (grazing rays), and only on the stretches of the ray inside
// some primitive's support (one Embree ray query; the field is zero
// elsewhere). The rough mesh does not decide (it mis-classifies points
// near silhouettes, which is where lines are), but it may say where to
// look first: where a ray cast against it passes between entering and
// leaving it, one sample of the field above iso proves the point hidden.

#include "blackboard/blackboard.hpp"
#include "blackboard/feature.hpp"
#include "field/evaluator.hpp"
#include "field/model.hpp"
#include "field/triangle_bvh.hpp"

#include <functional>
#include <memory>
#include <string>
#include <span>
#include <vector>

namespace smarticles::engine {

class Visibility {
public:
    /// @param step marching step along the ray (a fraction of a voxel)
    /// @param occluders the rough mesh, whose ray casts say where to sample
    ///        first (null: every point is marched)
    Visibility(const field::Field& field, const field::Camera& camera, double step,
               const field::TriangleBvh* occluders = nullptr);

    /// Whether p (on the surface) is seen from the camera.
    bool visible(field::Evaluator& ev, const glm::dvec3& p) const;

    [[nodiscard]] double step() const { return step_; }

private:
    const field::Field& field_;
    const field::Camera& camera_;
    double step_;
    double offset_;  ///< where the march starts, off the point itself
    const field::TriangleBvh* occluders_;
};

/// The board's rough mesh (every voxel's triangles) in a BVH, for
/// Visibility's ray casts.
std::unique_ptr<field::TriangleBvh> mesh_occluders(const blackboard::Blackboard& board,
                                                   const std::string& embree_config = {});

/// The visibility of every point of every line, in parallel; `evaluator`
/// gives the calling thread's own evaluator.
/// `stop`, asked before each block of points (from any thread), ends the
/// work early: the points not reached are marked hidden.
std::vector<std::vector<bool>> visible_points(const Visibility& visibility,
                                              std::span<const blackboard::FeatureLine* const> lines,
                                              const std::function<field::Evaluator&()>& evaluator,
                                              const std::function<bool()>& stop = nullptr);

}  // namespace smarticles::engine
