#include "engine/visibility.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <utility>

namespace smarticles::engine {

namespace {
/// How far ahead of a sample its slope bound looks, in steps.
constexpr double kSkipWindow = 16.0;
}  // namespace

Visibility::Visibility(const field::Field& field, const field::Camera& camera, double step,
                       const field::TriangleBvh* occluders)
    : field_(field), camera_(camera), step_(step), offset_(1e-3 * step), occluders_(occluders) {}

bool Visibility::visible(field::Evaluator& ev, const glm::dvec3& p) const {
    const glm::dvec3 to_eye = camera_.orthographic ? -camera_.view_vector(p) : camera_.eye - p;
    const glm::dvec3 d = glm::normalize(to_eye);
    // The ray leaves the support box at t_exit: no surface beyond it.
    const field::Box& box = field_.support();
    double t_exit = camera_.orthographic ? 1e300 : glm::length(to_eye);
    for (int a = 0; a < 3; ++a) {
        if (d[a] > 0.0) t_exit = std::min(t_exit, (box.hi[a] - p[a]) / d[a]);
        else if (d[a] < 0.0) t_exit = std::min(t_exit, (box.lo[a] - p[a]) / d[a]);
    }
    const double iso = field_.iso();
    // Where the rough mesh has the ray pass inside it (from a hit entering
    // it to the next hit, or a step beyond the entry when none follows),
    // one sample between: the field above iso there hides the point. Most
    // hidden points of a model are hidden so, for one evaluation instead of
    // a march; elsewhere the march decides as before.
    if (occluders_) {
        field::TriangleBvh::Hit hits[5];
        const std::size_t n = occluders_->hits(p, d, offset_, t_exit, hits);
        int probes = 0;
        for (std::size_t k = 0; k < n && probes < 2; ++k) {
            if (!hits[k].entering) continue;
            const double t = k + 1 < n ? 0.5 * (hits[k].t + hits[k + 1].t) : std::min(hits[k].t + step_, t_exit);
            if (ev.value(p + t * d) > iso) return false;
            ++probes;
        }
    }
    // Only where the ray is inside some primitive's support can it meet the
    // surface: elsewhere the field is zero. The stretches come from one
    // Embree query; merged, samples outside them are not taken.
    std::vector<field::RaySpan> met;
    field_.ray_supports(p, d, t_exit, met);
    std::sort(met.begin(), met.end(), [](const field::RaySpan& x, const field::RaySpan& y) { return x.t0 < y.t0; });
    std::vector<std::pair<double, double>> spans;
    for (const field::RaySpan& s : met) {
        if (!spans.empty() && s.t0 <= spans.back().second) spans.back().second = std::max(spans.back().second, s.t1);
        else spans.push_back({s.t0, s.t1});
    }
    // Samples at t = offset + i·step; fine samples at offset + j·step/8.
    constexpr int kFine = 8;
    auto at = [&](std::int64_t j) { return offset_ + step_ * (static_cast<double>(j) / kFine); };
    // Whether t is in a support, for increasing t: `span` only moves on.
    std::size_t span = 0;
    auto in_support = [&](double t) {
        while (span < spans.size() && spans[span].second < t) ++span;
        return span < spans.size() && spans[span].first <= t;
    };
    // The same for any t (the fine samples go back a step).
    auto any_support = [&](double t) {
        const auto it = std::upper_bound(spans.begin(), spans.end(), t,
                                         [](double v, const std::pair<double, double>& s) { return v < s.first; });
        return it != spans.begin() && std::prev(it)->second >= t;
    };
    // The field's slope along the ray on [a, b] is at most the tree's bound
    // over the primitives whose supports the ray is in there (the steepest
    // of a union's, the sum of a blend's); from a sample of value v it
    // cannot reach iso within (iso − v)/slope.
    std::vector<std::uint32_t> active;
    std::vector<std::pair<std::uint32_t, double>> scratch;
    auto slope_over = [&](double a, double b) {
        active.clear();
        for (const field::RaySpan& s : met) {
            if (s.t0 > b) break;  // sorted by t0
            if (s.t1 >= a) active.push_back(s.primitive);
        }
        return field_.slope_bound(active, scratch);
    };
    auto reach = [&](double value, double slope) {
        return slope > 0.0 ? (iso - value) / slope : std::numeric_limits<double>::infinity();
    };
    const double window = kSkipWindow * step_;
    // Every fine sample up to here is taken, or the field is below iso
    // there for sure (the samples go forward but for the step before a
    // coarse sample, which starts past it): none is taken twice.
    double clear_to = -std::numeric_limits<double>::infinity();
    for (std::int64_t i = 0;; ++i) {
        double t = at(kFine * i);
        if (!(t < t_exit)) break;
        if (!in_support(t)) {
            if (span == spans.size()) break;  // past the last support
            // On to the first sample in the next support.
            i = std::max(i, static_cast<std::int64_t>(std::ceil((spans[span].first - offset_) / step_)));
            t = at(kFine * i);
            if (!(t < t_exit)) break;
            if (!in_support(t)) continue;
        }
        const field::Sample s = ev.sample(p + t * d);
        if (s.value > iso) return false;
        // Within a step of the surface (a grazing ray, near an occluding
        // contour) an occluder thinner than the step could fall between two
        // samples: the step either side of this sample is marched an eighth
        // as long, but for the fine samples taken already (by the last
        // sample's fine march) and those where the slope bound, from this
        // sample or the last one before them, shows the field below iso.
        if (iso - s.value < glm::length(s.gradient) * step_) {
            const double slope = slope_over(t - step_, t + step_);
            const double here = reach(s.value, slope);
            for (std::int64_t j = kFine * i - (kFine - 1); j < kFine * (i + 1); ++j) {
                const double u = at(j);
                if (j % kFine == 0 || j <= 0 || !(u < t_exit) || !any_support(u)) continue;
                if (u <= clear_to || std::abs(u - t) <= here) continue;
                const double v = ev.value(p + u * d);
                if (v > iso) return false;
                clear_to = std::min(u + reach(v, slope), t + step_);
            }
            clear_to = std::max(clear_to, std::min(t + here, t + step_));
        } else {
            // Far below iso: the samples whose whole fine stretch (a step
            // either side) lies where the field cannot reach iso are
            // skipped; they could not have hidden the point. (The bound
            // gives up once it allows less than two steps.)
            const double most = (iso - s.value) / (2.0 * step_);
            const double slope = slope_over(t, t + window);
            const double safe = slope > most ? 0.0 : std::min(window, reach(s.value, slope));
            clear_to = t + safe;
            const auto last = static_cast<std::int64_t>(std::floor((t + safe - step_ - offset_) / step_));
            if (last > i) i = last;
        }
    }
    return true;
}

std::unique_ptr<field::TriangleBvh> mesh_occluders(const blackboard::Blackboard& board,
                                                   const std::string& embree_config) {
    std::vector<glm::dvec3> vertices;
    std::vector<std::array<std::uint32_t, 3>> triangles;
    for (const blackboard::VoxelKey& k : board.keys())
        board.read(k, [&](const blackboard::Voxel& v) {
            const auto base = static_cast<std::uint32_t>(vertices.size());
            for (const blackboard::SamplePoint& s : v.vertices) vertices.push_back(s.position);
            for (const blackboard::Triangle& t : v.triangles) triangles.push_back({base + t.v[0], base + t.v[1], base + t.v[2]});
        });
    return std::make_unique<field::TriangleBvh>(vertices, triangles, embree_config);
}

std::vector<std::vector<bool>> visible_points(const Visibility& visibility,
                                              std::span<const blackboard::FeatureLine* const> lines,
                                              const std::function<field::Evaluator&()>& evaluator,
                                              const std::function<bool()>& stop) {
    std::vector<std::pair<std::size_t, std::size_t>> refs;
    for (std::size_t i = 0; i < lines.size(); ++i)
        for (std::size_t j = 0; j < lines[i]->points.size(); ++j) refs.push_back({i, j});
    std::vector<char> vis(refs.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, refs.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
        if (stop && stop()) return;
        field::Evaluator& ev = evaluator();
        for (std::size_t k = r.begin(); k != r.end(); ++k)
            vis[k] = visibility.visible(ev, lines[refs[k].first]->points[refs[k].second]);
    });
    std::vector<std::vector<bool>> out(lines.size());
    for (std::size_t i = 0; i < lines.size(); ++i) out[i].assign(lines[i]->points.size(), false);
    for (std::size_t k = 0; k < refs.size(); ++k) out[refs[k].first][refs[k].second] = vis[k] != 0;
    return out;
}

}  // namespace smarticles::engine
