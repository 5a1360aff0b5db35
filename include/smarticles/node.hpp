#pragma once
/// @file
/// @brief Building a BlobTree in code: primitives, operators and warps.
///
/// A Node is an immutable value; copies share their subtrees. The factory
/// functions take the same parameters as the model format
/// (docs/model-format.md) and nothing is checked until the tree becomes a
/// Model (Model::build()), which applies the same rules as the JSON loader
/// and names a bad value by its JSON path in the tree, e.g.
/// `root.children[1].radius: expected a positive number, got -1`.
///
/// @code
/// using smarticles::Node;
/// const Node body = Node::union_({
///     Node::point({0, 0, 0}, 2.0),
///     Node::point({0, 1.5, 0}, 1.4).with_attr("head")});
/// @endcode

#include <smarticles/vec.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace smarticles {

/// @brief The kind of a BlobTree node, named as in the model format.
enum class NodeKind : std::uint8_t {
    point,         ///< primitive: a point skeleton (a sphere)
    line,          ///< primitive: a segment skeleton (a capsule)
    circle,        ///< primitive: a circle skeleton (a torus)
    disc,          ///< primitive: a filled disc skeleton
    rect,          ///< primitive: a filled parallelogram skeleton (a rounded slab)
    blend,         ///< operator: sum of the children's fields
    union_,        ///< operator: maximum (CSG union, makes creases)
    intersection,  ///< operator: minimum (CSG intersection)
    difference,    ///< operator: the first child minus the others
    ricci,         ///< operator: Ricci blend with exponent n
    transform,     ///< warp: translate, rotate, scale
    twist,         ///< warp: rotation about an axis growing along it
    taper,         ///< warp: scaling across an axis growing along it
    bend,          ///< warp: an axis bent into a circular arc
};

/// @brief The name of a node kind in the model format ("point", "union", ...).
const char* to_string(NodeKind kind);

/// @brief The axis of a twist, taper or bend warp.
enum class Axis : std::uint8_t { x, y, z };

/// @brief The parameters of a `transform` node: a point q of the child maps
/// to translate + scale · R(rotate_deg) · q, rotations applied about x, then
/// y, then z.
struct Transform {
    Vec3 translate{};     ///< translation
    Vec3 rotate_deg{};    ///< rotation angles in degrees about x, y and z
    double scale = 1.0;   ///< uniform scale (> 0)
};

/// @brief A node of a BlobTree built in code.
class Node {
public:
    /// @brief A point primitive (a sphere).
    /// @param center the skeleton point
    /// @param radius the radius of influence R (> 0)
    static Node point(Vec3 center, double radius);
    /// @brief A line primitive (a capsule) from `a` to `b`.
    static Node line(Vec3 a, Vec3 b, double radius);
    /// @brief A circle primitive (a torus).
    /// @param center the circle's centre
    /// @param normal the circle's axis (non-zero, need not be unit)
    /// @param ring the circle's radius (> 0)
    /// @param radius the radius of influence R (> 0)
    static Node circle(Vec3 center, Vec3 normal, double ring, double radius);
    /// @brief A disc primitive: a filled disc skeleton of radius `disc_radius`.
    static Node disc(Vec3 center, Vec3 normal, double disc_radius, double radius);
    /// @brief A rect primitive: the parallelogram center ± u ± v (half-edge
    /// vectors, not parallel, need not be unit).
    static Node rect(Vec3 center, Vec3 u, Vec3 v, double radius);

    /// @brief A smooth blend: the sum of the children's fields.
    static Node blend(std::vector<Node> children);
    /// @brief A CSG union: the maximum of the children's fields.
    static Node union_(std::vector<Node> children);
    /// @brief A CSG intersection: the minimum of the children's fields.
    static Node intersection(std::vector<Node> children);
    /// @brief The first child minus the others: min(f0, 2·iso − f1, ...).
    static Node difference(std::vector<Node> children);
    /// @brief A Ricci blend (Σ f_i^n)^(1/n), tending to the union as n grows.
    /// @param n the exponent (> 0)
    /// @param children the blended nodes
    static Node ricci(double n, std::vector<Node> children);

    /// @brief The child moved, rotated and scaled.
    static Node transform(const Transform& t, Node child);
    /// @brief The child twisted about `axis` by `rate` radians per unit along it.
    static Node twist(Axis axis, double rate, Node child);
    /// @brief The child's cross-section scaled by 1 + rate · (coordinate along `axis`).
    static Node taper(Axis axis, double rate, Node child);
    /// @brief The child's `axis` bent into an arc of curvature `rate`.
    static Node bend(Axis axis, double rate, Node child);

    /// @brief This node with the primitive weight w (finite, non-zero; negative
    /// subtracts in a blend). Only primitives take a weight.
    [[nodiscard]] Node with_weight(double w) const;
    /// @brief This node with the label `attr` (any node may carry one; a
    /// primitive's label is its own or that of its nearest labelled ancestor).
    [[nodiscard]] Node with_attr(std::string attr) const;

    /// @brief The node's kind.
    [[nodiscard]] NodeKind kind() const;
    /// @brief The node's label, empty when none.
    [[nodiscard]] const std::string& attr() const;
    /// @brief The children (operators), the one child (warps), or none (primitives).
    [[nodiscard]] const std::vector<Node>& children() const;

    /// The node's parameters, for the library's own conversion to a model.
    struct Data;
    /// @brief The node's parameters (the library reads them to build the model).
    [[nodiscard]] const Data& data() const { return *data_; }

private:
    explicit Node(std::shared_ptr<const Data> data) : data_(std::move(data)) {}
    std::shared_ptr<const Data> data_;
};

}  // namespace smarticles
