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
#include <optional>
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

/// Puts a point near `x` (on the chord between two points of a line of the
/// kind, `along` it, `reach` long) onto the line's feature; none where it
/// fails.
using FeatureSnap = std::function<std::optional<glm::dvec3>(field::Evaluator&, blackboard::FeatureKind,
                                                             const glm::dvec3& x, const glm::dvec3& along, double reach)>;

/// How refine_visibility_changes found its points.
struct RefineStats {
    std::size_t from_outlines = 0;  ///< where an outline in front crosses the segment's image
    std::size_t by_bisection = 0;   ///< elsewhere
};

/// Where a line's visibility changes between two of its points, the point
/// of its feature where it changes is inserted between them as a visible
/// point: the line's visible run then ends where its feature is hidden,
/// not up to a whole step short. Mostly the feature goes behind another
/// part of the surface (a T-junction, as the eye sees it): there a traced
/// outline (silhouette or crease) in front crosses the segment's image.
/// The crossing is refined on the features themselves (the outline's and
/// the line's points there snapped onto their features, and their chords'
/// directions through them met in the image), moved half of
/// 1/2^bisections of the segment towards the visible end, snapped, and
/// checked visible by one march (where it is not, steps towards the
/// visible end and bisection back find it). Elsewhere the segment's chord
/// is bisected `bisections` times, each probe snapped onto the feature and
/// marched to the eye, and the visible end of the final bracket is the
/// point. Where every snap fails, nothing is inserted. The changes are
/// found in parallel over the lines (reading all of them), then inserted;
/// the result does not depend on the threads. Returns the points inserted.
std::size_t refine_visibility_changes(const Visibility& visibility, const field::Camera& camera,
                                      std::span<blackboard::FeatureLine* const> lines,
                                      std::span<std::vector<bool>* const> visible,
                                      const std::function<field::Evaluator&()>& evaluator, const FeatureSnap& snap,
                                      int bisections = 5, const std::function<bool()>& stop = nullptr,
                                      RefineStats* stats = nullptr);

}  // namespace smarticles::engine
