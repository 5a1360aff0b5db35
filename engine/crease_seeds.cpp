#include "engine/crease_seeds.hpp"

#include "engine/primitive_seeds.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>
#include <unordered_map>

namespace smarticles::engine {

namespace {

using field::FlatNode;
using field::NodeKind;

/// Two operands of one operator: where they tie is F = f_a − sign·f_b − offset = 0
/// (a union's or intersection's operands: f_a = f_b; a difference's base and
/// one subtrahend: f_a = 2·iso − f_b; two subtrahends: f_b = f_c).
struct OperandPair {
    std::uint32_t a, b;  // preorder indices
    double sign, offset;
    field::Box overlap;
};

std::vector<std::uint32_t> children_of(const std::vector<FlatNode>& flat, std::uint32_t n) {
    std::vector<std::uint32_t> out;
    for (std::uint32_t c = n + 1; c < flat[n].end; c = flat[c].end) out.push_back(c);
    return out;
}

double min_extent(const field::Box& b) {
    const glm::dvec3 e = b.extent();
    return std::min({e.x, e.y, e.z});
}

std::vector<OperandPair> operand_pairs(const field::Field& field, const CreaseSeedRules& rules) {
    const std::vector<FlatNode>& flat = field.flat();
    const std::vector<field::Box>& bounds = field.node_bounds();
    const std::vector<field::Box>& surface = field.node_surface_bounds();
    const double iso = field.iso();
    // Under unions, intersections, differences and warps only, an
    // operator's crease on the model's surface is where its own field is
    // iso, so on both operands' surfaces; under a blend it is wherever the
    // blend's other operands make up the rest.
    std::vector<std::uint8_t> blended(flat.size(), 0);
    for (std::uint32_t n = 1; n < flat.size(); ++n) {
        const FlatNode& up = flat[flat[n].parent];
        blended[n] = blended[flat[n].parent] || up.kind == NodeKind::blend || up.kind == NodeKind::ricci;
    }
    std::vector<OperandPair> out;
    for (std::uint32_t n = 0; n < flat.size() && out.size() < rules.max_pairs; ++n) {
        const NodeKind k = flat[n].kind;
        if (k != NodeKind::union_ && k != NodeKind::intersection && k != NodeKind::difference) continue;
        const std::vector<std::uint32_t> kids = children_of(flat, n);
        std::vector<field::Box> boxes;
        for (const std::uint32_t c : kids) boxes.push_back(bounds[flat[c].tree_node]);
        for (const auto& [i, j] : overlapping_pairs(boxes)) {
            if (out.size() >= rules.max_pairs) break;
            const field::Box& p = boxes[i];
            const field::Box& q = boxes[j];
            const field::Box o{glm::max(p.lo, q.lo), glm::min(p.hi, q.hi)};  // not empty
            // Where both operands are wide, the crease is as wide as the
            // voxels resolve (two balls of a union): the rough lines have it.
            if (std::min(min_extent(p), min_extent(q)) >= rules.small * rules.voxel) continue;
            // Operands whose surfaces are apart (their supports overlap,
            // the regions where they reach iso do not) meet in no crease:
            // of 300 balls' union, 779 pairs of 5 759 are left.
            if (rules.skip_apart && !blended[n] &&
                !surface[flat[kids[i]].tree_node].overlaps(surface[flat[kids[j]].tree_node]))
                continue;
            const bool base_and_cut = k == NodeKind::difference && i == 0;
            out.push_back({kids[i], kids[j], base_and_cut ? -1.0 : 1.0, base_and_cut ? 2.0 * iso : 0.0, o});
        }
    }
    return out;
}

// Least-norm Newton step for two equations F1 = F2 = 0 with gradients g1,
// g2: dx = −Jᵀ (J Jᵀ)⁻¹ F. False where the gradients are (nearly) parallel.
bool newton_step(double f1, const glm::dvec3& g1, double f2, const glm::dvec3& g2, glm::dvec3& dx) {
    const double a = glm::dot(g1, g1), b = glm::dot(g1, g2), c = glm::dot(g2, g2);
    const double det = a * c - b * b;
    if (!(det > 1e-12 * a * c) || !(a > 0.0) || !(c > 0.0)) return false;
    const double l1 = (c * f1 - b * f2) / det, l2 = (a * f2 - b * f1) / det;
    dx = -(l1 * g1 + l2 * g2);
    return true;
}

glm::dvec3 clamp_length(const glm::dvec3& v, double max_len) {
    const double l = glm::length(v);
    return l > max_len ? v * (max_len / l) : v;
}

/// Pulls x onto the root's surface where two operands tie (F = 0 and
/// f_root = iso); nullopt when it does not settle.
std::optional<glm::dvec3> pull_onto_tie(field::Evaluator& ev, const field::Tape& a, const field::Tape& b,
                                        const OperandPair& pair, glm::dvec3 x, double max_step, double tolerance,
                                        int steps, const field::Box& keep) {
    const double iso = ev.field().iso();
    for (int k = 0; k < steps; ++k) {
        const field::Sample sb = ev.sample(b, x);
        // The other operand is zero here, value and gradient (outside its
        // support): Newton would walk by the first operand's field alone.
        if (k == 0 && sb.value == 0.0 && sb.gradient == glm::dvec3(0.0)) return std::nullopt;
        const field::Sample sa = ev.sample(a, x), sr = ev.sample(x);
        const double f1 = sa.value - pair.sign * sb.value - pair.offset;
        const glm::dvec3 g1 = sa.gradient - pair.sign * sb.gradient;
        glm::dvec3 dx;
        if (!newton_step(f1, g1, sr.value - iso, sr.gradient, dx)) return std::nullopt;
        x += clamp_length(dx, max_step);
        if (glm::length(dx) <= tolerance) return x;
        // Out of the box where its point would be kept: given up.
        if (!keep.contains(x)) return std::nullopt;
    }
    return std::nullopt;
}

double angle_between(const glm::dvec3& u, const glm::dvec3& v) {
    const double lu = glm::length(u), lv = glm::length(v);
    if (!(lu > 0.0) || !(lv > 0.0)) return 0.0;
    return std::acos(std::clamp(glm::dot(u, v) / (lu * lv), -1.0, 1.0));
}

/// Whether the root's surface bends by at least `angle` across the tie at x:
/// its gradient a little to either side, across the tie within the surface.
bool is_crease(field::Evaluator& ev, const field::Tape& a, const field::Tape& b, const OperandPair& pair,
               const glm::dvec3& x, double delta, double angle) {
    const field::Sample sa = ev.sample(a, x), sb = ev.sample(b, x), sr = ev.sample(x);
    const double lr = glm::length(sr.gradient);
    if (!(lr > 0.0)) return false;
    const glm::dvec3 n = sr.gradient / lr;
    glm::dvec3 d = sa.gradient - pair.sign * sb.gradient;
    d -= glm::dot(d, n) * n;
    const double ld = glm::length(d);
    if (!(ld > 0.0)) return false;
    d /= ld;
    return angle_between(ev.sample(x + delta * d).gradient, ev.sample(x - delta * d).gradient) >= angle;
}

struct Found {
    std::vector<glm::dvec3> points;
    std::vector<double> scales;
};

Found search_pair(const field::Field& field, field::Evaluator& ev, const OperandPair& pair,
                  std::vector<std::uint32_t>& scratch, const CreaseSeedRules& rules) {
    Found out;
    const std::vector<FlatNode>& flat = field.flat();
    std::vector<std::uint32_t> prims;
    field.primitives_overlapping(pair.overlap, prims);
    std::sort(prims.begin(), prims.end());
    prims.erase(std::unique(prims.begin(), prims.end()), prims.end());
    const field::Tape ta = field.prune_subtree(pair.a, prims, scratch);
    const field::Tape tb = field.prune_subtree(pair.b, prims, scratch);
    if (ta.empty() || tb.empty()) return out;
    // Probe from both operands' primitives here (the band, the window, the
    // pin; and what they stand on), along their skeletons to their surfaces.
    auto operand_of = [&](std::uint32_t p) -> const field::Tape* {
        const std::uint32_t i = field.primitive_preorder(p);
        if (i >= pair.a && i < flat[pair.a].end) return &ta;
        if (i >= pair.b && i < flat[pair.b].end) return &tb;
        return nullptr;
    };
    const double tolerance = 1e-9 * field.bounds().diagonal();
    static const glm::dvec3 kDirs[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (const std::uint32_t p : prims) {
        const field::Tape* operand = operand_of(p);
        if (!operand) continue;
        const field::Box& support = field.primitive_support(p);
        const double width = min_extent(support);
        if (!(width > 0.0)) continue;
        // A quarter of the surface radius of a lone primitive of this width
        // (0.23 × width): its tracer steps half that radius along the crease.
        const double scale = std::max(0.05 * width, rules.min_scale);
        const field::Box near = pair.overlap.inflated(0.5 * width);
        for (const field::Field::SkeletonSample& s :
             field.skeleton_samples(p, std::min(rules.spacing * rules.voxel, width), rules.per_primitive)) {
            if (!near.contains(s.position)) continue;
            const bool inside = ev.sample(*operand, s.position).value >= ev.field().iso();
            for (const glm::dvec3& u : kDirs) {
                const auto q = first_crossing(ev, operand, s.position, u, width, inside, rules.bisection_steps);
                if (!q) continue;
                const auto x = pull_onto_tie(ev, ta, tb, pair, *q, 0.25 * width, tolerance, rules.newton_steps, near);
                if (!x || !near.contains(*x)) continue;
                bool seen = false;
                for (const glm::dvec3& y : out.points) seen = seen || glm::length(y - *x) < 2.0 * scale;
                if (seen || !is_crease(ev, ta, tb, pair, *x, 1e-4 * width, rules.crease_angle)) continue;
                out.points.push_back(*x);
                out.scales.push_back(scale);
                if (out.points.size() >= rules.per_pair) return out;
            }
        }
    }
    return out;
}

}  // namespace

std::vector<std::pair<std::uint32_t, std::uint32_t>> overlapping_pairs(std::span<const field::Box> boxes) {
    // A sweep along x over the boxes sorted by their low x: a pair whose
    // common box is not empty overlaps in x, so the second's low x is
    // within the first's extent.
    std::vector<std::uint32_t> by_x(boxes.size());
    for (std::uint32_t i = 0; i < by_x.size(); ++i) by_x[i] = i;
    std::sort(by_x.begin(), by_x.end(), [&](std::uint32_t a, std::uint32_t b) {
        return std::tie(boxes[a].lo.x, a) < std::tie(boxes[b].lo.x, b);
    });
    std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
    for (std::size_t s = 0; s < by_x.size(); ++s) {
        const field::Box& p = boxes[by_x[s]];
        if (p.empty()) continue;  // meets nothing
        for (std::size_t t = s + 1; t < by_x.size() && boxes[by_x[t]].lo.x <= p.hi.x; ++t) {
            const field::Box& q = boxes[by_x[t]];
            if (field::Box{glm::max(p.lo, q.lo), glm::min(p.hi, q.hi)}.empty()) continue;
            out.push_back(std::minmax(by_x[s], by_x[t]));
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

CreaseSeeds crease_seeds(const field::Field& field, const std::function<field::Evaluator&()>& evaluator,
                         const CreaseSeedRules& rules) {
    const std::vector<OperandPair> pairs = operand_pairs(field, rules);
    std::vector<Found> found(pairs.size());
    tbb::enumerable_thread_specific<std::vector<std::uint32_t>> scratch;
    tbb::parallel_for(std::size_t{0}, pairs.size(), [&](std::size_t i) {
        found[i] = search_pair(field, evaluator(), pairs[i], scratch.local(), rules);
    });
    // Pairs that share a crease (a band on a boiler that is itself one of
    // several operands) find the same points: kept once.
    double cell = 0.0;
    for (const Found& f : found)
        for (const double s : f.scales) cell = std::max(cell, 2.0 * s);
    std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
    auto key = [&](const glm::dvec3& p, int di, int dj, int dk) {
        const glm::dvec3 c = glm::floor(p / cell);
        const auto h = [](double v, int d) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(v) + d) & 0x1fffffu; };
        return h(c.x, di) | (h(c.y, dj) << 21) | (h(c.z, dk) << 42);
    };
    CreaseSeeds out;
    out.pairs = pairs.size();
    for (const Found& f : found)
        for (std::size_t q = 0; q < f.points.size() && out.points.size() < rules.max_seeds; ++q) {
            const glm::dvec3& p = f.points[q];
            bool seen = false;
            for (int dk = -1; dk <= 1 && !seen; ++dk)
                for (int dj = -1; dj <= 1 && !seen; ++dj)
                    for (int di = -1; di <= 1 && !seen; ++di)
                        if (auto it = grid.find(key(p, di, dj, dk)); it != grid.end())
                            for (const std::size_t i : it->second)
                                seen = seen || glm::length(out.points[i] - p) < 2.0 * std::min(out.scales[i], f.scales[q]);
            if (seen) continue;
            grid[key(p, 0, 0, 0)].push_back(out.points.size());
            out.points.push_back(p);
            out.scales.push_back(f.scales[q]);
        }
    return out;
}

}  // namespace smarticles::engine
