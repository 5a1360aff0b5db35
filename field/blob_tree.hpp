#pragma once
// The BlobTree as loaded (SPEC §2, seed §2.2.3 [WGG99]): primitives at the
// leaves, blending / CSG operators and warps at the inner nodes. Nodes live in
// one array and refer to each other by index, so that no algorithm over the
// tree needs recursion proportional to its depth at load time. The tree is the
// editable description; evaluators walk the compiled Tape instead.

#include "field/box.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace smarticles::field {

enum class NodeKind : std::uint8_t {
    // primitives (leaves)
    point, line, circle, disc, rect,
    // operators (n-ary)
    blend, union_, intersection, difference, ricci,
    // warps and transforms (one child)
    transform, twist, taper, bend,
};

/// Name of a node kind as written in the model format ("point", "union", ...).
const char* to_string(NodeKind kind);

inline bool is_primitive(NodeKind k) { return k <= NodeKind::rect; }
inline bool is_operator(NodeKind k) { return k >= NodeKind::blend && k <= NodeKind::ricci; }
inline bool is_warp(NodeKind k) { return k >= NodeKind::transform; }

/// Skeleton and kernel parameters of a primitive (SPEC §2.1). Which vectors
/// are used depends on the kind:
///   point  p0 = center
///   line   p0 = a, p1 = b
///   circle p0 = center, p1 = unit normal, size = ring radius
///   disc   p0 = center, p1 = unit normal, size = disc radius
///   rect   p0 = center, p1 = u, p2 = v (half-edge vectors)
struct PrimitiveParams {
    glm::dvec3 p0{0.0}, p1{0.0}, p2{0.0};
    double size = 0.0;
    double radius = 1.0;  ///< radius of influence R
    double weight = 1.0;  ///< w: f = w on the skeleton
};

/// Axis of a twist, taper or bend warp.
enum class Axis : std::uint8_t { x = 0, y = 1, z = 2 };

/// Parameters of a warp node (SPEC §2.2). `transform` maps the child's space
/// to the parent's as p = translate + scale * R(rotate_deg) * q.
struct WarpParams {
    glm::dvec3 translate{0.0};
    glm::dvec3 rotate_deg{0.0};
    double scale = 1.0;
    Axis axis = Axis::z;
    double rate = 0.0;
};

struct Node {
    NodeKind kind = NodeKind::blend;
    std::string attr;                  ///< label, empty when none (§6.3.2)
    std::vector<std::uint32_t> children;
    PrimitiveParams prim;              ///< primitives only
    WarpParams warp;                   ///< warps only
    double ricci_n = 1.0;              ///< ricci only
    std::string path;                  ///< JSON path, for messages
};

/// @brief A BlobTree: nodes by index, the root, and model-level settings.
class BlobTree {
public:
    std::vector<Node> nodes;
    std::uint32_t root = 0;

    [[nodiscard]] std::size_t primitive_count() const;
    /// Maximum nesting depth (a lone primitive has depth 1).
    [[nodiscard]] std::size_t depth() const;
    /// Distinct attribute labels in the order they first appear (preorder).
    [[nodiscard]] std::vector<std::string> labels() const;
};

}  // namespace smarticles::field
