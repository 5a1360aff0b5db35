// Building BlobTrees in code: the factories only record parameters; the
// rules are the loader's, applied when the tree becomes a Model.

#include "api/detail.hpp"

namespace smarticles {

const char* to_string(NodeKind kind) {
    switch (kind) {
    case NodeKind::point: return "point";
    case NodeKind::line: return "line";
    case NodeKind::circle: return "circle";
    case NodeKind::disc: return "disc";
    case NodeKind::rect: return "rect";
    case NodeKind::blend: return "blend";
    case NodeKind::union_: return "union";
    case NodeKind::intersection: return "intersection";
    case NodeKind::difference: return "difference";
    case NodeKind::ricci: return "ricci";
    case NodeKind::transform: return "transform";
    case NodeKind::twist: return "twist";
    case NodeKind::taper: return "taper";
    case NodeKind::bend: return "bend";
    }
    return "?";
}

namespace {
Node::Data primitive(NodeKind kind, Vec3 v0, Vec3 v1, Vec3 v2, double size, double radius) {
    Node::Data d;
    d.kind = kind;
    d.v0 = v0;
    d.v1 = v1;
    d.v2 = v2;
    d.size = size;
    d.radius = radius;
    return d;
}
Node::Data inner(NodeKind kind, std::vector<Node> children) {
    Node::Data d;
    d.kind = kind;
    d.children = std::move(children);
    return d;
}
Node::Data warp(NodeKind kind, Axis axis, double rate, Node child) {
    Node::Data d = inner(kind, {std::move(child)});
    d.axis = axis;
    d.rate = rate;
    return d;
}
}  // namespace

#define SMARTICLES_MAKE(expr) Node(std::make_shared<const Node::Data>(expr))

Node Node::point(Vec3 center, double radius) {
    return SMARTICLES_MAKE(primitive(NodeKind::point, center, {}, {}, 0.0, radius));
}
Node Node::line(Vec3 a, Vec3 b, double radius) {
    return SMARTICLES_MAKE(primitive(NodeKind::line, a, b, {}, 0.0, radius));
}
Node Node::circle(Vec3 center, Vec3 normal, double ring, double radius) {
    return SMARTICLES_MAKE(primitive(NodeKind::circle, center, normal, {}, ring, radius));
}
Node Node::disc(Vec3 center, Vec3 normal, double disc_radius, double radius) {
    return SMARTICLES_MAKE(primitive(NodeKind::disc, center, normal, {}, disc_radius, radius));
}
Node Node::rect(Vec3 center, Vec3 u, Vec3 v, double radius) {
    return SMARTICLES_MAKE(primitive(NodeKind::rect, center, u, v, 0.0, radius));
}
Node Node::blend(std::vector<Node> children) { return SMARTICLES_MAKE(inner(NodeKind::blend, std::move(children))); }
Node Node::union_(std::vector<Node> children) { return SMARTICLES_MAKE(inner(NodeKind::union_, std::move(children))); }
Node Node::intersection(std::vector<Node> children) {
    return SMARTICLES_MAKE(inner(NodeKind::intersection, std::move(children)));
}
Node Node::difference(std::vector<Node> children) {
    return SMARTICLES_MAKE(inner(NodeKind::difference, std::move(children)));
}
Node Node::ricci(double n, std::vector<Node> children) {
    Data d = inner(NodeKind::ricci, std::move(children));
    d.ricci_n = n;
    return SMARTICLES_MAKE(std::move(d));
}
Node Node::transform(const Transform& t, Node child) {
    Data d = inner(NodeKind::transform, {std::move(child)});
    d.transform = t;
    return SMARTICLES_MAKE(std::move(d));
}
Node Node::twist(Axis axis, double rate, Node child) {
    return SMARTICLES_MAKE(warp(NodeKind::twist, axis, rate, std::move(child)));
}
Node Node::taper(Axis axis, double rate, Node child) {
    return SMARTICLES_MAKE(warp(NodeKind::taper, axis, rate, std::move(child)));
}
Node Node::bend(Axis axis, double rate, Node child) {
    return SMARTICLES_MAKE(warp(NodeKind::bend, axis, rate, std::move(child)));
}

Node Node::with_weight(double w) const {
    Data d = *data_;
    d.weight = w;
    return SMARTICLES_MAKE(std::move(d));
}
Node Node::with_attr(std::string attr) const {
    Data d = *data_;
    d.attr = std::move(attr);
    return SMARTICLES_MAKE(std::move(d));
}

#undef SMARTICLES_MAKE

NodeKind Node::kind() const { return data_->kind; }
const std::string& Node::attr() const { return data_->attr; }
const std::vector<Node>& Node::children() const { return data_->children; }

}  // namespace smarticles
