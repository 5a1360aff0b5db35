#include "field/evaluator.hpp"

#include "field/detail/primitive_kernel.hpp"
#include "field/detail/region_cache.hpp"
#include "field/detail/warp_map.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace smarticles::field {

namespace {

constexpr std::size_t kMaxCachedRegions = 1u << 16;
constexpr std::int64_t kCellLimit = std::int64_t{1} << 20;  // cells per axis the key can hold

}  // namespace

Evaluator::Evaluator(const Field& field, Restriction restriction)
    : field_(field), restriction_(restriction), slot_(field.counter().acquire()) {}

Evaluator::Evaluator(const Field& field, EvaluationCounter* run, Restriction restriction)
    : field_(field), restriction_(restriction), slot_(field.counter().acquire()), run_(run),
      run_slot_(run ? run->acquire() : nullptr) {}

Evaluator::~Evaluator() {
    field_.counter().release(slot_);
    if (run_) run_->release(run_slot_);
}

namespace {

// The chain rule through a warp for a primitive evaluated at q(p): the
// gradient g and Hessian h with respect to q become Jᵀ h J + Σ_i g_i ∂²q_i/∂p².
glm::dmat3 hessian_to_world(const glm::dmat3& h, const glm::dvec3& g, const glm::dmat3& jac, const glm::dmat3 (&q2)[3],
                            bool curved) {
    glm::dmat3 out = glm::transpose(jac) * h * jac;
    if (curved) out += g.x * q2[0] + g.y * q2[1] + g.z * q2[2];
    return out;
}

// A selected operand's contribution to Sample::part (splitmix64's finaliser
// of its node id, so that XORs of different sets do not collide in practice).
std::uint64_t choice(std::uint32_t node) {
    std::uint64_t z = (static_cast<std::uint64_t>(node) + 1) * 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
// The part inside a difference where its subtrahends' omitted operands win.
constexpr std::uint64_t kSubtrahendsAbsent = 0x5A17C0DEull;

}  // namespace

template <bool kHessian>
Sample Evaluator::walk(const Tape& tape, const glm::dvec3& p, std::vector<Contribution>* contributions,
                       [[maybe_unused]] glm::dmat3* hessian) {
    if (tape.empty()) {
        if constexpr (kHessian) *hessian = glm::dmat3(0.0);
        return {};
    }
    if (values_.size() < tape.max_values) values_.resize(tape.max_values);
    if (points_.size() < tape.max_points) points_.resize(tape.max_points);
    if constexpr (kHessian) {
        if (hessians_.size() < tape.max_values) hessians_.resize(tape.max_values);
        if (seconds_.size() < tape.max_points) seconds_.resize(tape.max_points);
    }
    const auto& prims = field_.primitives();
    const auto& warps = field_.warps();
    const double two_iso = 2.0 * field_.iso();

    ValueEntry* vs = values_.data();  // value stack, vs[top - 1] is the top
    [[maybe_unused]] glm::dmat3* hs = hessians_.data();  // Hessians of the value stack (kHessian)
    std::size_t top = 0;
    PointEntry* ps = points_.data();
    [[maybe_unused]] PointSecond* ss = seconds_.data();  // second derivatives of the point stack (kHessian)
    std::size_t ptop = 0;
    ps[0].q = p;
    ps[0].jac = glm::dmat3(1.0);
    if constexpr (kHessian) ss[0].curved = false;

    for (const Instruction& ins : tape.code) {
        switch (ins.op) {
        case Opcode::prim: {
            glm::dvec3 g;
            double v;
            if constexpr (kHessian) {
                glm::dmat3 h;
                v = detail::primitive_value(prims[ins.arg], ps[ptop].q, g, h);
                hs[top] = ptop == 0 || v == 0.0 ? h : hessian_to_world(h, g, ps[ptop].jac, ss[ptop].q2, ss[ptop].curved);
            } else {
                v = detail::primitive_value(prims[ins.arg], ps[ptop].q, g);
            }
            // ∇_p f = Jᵀ ∇_q f (g * J is the row vector gᵀ J).
            vs[top++] = {v, ptop == 0 ? g : g * ps[ptop].jac, 0, ins.node};
            if (contributions && v != 0.0) contributions->push_back({ins.arg, v});
            break;
        }
        case Opcode::point_blend: {
            // Σ w (1 − d²/R²)³ over a block of point primitives, branch-free:
            // a primitive outside its support adds exactly 0, so a pruned
            // block sums to the same bits as the whole one. The Hessian of
            // each term is s I + 24 w t/R⁴ d dᵀ (s the gradient's factor).
            const PointBlock& b = tape.points;
            const glm::dvec3 q = ps[ptop].q;
            double v = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
            [[maybe_unused]] double hd = 0.0, hxx = 0.0, hxy = 0.0, hxz = 0.0, hyy = 0.0, hyz = 0.0, hzz = 0.0;
            const std::uint32_t end = ins.arg + ins.count;
            for (std::uint32_t i = ins.arg; i < end; ++i) {
                const double dx = q.x - b.x[i], dy = q.y - b.y[i], dz = q.z - b.z[i];
                const double t = std::max(1.0 - (dx * dx + dy * dy + dz * dz) * b.inv_r2[i], 0.0);
                const double wt = b.weight[i] * t;
                const double wt2 = wt * t;
                const double s = -6.0 * wt2 * b.inv_r2[i];
                v += wt2 * t;
                gx += s * dx;
                gy += s * dy;
                gz += s * dz;
                if constexpr (kHessian) {
                    const double c = 24.0 * wt * b.inv_r2[i] * b.inv_r2[i];
                    hd += s;
                    hxx += c * dx * dx;
                    hxy += c * dx * dy;
                    hxz += c * dx * dz;
                    hyy += c * dy * dy;
                    hyz += c * dy * dz;
                    hzz += c * dz * dz;
                }
            }
            if (contributions) {
                for (std::uint32_t i = ins.arg; i < end; ++i) {
                    const double dx = q.x - b.x[i], dy = q.y - b.y[i], dz = q.z - b.z[i];
                    const double t = 1.0 - (dx * dx + dy * dy + dz * dz) * b.inv_r2[i];
                    if (t > 0.0) contributions->push_back({b.primitive[i], b.weight[i] * t * t * t});
                }
            }
            const glm::dvec3 g(gx, gy, gz);
            if constexpr (kHessian) {
                const glm::dmat3 h(hd + hxx, hxy, hxz, hxy, hd + hyy, hyz, hxz, hyz, hd + hzz);
                hs[top] = ptop == 0 ? h : hessian_to_world(h, g, ps[ptop].jac, ss[ptop].q2, ss[ptop].curved);
            }
            vs[top++] = {v, ptop == 0 ? g : g * ps[ptop].jac, 0, ins.node};
            break;
        }
        case Opcode::point_union: {
            // The largest of a block of point primitives (the first of tied
            // ones), then its value, gradient and Hessian from its own
            // kernel, as its prim instruction gives them, pushed as its node's.
            const PointBlock& b = tape.points;
            const glm::dvec3 q = ps[ptop].q;
            const std::uint32_t end = ins.arg + ins.count;
            double largest = -std::numeric_limits<double>::infinity();
            std::uint32_t best = ins.arg;
            for (std::uint32_t i = ins.arg; i < end; ++i) {
                const double dx = q.x - b.x[i], dy = q.y - b.y[i], dz = q.z - b.z[i];
                const double d2 = dx * dx + dy * dy + dz * dz;
                const double t = 1.0 - d2 * b.inv_r2[i];
                const double vi = d2 >= b.r2[i] ? 0.0 : b.weight[i] * t * t * t;
                if (vi > largest) {
                    largest = vi;
                    best = i;
                }
                if (contributions && vi != 0.0) contributions->push_back({b.primitive[i], vi});
            }
            const detail::CompiledPrimitive& prim = prims[b.primitive[best]];
            glm::dvec3 g;
            double v;
            if constexpr (kHessian) {
                glm::dmat3 h;
                v = detail::primitive_value(prim, q, g, h);
                hs[top] = ptop == 0 || v == 0.0 ? h : hessian_to_world(h, g, ps[ptop].jac, ss[ptop].q2, ss[ptop].curved);
            } else {
                v = detail::primitive_value(prim, q, g);
            }
            vs[top++] = {v, ptop == 0 ? g : g * ps[ptop].jac, 0, b.node[best]};
            break;
        }
        case Opcode::blend: {
            const std::size_t base = top - ins.count;
            ValueEntry* a = vs + base;
            if (a[0].v == 0.0) a[0].part = 0;
            for (std::uint32_t i = 1; i < ins.count; ++i) {
                a[0].v += a[i].v;
                a[0].g += a[i].g;
                if (a[i].v != 0.0) a[0].part ^= a[i].part;
                if constexpr (kHessian) hs[base] += hs[base + i];
            }
            a[0].node = ins.node;
            top -= ins.count - 1;
            break;
        }
        case Opcode::union_:
        case Opcode::intersection: {
            // The selected operand's value, gradient and Hessian (the first
            // of tied ones: at a tie the field has a crease, no Hessian).
            const bool is_max = ins.op == Opcode::union_;
            const std::size_t base = top - ins.count;
            ValueEntry* a = vs + base;
            for (std::uint32_t i = 1; i < ins.count; ++i)
                if (is_max ? a[i].v > a[0].v : a[i].v < a[0].v) {
                    a[0] = a[i];
                    if constexpr (kHessian) hs[base] = hs[base + i];
                }
            if ((ins.flags & kHasInactive) && (is_max ? 0.0 > a[0].v : 0.0 < a[0].v)) {
                a[0] = {0.0, glm::dvec3(0.0), 0, 0};
                if constexpr (kHessian) hs[base] = glm::dmat3(0.0);
            }
            // Where every operand is 0 (none reaches the point) the choice
            // would depend on which ones the tape kept: none is made.
            a[0].part = a[0].v == 0.0 ? 0 : a[0].part ^ choice(a[0].node);
            a[0].node = ins.node;
            top -= ins.count - 1;
            break;
        }
        case Opcode::difference: {
            // min(f0, 2·iso − f1, 2·iso − f2, ...) (SPEC §2.2, seed erratum of eq 2.7)
            const std::size_t base = top - ins.count;
            ValueEntry* a = vs + base;
            ValueEntry best{0.0, glm::dvec3(0.0), 0, 0};
            [[maybe_unused]] glm::dmat3 best_h(0.0);
            std::uint32_t first = 0;
            if (!(ins.flags & kBaseInactive)) {
                if constexpr (kHessian) best_h = hs[base];
                best = a[first++];
            }
            // A subtrahend of value 0 selected is the same as an omitted one:
            // both give the part where no subtrahend reaches.
            bool absent = false;
            for (std::uint32_t i = first; i < ins.count; ++i) {
                const double v = two_iso - a[i].v;
                if (v < best.v) {
                    best = {v, -a[i].g, a[i].part, a[i].node};
                    absent = a[i].v == 0.0;
                    if constexpr (kHessian) best_h = -hs[base + i];
                }
            }
            if ((ins.flags & kHasInactive) && two_iso < best.v) {
                best = {two_iso, glm::dvec3(0.0), 0, 0};
                absent = true;
                if constexpr (kHessian) best_h = glm::dmat3(0.0);
            }
            best.part = absent ? kSubtrahendsAbsent ^ choice(ins.node)
                               : best.v == 0.0 ? 0 : best.part ^ choice(best.node);
            best.node = ins.node;
            if (ins.count == 0) {
                if constexpr (kHessian) hs[top] = best_h;
                vs[top++] = best;
            } else {
                a[0] = best;
                if constexpr (kHessian) hs[base] = best_h;
                top -= ins.count - 1;
            }
            break;
        }
        case Opcode::ricci: {
            // F = (Σ f_i^n)^(1/n) over the positive f_i, ∇F = Σ (f_i/F)^(n−1) ∇f_i;
            // computed as m (Σ (f_i/m)^n)^(1/n) with m = max f_i, so that large
            // exponents neither overflow nor underflow (F tends to the max).
            // H_F = Σ (f_i/F)^(n−1) H_i + (n−1)/F (Σ (f_i/F)^(n−2) ∇f_i ∇f_iᵀ − ∇F ∇Fᵀ).
            const double n = field_.ricci_exponents()[ins.arg];
            const std::size_t base = top - ins.count;
            ValueEntry* a = vs + base;
            double m = 0.0;
            for (std::uint32_t i = 0; i < ins.count; ++i) m = std::max(m, a[i].v);
            if (m > 0.0) {
                double sum = 0.0;
                for (std::uint32_t i = 0; i < ins.count; ++i)
                    if (a[i].v > 0.0) sum += std::pow(a[i].v / m, n);
                const double f = m * std::pow(sum, 1.0 / n);
                glm::dvec3 g(0.0);
                std::uint64_t part = 0;
                for (std::uint32_t i = 0; i < ins.count; ++i)
                    if (a[i].v > 0.0) {
                        g += std::pow(a[i].v / f, n - 1.0) * a[i].g;
                        part ^= a[i].part;
                    }
                if constexpr (kHessian) {
                    glm::dmat3 h(0.0), outer(0.0);
                    for (std::uint32_t i = 0; i < ins.count; ++i) {
                        if (!(a[i].v > 0.0)) continue;
                        const double x = a[i].v / f;
                        h += std::pow(x, n - 1.0) * hs[base + i];
                        // x^(n−2) ∇f_i ∇f_iᵀ as y yᵀ: for n < 2 and a tiny
                        // operand, x^(n−2) alone may overflow where y does not.
                        const glm::dvec3 y = std::pow(x, 0.5 * (n - 2.0)) * a[i].g;
                        outer += glm::outerProduct(y, y);
                    }
                    // (n − 1) last: for a huge exponent (a union) (n − 1)/F
                    // alone overflows, and times a bracket that is exactly 0
                    // (one operand) gave NaN.
                    hs[base] = h + (n - 1.0) * ((outer - glm::outerProduct(g, g)) / f);
                }
                a[0] = {f, g, part, ins.node};
            } else {
                a[0] = {0.0, glm::dvec3(0.0), 0, ins.node};
                if constexpr (kHessian) hs[base] = glm::dmat3(0.0);
            }
            top -= ins.count - 1;
            break;
        }
        case Opcode::warp_push: {
            glm::dvec3 q;
            glm::dmat3 j;
            if constexpr (kHessian) {
                // Second derivatives of the composed inverse map q(p) = W⁻¹(q_parent(p)):
                // ∂²q_i/∂p² = J_pᵀ (∂²q_i/∂q_p²) J_p + Σ_k ∂q_i/∂q_p,k · ∂²q_p,k/∂p².
                glm::dmat3 local[3];
                const bool curved = detail::inverse_warp(warps[ins.arg], ps[ptop].q, q, j, local);
                const PointSecond& up = ss[ptop];
                PointSecond& down = ss[ptop + 1];
                down.curved = curved || up.curved;
                if (down.curved) {
                    const glm::dmat3& jp = ps[ptop].jac;
                    const glm::dmat3 jpt = glm::transpose(jp);
                    for (int i = 0; i < 3; ++i) {
                        down.q2[i] = curved ? jpt * local[i] * jp : glm::dmat3(0.0);
                        if (up.curved) down.q2[i] += j[0][i] * up.q2[0] + j[1][i] * up.q2[1] + j[2][i] * up.q2[2];
                    }
                }
            } else {
                detail::inverse_warp(warps[ins.arg], ps[ptop].q, q, j);
            }
            ps[ptop + 1].q = q;
            ps[ptop + 1].jac = j * ps[ptop].jac;  // ∂q/∂p = ∂q/∂q_parent · ∂q_parent/∂p
            ++ptop;
            break;
        }
        case Opcode::warp_pop:
            --ptop;
            break;
        }
    }
    assert(top == 1 && ptop == 0);
    if constexpr (kHessian) *hessian = 0.5 * (hs[0] + glm::transpose(hs[0]));
    return {vs[0].v, vs[0].g, vs[0].part};
}

template Sample Evaluator::walk<false>(const Tape&, const glm::dvec3&, std::vector<Contribution>*, glm::dmat3*);
template Sample Evaluator::walk<true>(const Tape&, const glm::dvec3&, std::vector<Contribution>*, glm::dmat3*);

Region Evaluator::make_region(const Box& box) {
    Region r;
    r.box = box;
    field_.primitives_overlapping(box, r.primitives);
    std::sort(r.primitives.begin(), r.primitives.end());
    r.tape = field_.prune(r.primitives, prune_scratch_);
    return r;
}

const Tape& Evaluator::tape_for(const glm::dvec3& p) {
    switch (restriction_) {
    case Restriction::full:
        return field_.tape();
    case Restriction::point_query:
        break;
    case Restriction::region: {
        const Box& s = field_.support();
        if (!s.contains(p)) return empty_tape_;  // every primitive is 0 here
        const double inv = 1.0 / field_.region_size();
        const glm::dvec3 c = glm::floor((p - s.lo) * inv);
        const auto i = static_cast<std::int64_t>(c.x), j = static_cast<std::int64_t>(c.y),
                   k = static_cast<std::int64_t>(c.z);
        if (i >= kCellLimit || j >= kCellLimit || k >= kCellLimit) break;  // beyond the key: query instead
        const std::uint64_t key = (static_cast<std::uint64_t>(i) << 42) | (static_cast<std::uint64_t>(j) << 21) |
                                  static_cast<std::uint64_t>(k);
        if (key == last_key_) return last_region_->tape;
        auto it = cache_.find(key);
        if (it == cache_.end()) {
            if (cache_.size() >= kMaxCachedRegions) {
                cache_.clear();
                own_regions_.clear();
            }
            const glm::dvec3 lo = s.lo + c * field_.region_size();
            auto build = [&] {
                ++regions_built_;
                return make_region(Box{lo, lo + field_.region_size()});
            };
            const Region* region = field_.regions().get(key, build);
            if (!region) region = own_regions_.emplace_back(std::make_unique<Region>(build())).get();
            it = cache_.emplace(key, region).first;
        }
        last_key_ = key;
        last_region_ = it->second;
        return last_region_->tape;
    }
    }
    candidates_.clear();
    field_.primitives_containing(p, candidates_);
    std::sort(candidates_.begin(), candidates_.end());
    query_tape_ = field_.prune(candidates_, prune_scratch_);
    return query_tape_;
}

void Evaluator::evaluate(std::span<const glm::dvec3> points, std::span<Sample> out) {
    assert(out.size() >= points.size());
    for (std::size_t i = 0; i < points.size(); ++i) out[i] = run(tape_for(points[i]), points[i], nullptr);
    count(points.size());
}

void Evaluator::values(std::span<const glm::dvec3> points, std::span<double> out) {
    assert(out.size() >= points.size());
    for (std::size_t i = 0; i < points.size(); ++i) out[i] = run(tape_for(points[i]), points[i], nullptr).value;
    count(points.size());
}

void Evaluator::evaluate(const Region& region, std::span<const glm::dvec3> points, std::span<Sample> out) {
    assert(out.size() >= points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        assert(region.box.contains(points[i]));
        out[i] = run(region.tape, points[i], nullptr);
    }
    count(points.size());
}

Sample Evaluator::sample(const glm::dvec3& p) {
    Sample s;
    evaluate(std::span(&p, 1), std::span(&s, 1));
    return s;
}

Curvature curvature_from(double value, const glm::dvec3& gradient, const glm::dmat3& hessian) {
    Curvature c;
    c.value = value;
    c.gradient = gradient;
    c.hessian = hessian;
    const double gl = glm::length(gradient);
    if (!(gl > 1e-12)) return c;
    const glm::dvec3 n = gradient / gl;
    // Tangent basis of the level set.
    glm::dvec3 t1, t2;
    perpendicular_basis(n, t1, t2);
    // Shape operator in (t1, t2); with the outward normal −∇f/|∇f| the
    // curvatures are the negated eigenvalues of tᵀ H t / |∇f|.
    const double a = -glm::dot(t1, hessian * t1) / gl;
    const double b = -glm::dot(t1, hessian * t2) / gl;
    const double d = -glm::dot(t2, hessian * t2) / gl;
    const double m = 0.5 * (a + d);
    const double r = std::sqrt(0.25 * (a - d) * (a - d) + b * b);
    c.k1 = m + r;
    c.k2 = m - r;
    c.mean = m;
    c.gaussian = a * d - b * b;
    glm::dvec2 v1;
    if (std::abs(b) > 1e-14 * (std::abs(a) + std::abs(d) + 1e-300)) {
        v1 = std::abs(c.k1 - a) > std::abs(c.k1 - d) ? glm::dvec2(b, c.k1 - a) : glm::dvec2(c.k1 - d, b);
        v1 = glm::normalize(v1);
    } else {
        v1 = a >= d ? glm::dvec2(1, 0) : glm::dvec2(0, 1);
    }
    c.dir1 = glm::normalize(v1.x * t1 + v1.y * t2);
    c.dir2 = glm::normalize(glm::cross(n, c.dir1));
    c.valid = true;
    return c;
}

Curvature Evaluator::curvature(const glm::dvec3& p) {
    Curvature c;
    curvatures(std::span(&p, 1), std::span(&c, 1));
    return c;
}

Curvature Evaluator::curvature(const glm::dvec3& p, const Sample& /*at_p*/) { return curvature(p); }

Sample Evaluator::sample(const glm::dvec3& p, glm::dmat3& hessian) {
    const Sample s = walk<true>(tape_for(p), p, nullptr, &hessian);
    count(1);
    return s;
}

void Evaluator::curvatures(std::span<const glm::dvec3> points, std::span<Curvature> out) {
    assert(out.size() >= points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        glm::dmat3 h;
        const Sample s = walk<true>(tape_for(points[i]), points[i], nullptr, &h);
        out[i] = curvature_from(s.value, s.gradient, h);
    }
    count(points.size());
}

Curvature Evaluator::curvature_numerical(const glm::dvec3& p) { return curvature_numerical(p, sample(p)); }

Curvature Evaluator::curvature_numerical(const glm::dvec3& p, const Sample& s0) {
    const double h = field_.hessian_step();
    glm::dvec3 pts[6];
    for (int j = 0; j < 3; ++j) {
        pts[2 * j] = p;
        pts[2 * j][j] += h;
        pts[2 * j + 1] = p;
        pts[2 * j + 1][j] -= h;
    }
    Sample g[6];
    evaluate(pts, g);
    glm::dmat3 hessian;
    for (int j = 0; j < 3; ++j) hessian[j] = (g[2 * j].gradient - g[2 * j + 1].gradient) / (2.0 * h);
    return curvature_from(s0.value, s0.gradient, 0.5 * (hessian + glm::transpose(hessian)));
}

std::vector<Contribution> Evaluator::contributions(const glm::dvec3& p) {
    std::vector<Contribution> out;
    run(tape_for(p), p, &out);
    count(1);
    std::sort(out.begin(), out.end(), [](const Contribution& x, const Contribution& y) { return x.primitive < y.primitive; });
    return out;
}

Attribute Evaluator::attribute(const glm::dvec3& p) {
    Attribute a;
    double total = 0.0, best = 0.0;
    for (const Contribution& c : contributions(p)) {
        total += std::abs(c.value);
        if (std::abs(c.value) > best) {
            best = std::abs(c.value);
            a.primitive = c.primitive;
        }
    }
    if (a.primitive >= 0) {
        a.label = field_.primitive_label(static_cast<std::uint32_t>(a.primitive));
        a.ratio = best / total;
    }
    return a;
}

}  // namespace smarticles::field
