#pragma once
// Test models built in code: sphere clusters and one model per node type.

#include "field/field.hpp"
#include "tests/util/tree_builder.hpp"

#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace smarticles::test {

/// `n` point primitives of radius `radius` with centres uniform in a cube of
/// edge `edge`, under one operator.
inline field::Model sphere_cluster(int n, unsigned seed, double edge = 3.0, double radius = 1.0,
                                   NodeKind op = NodeKind::union_) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-0.5 * edge, 0.5 * edge);
    TreeBuilder b;
    std::vector<std::uint32_t> kids;
    for (int i = 0; i < n; ++i) kids.push_back(b.point({u(rng), u(rng), u(rng)}, radius));
    b.op(op, kids);
    return b.model();
}

/// The model seen by the default camera of its field's bounds.
inline field::Model with_default_camera(field::Model m) {
    const field::Field f(m);
    m.camera = field::default_camera(f.bounds());
    return m;
}

/// A dense union: `n` balls of radius 1 in a cube of edge ∛n (about one
/// centre per unit volume), seen by the default camera.
inline field::Model dense_cluster(int n, unsigned seed) {
    return with_default_camera(sphere_cluster(n, seed, std::cbrt(static_cast<double>(n)), 1.0));
}

/// One small model per node type, each with a name.
inline std::vector<std::pair<std::string, field::Model>> node_type_models() {
    std::vector<std::pair<std::string, field::Model>> out;
    auto two = [&](const std::string& name, NodeKind op) {
        TreeBuilder b;
        const auto a = b.point({-0.4, 0.1, 0}, 1.5);
        const auto c = b.line({0.2, -0.5, 0.1}, {0.6, 0.7, -0.2}, 1.0);
        b.op(op, {a, c}, 3.0);
        out.emplace_back(name, b.model());
    };
    {
        TreeBuilder b;
        b.point({0.1, 0.2, 0.3}, 1.3, 0.9);
        out.emplace_back("point", b.model());
    }
    {
        TreeBuilder b;
        b.line({-1, 0, 0}, {1, 0.5, 0.2}, 1.0);
        out.emplace_back("line", b.model());
    }
    {
        TreeBuilder b;
        b.circle({0, 0, 0}, {0.2, 1, 0.3}, 1.5, 1.0);
        out.emplace_back("circle", b.model());
    }
    {
        TreeBuilder b;
        b.disc({0, 0, 0}, {1, 0.3, 0.2}, 1.0, 0.9);
        out.emplace_back("disc", b.model());
    }
    {
        TreeBuilder b;
        b.rect({0, 0, 0}, {1.2, 0.1, 0}, {0.3, 0.8, 0.2}, 0.9);
        out.emplace_back("rect", b.model());
    }
    two("blend", NodeKind::blend);
    two("union", NodeKind::union_);
    two("intersection", NodeKind::intersection);
    two("difference", NodeKind::difference);
    two("ricci", NodeKind::ricci);
    auto warped = [&](const std::string& name, NodeKind kind, field::WarpParams w) {
        TreeBuilder b;
        const auto l = b.line({-1.0, 0.1, 0.05}, {1.0, -0.1, 0.1}, 0.8);
        const auto r = b.rect({0.0, 0.0, 0.3}, {0.8, 0.0, 0.0}, {0.0, 0.2, 0.5}, 0.6);
        const auto bl = b.op(NodeKind::blend, {l, r});
        b.warp(kind, w, bl);
        out.emplace_back(name, b.model());
    };
    field::WarpParams t;
    t.translate = {0.3, -0.2, 0.5};
    t.rotate_deg = {20, -35, 50};
    t.scale = 1.3;
    warped("transform", NodeKind::transform, t);
    field::WarpParams tw;
    tw.axis = field::Axis::x;
    tw.rate = 1.1;
    warped("twist", NodeKind::twist, tw);
    field::WarpParams tp;
    tp.axis = field::Axis::x;
    tp.rate = 0.3;
    warped("taper", NodeKind::taper, tp);
    field::WarpParams bd;
    bd.axis = field::Axis::x;
    bd.rate = 0.5;
    warped("bend", NodeKind::bend, bd);
    {
        // Warps nested in warps, under CSG.
        TreeBuilder b;
        const auto d = b.disc({0, 0, 0}, {0, 0, 1}, 0.8, 0.7);
        field::WarpParams w1;
        w1.axis = field::Axis::z;
        w1.rate = 0.8;
        const auto tw1 = b.warp(NodeKind::twist, w1, d);
        field::WarpParams w2;
        w2.rotate_deg = {30, 0, 10};
        w2.translate = {0.2, 0, 0};
        const auto tr = b.warp(NodeKind::transform, w2, tw1);
        const auto p = b.point({0.4, 0.3, 0}, 1.2);
        b.op(NodeKind::difference, {tr, p});
        out.emplace_back("nested", b.model());
    }
    return out;
}

}  // namespace smarticles::test
