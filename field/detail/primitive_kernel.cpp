#include "field/detail/primitive_kernel.hpp"

#include <cmath>

namespace smarticles::field::detail {

CompiledPrimitive compile_primitive(NodeKind kind, const PrimitiveParams& prm) {
    CompiledPrimitive p;
    p.kind = kind;
    p.p0 = prm.p0;
    p.p1 = prm.p1;
    p.p2 = prm.p2;
    p.size = prm.size;
    p.weight = prm.weight;
    p.r2 = prm.radius * prm.radius;
    p.inv_r2 = 1.0 / p.r2;
    if (kind == NodeKind::line) {
        p.p1 = prm.p1 - prm.p0;
        const double len2 = glm::dot(p.p1, p.p1);
        p.inv_len2 = len2 > 0.0 ? 1.0 / len2 : 0.0;
    } else if (kind == NodeKind::rect) {
        const double uu = glm::dot(prm.p1, prm.p1), uv = glm::dot(prm.p1, prm.p2),
                     vv = glm::dot(prm.p2, prm.p2);
        const double det = uu * vv - uv * uv;
        if (!(det > 1e-18 * uu * vv)) {
            // u and v (nearly) parallel, or zero: the parallelogram is the
            // segment c ± (|u| + |v|) d along their common direction d (the
            // loader refuses such rects; trees built in code may hold them).
            const glm::dvec3 d = uu >= vv ? prm.p1 : prm.p2;
            const double dl = std::sqrt(std::max(uu, vv));
            const glm::dvec3 e = dl > 0.0 ? (std::sqrt(uu) + std::sqrt(vv)) / dl * d : glm::dvec3(0.0);
            p.kind = NodeKind::line;
            p.p0 = prm.p0 - e;
            p.p1 = 2.0 * e;
            const double len2 = glm::dot(p.p1, p.p1);
            p.inv_len2 = len2 > 0.0 ? 1.0 / len2 : 0.0;
            return p;
        }
        p.g_uu = vv / det;
        p.g_uv = -uv / det;
        p.g_vv = uu / det;
        p.normal = glm::normalize(glm::cross(prm.p1, prm.p2));
    } else if (kind == NodeKind::circle || kind == NodeKind::disc) {
        p.p1 = glm::normalize(prm.p1);
    }
    return p;
}

Box primitive_support(NodeKind kind, const PrimitiveParams& prm) {
    const double r = prm.radius;
    Box b;
    switch (kind) {
    case NodeKind::point:
        b.extend(prm.p0);
        break;
    case NodeKind::line:
        b.extend(prm.p0);
        b.extend(prm.p1);
        break;
    case NodeKind::circle:
    case NodeKind::disc: {
        // Extent of a circle of radius ρ with unit normal n along axis i: ρ·sqrt(1 - n_i²).
        const glm::dvec3 n = glm::normalize(prm.p1);
        const glm::dvec3 e = prm.size * glm::sqrt(glm::max(glm::dvec3(1.0) - n * n, glm::dvec3(0.0)));
        b.extend(prm.p0 - e);
        b.extend(prm.p0 + e);
        break;
    }
    case NodeKind::rect: {
        const glm::dvec3 e = glm::abs(prm.p1) + glm::abs(prm.p2);
        b.extend(prm.p0 - e);
        b.extend(prm.p0 + e);
        break;
    }
    default:
        break;
    }
    return b.inflated(r);
}

}  // namespace smarticles::field::detail
