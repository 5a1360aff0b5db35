#pragma once
// Building BlobTrees in tests without JSON.

#include "field/model.hpp"

#include <initializer_list>
#include <string>

namespace smarticles::test {

using field::NodeKind;

class TreeBuilder {
public:
    std::uint32_t add(field::Node n) {
        tree_.nodes.push_back(std::move(n));
        return static_cast<std::uint32_t>(tree_.nodes.size() - 1);
    }
    std::uint32_t prim(NodeKind kind, glm::dvec3 p0, glm::dvec3 p1, glm::dvec3 p2, double size, double radius,
                       double weight = 1.0, std::string attr = {}) {
        field::Node n;
        n.kind = kind;
        n.prim = {p0, p1, p2, size, radius, weight};
        n.attr = std::move(attr);
        return add(std::move(n));
    }
    std::uint32_t point(glm::dvec3 c, double radius, double weight = 1.0, std::string attr = {}) {
        return prim(NodeKind::point, c, {}, {}, 0.0, radius, weight, std::move(attr));
    }
    std::uint32_t line(glm::dvec3 a, glm::dvec3 b, double radius) { return prim(NodeKind::line, a, b, {}, 0.0, radius); }
    std::uint32_t circle(glm::dvec3 c, glm::dvec3 normal, double ring, double radius) {
        return prim(NodeKind::circle, c, glm::normalize(normal), {}, ring, radius);
    }
    std::uint32_t disc(glm::dvec3 c, glm::dvec3 normal, double disc_radius, double radius) {
        return prim(NodeKind::disc, c, glm::normalize(normal), {}, disc_radius, radius);
    }
    std::uint32_t rect(glm::dvec3 c, glm::dvec3 u, glm::dvec3 v, double radius) {
        return prim(NodeKind::rect, c, u, v, 0.0, radius);
    }
    std::uint32_t op(NodeKind kind, std::initializer_list<std::uint32_t> children, double ricci_n = 2.0) {
        field::Node n;
        n.kind = kind;
        n.children = children;
        n.ricci_n = ricci_n;
        return add(std::move(n));
    }
    std::uint32_t op(NodeKind kind, std::vector<std::uint32_t> children) {
        field::Node n;
        n.kind = kind;
        n.children = std::move(children);
        return add(std::move(n));
    }
    std::uint32_t warp(NodeKind kind, field::WarpParams params, std::uint32_t child) {
        field::Node n;
        n.kind = kind;
        n.warp = params;
        n.children = {child};
        return add(std::move(n));
    }
    /// The model with the last added node as root.
    field::Model model(double iso = 0.5) const {
        field::Model m;
        m.name = "test";
        m.iso = iso;
        m.tree = tree_;
        m.tree.root = static_cast<std::uint32_t>(tree_.nodes.size() - 1);
        return m;
    }

private:
    field::BlobTree tree_;
};

}  // namespace smarticles::test
