#pragma once
// Colour accents on the rough mesh (§6.3): the triangles of the manager's
// polygonisation coloured round a skeleton (a point, a feature line or a
// stroke, §6.3.1) or by a primitive or a labelled group of primitives
// (§6.3.2), blended into the background (SPEC erratum: the blend is
// (1−α)·colour + α·background).
//
// The work follows the thesis's voxel neighbourhood: the mesh's triangles
// are binned into a grid of voxels, each request marks the voxels it can
// reach (within dist_max of its skeleton, or within its primitives'
// supports), and only the marked voxels are processed, in blocks, one oneTBB
// task per block with its thread's own evaluator. Every corner is a pure
// function of its position and the output is sorted by a total order, so it
// is the same for any thread count. A triangle is kept when a request gives
// one of its corners a weight above 0.
//
// Per corner, each request gives a weight w in [0, 1] (how much of its
// colour the corner keeps) and a colour w·colour + (1−w)·background:
// - around a skeleton, w = 1 − α with α = d²/dist_max² clamped to [0, 1], d
//   the distance to the closest point on the skeleton's segments and
//   dist_max = neighbourhood × the voxel's smallest edge;
// - by primitive, w = contribution_this / contribution_max (the thesis's
//   GetShadeValue: the chosen primitive's contribution, or the label's
//   primitives' summed contribution, over the largest single contribution
//   there, clamped to 1); with `blend` false, w = 1 where the chosen
//   primitive (or a primitive of the label) is the largest contributor and
//   0 elsewhere.
// Where requests overlap, the corner's colour is the average of their
// colours weighted by their w (the thesis's "average value of the colours",
// weighted so that an accent fades out without a seam where its
// neighbourhood ends: with equal weights it is the plain average), and its
// weight the same average of the w.
//
// Visibility: the corners are first projected onto the surface (Newton
// steps, SPEC §2.4) and tested with the field's hidden-line test. A triangle
// whose three corners are hidden is dropped; one with hidden and visible
// corners is split into four at its edges' midpoints (projected and tested
// too), twice, so that what is kept of it hugs its visible part; a
// sub-triangle whose three corners are hidden is dropped as well.
//
// Limits: a line shade's neighbourhood is 1 to 1024 voxels; colours are RGB
// components in [0, 1].

#include "blackboard/illustration.hpp"
#include "blackboard/mesh.hpp"
#include "engine/visibility.hpp"
#include "field/evaluator.hpp"
#include "field/field.hpp"
#include "field/model.hpp"

#include <glm/glm.hpp>

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace smarticles::engine {

/// Colour round a skeleton: a point or a polyline (a feature line, a stroke) (§6.3.1).
struct LineShade {
    std::vector<glm::dvec3> skeleton;   ///< one point or a polyline
    glm::dvec3 colour{1.0, 0.6, 0.2};   ///< RGB 0–1
    int neighbourhood = 3;              ///< voxels: dist_max = neighbourhood × the voxel's smallest edge
};

/// Colour of a primitive or group (§6.3.2), chosen by a point (its largest
/// contributor there) or by an attribute label.
struct PrimitiveShade {
    std::optional<glm::dvec3> point;    ///< pick the primitive at this point (need not be on the surface)
    std::string attr;                   ///< or by label ("" with a point)
    glm::dvec3 colour{0.4, 0.6, 1.0};
    bool blend = true;                  ///< weight by the contribution ratio (fade into neighbours) or solid
};

struct ShadingRequest {
    std::vector<LineShade> lines;
    std::vector<PrimitiveShade> primitives;
    glm::dvec3 background{1.0, 1.0, 1.0};
};

/// Largest neighbourhood of a line shade, in voxels.
inline constexpr int kMaxShadeNeighbourhood = 1024;

/// @brief Shaded triangles of the rough mesh: only triangles some request
/// colours, only their visible parts, in painter's order (farthest from the
/// eye first: by the depth of the centroid along the camera's view vector
/// there), colours averaged where requests overlap.
/// @param field the field the mesh was polygonised from
/// @param camera the view (hidden parts and painter's order)
/// @param mesh the rough mesh (blackboard::collect_mesh)
/// @param voxel_size the edges of the blackboard's voxels
/// @param request what to colour
/// @param evaluator the calling thread's own evaluator (called from oneTBB tasks)
/// @param visibility the hidden-line test on the field
/// @return the coloured triangles; empty when nothing is requested
/// @throw std::invalid_argument naming the request and what is wrong: an
/// empty skeleton, a neighbourhood out of [1, 1024], a colour component out
/// of [0, 1], a primitive shade with neither or both of a point and an attr,
/// an attr no primitive carries, a point where no primitive contributes, or
/// a voxel size that is not positive
std::vector<blackboard::ShadedTriangle> shade(const field::Field& field, const field::Camera& camera,
                                              const blackboard::Mesh& mesh, glm::dvec3 voxel_size,
                                              const ShadingRequest& request,
                                              const std::function<field::Evaluator&()>& evaluator,
                                              const Visibility& visibility);

/// The checks shade() makes of a request, alone (before a run's work):
/// @throw std::invalid_argument as shade() does
void check_request(const field::Field& field, const field::Camera& camera, const ShadingRequest& request,
                   field::Evaluator& evaluator);

/// The attribute labels of a model's primitives, in tree order: each
/// primitive's own attr or that of its nearest labelled ancestor (as
/// field::Field::primitive_label), distinct, unlabelled primitives left out
/// (for a "colour by attr" style that gives each label its own colour).
std::vector<std::string> labels(const field::Model& model);

/// A distinct, readable colour for the i-th of n labels: a fixed palette of
/// twelve light colours (ColorBrewer's Set3, its purple lightened), then light hues spread by the
/// golden angle; black lines read over every one of them (contrast ratio
/// with black at least 7).
glm::dvec3 palette_colour(std::size_t i);

}  // namespace smarticles::engine
