#include "field/detail/warp_map.hpp"

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <numbers>
#include <sstream>

namespace smarticles::field::detail {

namespace {

glm::dmat3 rotation_xyz(const glm::dvec3& deg) {
    const glm::dvec3 r = glm::radians(deg);
    const glm::dmat4 m = glm::rotate(glm::dmat4(1.0), r.z, glm::dvec3(0, 0, 1)) *
                         glm::rotate(glm::dmat4(1.0), r.y, glm::dvec3(0, 1, 0)) *
                         glm::rotate(glm::dmat4(1.0), r.x, glm::dvec3(1, 0, 0));
    return glm::dmat3(m);
}

double taper_scale(double rate, double t) { return std::max(1.0 + rate * t, kMinTaperScale); }

// Below this |rate| a bend is the identity (the arc's radius exceeds 1e12).
constexpr double kStraightBend = 1e-12;

}  // namespace

CompiledWarp compile_warp(NodeKind kind, const WarpParams& params) {
    CompiledWarp w;
    w.kind = kind;
    w.a = static_cast<int>(params.axis);
    w.b = (w.a + 1) % 3;
    w.c = (w.a + 2) % 3;
    w.rate = params.rate;
    if (kind == NodeKind::transform) {
        const glm::dmat3 r = rotation_xyz(params.rotate_deg);
        w.forward_linear = params.scale * r;
        w.inv_linear = glm::transpose(r) / params.scale;
        w.translate = params.translate;
    }
    return w;
}

namespace {

// q = W⁻¹(p), J = ∂q/∂p and, when `second` is given, ∂²q_i/∂p² (see the
// header). Returns whether any second derivative is non-zero.
bool inverse_map(const CompiledWarp& w, const glm::dvec3& p, glm::dvec3& q, glm::dmat3& jac, glm::dmat3* second) {
    // glm matrices are column-major: jac[col][row], so jac[j][i] = ∂q_i/∂p_j;
    // second[i][j][k] = ∂²q_i/∂p_j∂p_k.
    if (second)
        for (int i = 0; i < 3; ++i) second[i] = glm::dmat3(0.0);
    switch (w.kind) {
    case NodeKind::transform:
        q = w.inv_linear * (p - w.translate);
        jac = w.inv_linear;
        return false;
    case NodeKind::twist: {
        const double theta = -w.rate * p[w.a];
        const double cs = std::cos(theta), sn = std::sin(theta);
        const double pb = p[w.b], pc = p[w.c];
        q[w.a] = p[w.a];
        q[w.b] = cs * pb - sn * pc;
        q[w.c] = sn * pb + cs * pc;
        jac = glm::dmat3(0.0);
        jac[w.a][w.a] = 1.0;
        jac[w.b][w.b] = cs;
        jac[w.c][w.b] = -sn;
        jac[w.b][w.c] = sn;
        jac[w.c][w.c] = cs;
        // dθ/dp_a = -rate
        jac[w.a][w.b] = (-sn * pb - cs * pc) * -w.rate;
        jac[w.a][w.c] = (cs * pb - sn * pc) * -w.rate;
        if (second) {
            // ∂q_b/∂p_a = rate·q_c and ∂q_c/∂p_a = −rate·q_b; q is linear in (p_b, p_c).
            const double k = w.rate;
            glm::dmat3& hb = second[w.b];
            glm::dmat3& hc = second[w.c];
            hb[w.a][w.a] = -k * k * q[w.b];
            hb[w.a][w.b] = hb[w.b][w.a] = k * sn;
            hb[w.a][w.c] = hb[w.c][w.a] = k * cs;
            hc[w.a][w.a] = -k * k * q[w.c];
            hc[w.a][w.b] = hc[w.b][w.a] = -k * cs;
            hc[w.a][w.c] = hc[w.c][w.a] = k * sn;
        }
        return w.rate != 0.0;
    }
    case NodeKind::taper: {
        const double raw = 1.0 + w.rate * p[w.a];
        const double s = std::max(raw, kMinTaperScale);
        const double ds = raw > kMinTaperScale ? w.rate : 0.0;
        const double is = 1.0 / s;
        q[w.a] = p[w.a];
        q[w.b] = p[w.b] * is;
        q[w.c] = p[w.c] * is;
        jac = glm::dmat3(0.0);
        jac[w.a][w.a] = 1.0;
        jac[w.b][w.b] = is;
        jac[w.c][w.c] = is;
        jac[w.a][w.b] = -p[w.b] * ds * is * is;
        jac[w.a][w.c] = -p[w.c] * ds * is * is;
        if (second) {
            // q_b = p_b / s(p_a): ∂²/∂p_a² = 2 p_b s'²/s³, ∂²/∂p_a∂p_b = −s'/s².
            for (const int i : {w.b, w.c}) {
                second[i][w.a][w.a] = 2.0 * p[i] * ds * ds * is * is * is;
                second[i][w.a][i] = second[i][i][w.a] = -ds * is * is;
            }
        }
        return ds != 0.0;
    }
    case NodeKind::bend: {
        const double k = w.rate;
        jac = glm::dmat3(1.0);
        q = p;
        if (std::abs(k) < kStraightBend) return false;
        const double u = 1.0 - k * p[w.b];
        const double v = k * p[w.a];
        const double rho = std::max(std::sqrt(u * u + v * v), 1e-300);
        q[w.a] = std::atan2(v, u) / k;
        q[w.b] = (1.0 - rho) / k;
        jac[w.a][w.a] = u / (rho * rho);
        jac[w.b][w.a] = v / (rho * rho);
        jac[w.a][w.b] = -v / rho;
        jac[w.b][w.b] = u / rho;
        if (second) {
            // Derivatives of u/ρ², v/ρ², −v/ρ, u/ρ through ∂u/∂p_b = −k, ∂v/∂p_a = k.
            const double r2 = rho * rho, r3 = r2 * rho, r4 = r2 * r2;
            glm::dmat3& ha = second[w.a];
            glm::dmat3& hb = second[w.b];
            ha[w.a][w.a] = -2.0 * k * u * v / r4;
            ha[w.a][w.b] = ha[w.b][w.a] = k * (u * u - v * v) / r4;
            ha[w.b][w.b] = 2.0 * k * u * v / r4;
            hb[w.a][w.a] = -k * u * u / r3;
            hb[w.a][w.b] = hb[w.b][w.a] = -k * u * v / r3;
            hb[w.b][w.b] = -k * v * v / r3;
        }
        return true;
    }
    default:
        q = p;
        jac = glm::dmat3(1.0);
        return false;
    }
}

}  // namespace

void inverse_warp(const CompiledWarp& w, const glm::dvec3& p, glm::dvec3& q, glm::dmat3& jac) {
    inverse_map(w, p, q, jac, nullptr);
}

bool inverse_warp(const CompiledWarp& w, const glm::dvec3& p, glm::dvec3& q, glm::dmat3& jac,
                  glm::dmat3 (&second)[3]) {
    return inverse_map(w, p, q, jac, second);
}

glm::dvec3 forward_warp(const CompiledWarp& w, const glm::dvec3& q) {
    glm::dvec3 p = q;
    switch (w.kind) {
    case NodeKind::transform:
        return w.forward_linear * q + w.translate;
    case NodeKind::twist: {
        const double theta = w.rate * q[w.a];
        const double cs = std::cos(theta), sn = std::sin(theta);
        p[w.b] = cs * q[w.b] - sn * q[w.c];
        p[w.c] = sn * q[w.b] + cs * q[w.c];
        return p;
    }
    case NodeKind::taper: {
        const double s = taper_scale(w.rate, q[w.a]);
        p[w.b] = q[w.b] * s;
        p[w.c] = q[w.c] * s;
        return p;
    }
    case NodeKind::bend: {
        const double k = w.rate;
        if (std::abs(k) < kStraightBend) return p;
        const double theta = k * q[w.a];
        const double r = 1.0 - k * q[w.b];
        p[w.a] = std::sin(theta) * r / k;
        p[w.b] = (1.0 - std::cos(theta) * r) / k;
        return p;
    }
    default:
        return p;
    }
}

TransformRun TransformRun::over(const CompiledWarp& w, const Box& child, const TransformRun* child_run) {
    if (child_run == nullptr) return {w.forward_linear, w.translate, child};
    return {w.forward_linear * child_run->linear, w.forward_linear * child_run->translate + w.translate,
            child_run->base};
}

Box TransformRun::bounds() const {
    if (base.empty()) return base;
    Box out;
    for (int i = 0; i < 8; ++i) out.extend(linear * base.corner(i) + translate);
    return out;
}

Box warp_bounds(const CompiledWarp& w, const Box& child) {
    if (child.empty()) return child;
    Box out;
    switch (w.kind) {
    case NodeKind::transform:
        for (int i = 0; i < 8; ++i) out.extend(forward_warp(w, child.corner(i)));
        return out;
    case NodeKind::twist: {
        double r2 = 0.0;
        for (int i = 0; i < 8; ++i) {
            const glm::dvec3 c = child.corner(i);
            r2 = std::max(r2, c[w.b] * c[w.b] + c[w.c] * c[w.c]);
        }
        const double r = std::sqrt(r2);
        out = child;
        out.lo[w.b] = out.lo[w.c] = -r;
        out.hi[w.b] = out.hi[w.c] = r;
        return out;
    }
    case NodeKind::taper:
        // p_b = q_b · s(q_a) is bilinear in (q_b, s) and s is monotone in q_a:
        // the corners are the extremes.
        for (int i = 0; i < 8; ++i) out.extend(forward_warp(w, child.corner(i)));
        return out;
    case NodeKind::bend: {
        if (std::abs(w.rate) < kStraightBend) return child;
        // The image of the (a, b) rectangle is an annular sector; its extremes
        // lie at the corners or where the arc crosses a multiple of π/2.
        const double k = w.rate;
        const double t0 = std::min(k * child.lo[w.a], k * child.hi[w.a]);
        const double t1 = std::max(k * child.lo[w.a], k * child.hi[w.a]);
        auto add = [&](double theta) {
            for (double qb : {child.lo[w.b], child.hi[w.b]}) {
                const double r = 1.0 - k * qb;
                glm::dvec3 p(0.0);
                p[w.a] = std::sin(theta) * r / k;
                p[w.b] = (1.0 - std::cos(theta) * r) / k;
                for (double qc : {child.lo[w.c], child.hi[w.c]}) {
                    p[w.c] = qc;
                    out.extend(p);
                }
            }
        };
        add(t0);
        add(t1);
        const double quarter = std::numbers::pi / 2.0;
        for (double m = std::ceil(t0 / quarter); m * quarter <= t1; m += 1.0) add(m * quarter);
        return out;
    }
    default:
        return child;
    }
}

std::string warp_domain_problem(const CompiledWarp& w, const Box& child) {
    if (child.empty()) return {};
    std::ostringstream why;
    if (w.kind == NodeKind::taper) {
        const double smin = std::min(1.0 + w.rate * child.lo[w.a], 1.0 + w.rate * child.hi[w.a]);
        if (smin <= 2.0 * kMinTaperScale) {
            why << "expected a rate whose scale 1 + rate*t stays above " << 2.0 * kMinTaperScale
                << " over the child's bounds, got scale " << smin;
        }
    } else if (w.kind == NodeKind::bend && std::abs(w.rate) >= kStraightBend) {
        const double k = w.rate;
        const double turn = std::max(std::abs(k * child.lo[w.a]), std::abs(k * child.hi[w.a]));
        const double rmin = std::min(1.0 - k * child.lo[w.b], 1.0 - k * child.hi[w.b]);
        if (turn >= 0.95 * std::numbers::pi) {
            why << "expected a rate that bends the child's bounds by less than 0.95*pi radians, got a bend of "
                << turn << " radians";
        } else if (rmin <= 0.05) {
            why << "expected a rate whose arc stays outside its centre over the child's bounds (1 - rate*t > 0.05), got "
                << rmin;
        }
    }
    return why.str();
}

}  // namespace smarticles::field::detail
