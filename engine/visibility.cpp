#include "engine/visibility.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <optional>
#include <utility>

namespace smarticles::engine {

namespace {
/// How far ahead of a sample its slope bound looks, in steps.
constexpr double kSkipWindow = 16.0;
}  // namespace

Visibility::Visibility(const field::Field& field, const field::Camera& camera, double step,
                       const field::TriangleBvh* occluders)
    : field_(field), camera_(camera), step_(step), offset_(1e-3 * step), occluders_(occluders) {}

namespace {

/// A march's buffers: the supports the ray meets, merged, and the slope
/// bound's.
struct MarchScratch {
    std::vector<field::RaySpan> met;
    std::vector<std::pair<double, double>> spans;
    std::vector<std::uint32_t> active;
    std::vector<std::pair<std::uint32_t, double>> slopes;
};

}  // namespace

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
    // The buffers are the thread's own, kept from ray to ray: a march
    // allocates only as a ray outgrows the ones before it.
    thread_local MarchScratch buffers;
    std::vector<field::RaySpan>& met = buffers.met;
    met.clear();
    field_.ray_supports(p, d, t_exit, met);
    std::sort(met.begin(), met.end(), [](const field::RaySpan& x, const field::RaySpan& y) { return x.t0 < y.t0; });
    std::vector<std::pair<double, double>>& spans = buffers.spans;
    spans.clear();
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
    std::vector<std::uint32_t>& active = buffers.active;
    std::vector<std::pair<std::uint32_t, double>>& scratch = buffers.slopes;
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
                                              const std::function<bool()>& stop,
                                              const KnownVisibility& known) {
    std::vector<std::pair<std::size_t, std::size_t>> refs;
    for (std::size_t i = 0; i < lines.size(); ++i)
        for (std::size_t j = 0; j < lines[i]->points.size(); ++j) refs.push_back({i, j});
    std::vector<char> vis(refs.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, refs.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
        field::Evaluator* ev = stop && stop() ? nullptr : &evaluator();  // none: stopped, nothing marched
        for (std::size_t k = r.begin(); k != r.end(); ++k) {
            const glm::dvec3& p = lines[refs[k].first]->points[refs[k].second];
            const std::optional<bool> v = known ? known(p) : std::nullopt;
            vis[k] = v ? *v : ev && visibility.visible(*ev, p);
        }
    });
    std::vector<std::vector<bool>> out(lines.size());
    for (std::size_t i = 0; i < lines.size(); ++i) out[i].assign(lines[i]->points.size(), false);
    for (std::size_t k = 0; k < refs.size(); ++k) out[refs[k].first][refs[k].second] = vis[k] != 0;
    return out;
}

VisibilityAhead::VisibilityAhead(const Visibility& visibility, const field::Field& field, int threads,
                                 std::function<bool()> stop)
    : visibility_(visibility), field_(field), stop_(std::move(stop)), on_(threads >= 2) {}

VisibilityAhead::~VisibilityAhead() {
    paused_.store(true);
    tasks_.cancel();
    tasks_.wait();
}

std::uint64_t VisibilityAhead::hash(const glm::dvec3& p) {
    std::uint64_t h = std::bit_cast<std::uint64_t>(p.x) * 0x9e3779b97f4a7c15ull;
    h = (h ^ (h >> 29) ^ std::bit_cast<std::uint64_t>(p.y)) * 0xbf58476d1ce4e5b9ull;
    h = (h ^ (h >> 32) ^ std::bit_cast<std::uint64_t>(p.z)) * 0x94d049bb133111ebull;
    return h ^ (h >> 31);
}

void VisibilityAhead::march(Block& b) {
    if (stop_ && stop_()) return;
    std::unique_ptr<field::Evaluator>& ev = evaluators_.local();
    if (!ev) ev = std::make_unique<field::Evaluator>(field_);
    for (std::size_t k = 0; k < b.points.size(); ++k) {
        const std::uint64_t before = ev->evaluations();
        b.visible[k] = visibility_.visible(*ev, b.points[k]);
        b.evaluations[k] = static_cast<std::uint32_t>(ev->evaluations() - before);
    }
    marching_.fetch_add(b.points.size(), std::memory_order_relaxed);
}

void VisibilityAhead::add(std::span<const glm::dvec3> points) {
    if (!on_) return;
    constexpr std::size_t kBlock = 16;  // about 40 µs: a thread that takes one is soon free again
    for (std::size_t a = 0; a < points.size(); a += kBlock) {
        const std::size_t n = std::min(kBlock, points.size() - a);
        Block b;
        b.points.assign(points.begin() + static_cast<std::ptrdiff_t>(a), points.begin() + static_cast<std::ptrdiff_t>(a + n));
        b.visible.assign(n, 2);
        b.evaluations.assign(n, 0);
        const std::lock_guard hold(lock_);
        blocks_.push_back(std::move(b));
    }
}

VisibilityAhead::Block* VisibilityAhead::next() {
    const std::lock_guard hold(lock_);
    return next_ < blocks_.size() ? &blocks_[next_++] : nullptr;
}

void VisibilityAhead::drain() {
    for (;;) {
        while (!paused_.load(std::memory_order_relaxed))
            if (Block* b = next()) march(*b);
            else break;
        draining_.store(false);
        // Blocks queued, or a resume, after the loop looked: go on if no
        // other task has begun.
        bool more = false;
        {
            const std::lock_guard hold(lock_);
            more = next_ < blocks_.size();
        }
        if (!more || paused_.load() || draining_.exchange(true)) return;
    }
}

void VisibilityAhead::resume() {
    if (!on_) return;
    paused_.store(false);
    if (!draining_.exchange(true)) tasks_.run([this] { drain(); });
}

void VisibilityAhead::pause() { paused_.store(true); }

void VisibilityAhead::finish() {
    before_finish_ = marching_.load(std::memory_order_relaxed);
    // What is left, on this thread and on any other the run has idle.
    resume();
    drain();
    tasks_.wait();
    evaluators_.clear();
    marched_ = marching_.load(std::memory_order_relaxed);
    if (blocks_.empty()) return;
    std::size_t capacity = 1;
    while (capacity < 2 * 16 * blocks_.size()) capacity *= 2;
    slots_ = std::vector<std::atomic<std::uint64_t>>(capacity);
    const std::uint64_t mask = capacity - 1;
    // Filed in parallel: a slot is claimed by compare-and-swap; a point
    // filed twice (a line's repeated point) keeps either, which are alike.
    tbb::parallel_for(std::size_t{0}, blocks_.size(), [&](std::size_t i) {
        const Block& b = blocks_[i];
        for (std::size_t k = 0; k < b.points.size(); ++k) {
            if (b.visible[k] == 2) continue;
            const std::uint64_t entry = 1 + i * 16 + k;
            for (std::uint64_t h = hash(b.points[k]) & mask;; h = (h + 1) & mask) {
                std::uint64_t seen = 0;
                if (slots_[h].compare_exchange_strong(seen, entry, std::memory_order_relaxed)) break;
                const Block& o = blocks_[(seen - 1) / 16];
                if (std::memcmp(&o.points[(seen - 1) % 16], &b.points[k], sizeof(glm::dvec3)) == 0) break;
            }
        }
    });
}

std::optional<VisibilityAhead::Known> VisibilityAhead::known(const glm::dvec3& p) const {
    if (slots_.empty()) return std::nullopt;
    const std::uint64_t mask = slots_.size() - 1;
    for (std::uint64_t h = hash(p) & mask;; h = (h + 1) & mask) {
        const std::uint64_t e = slots_[h].load(std::memory_order_relaxed);
        if (e == 0) return std::nullopt;
        const Block& b = blocks_[(e - 1) / 16];
        const std::size_t k = (e - 1) % 16;
        if (std::memcmp(&b.points[k], &p, sizeof(glm::dvec3)) == 0) return Known{b.visible[k] == 1, b.evaluations[k]};
    }
}

namespace {

// The camera's pixels: (x, y) and the depth along the view.
class Projector {
public:
    explicit Projector(const field::Camera& c) : cam_(c) {
        forward_ = glm::normalize(c.target - c.eye);
        right_ = glm::normalize(glm::cross(forward_, c.up));
        up_ = glm::cross(right_, forward_);
        focal_ = c.orthographic ? c.height / c.ortho_height : 0.5 * c.height / std::tan(0.5 * glm::radians(c.fov_deg));
    }
    /// (x, y, depth); none behind the eye.
    [[nodiscard]] std::optional<glm::dvec3> operator()(const glm::dvec3& p) const {
        const glm::dvec3 d = p - cam_.eye;
        const double x = glm::dot(d, right_), y = glm::dot(d, up_), z = glm::dot(d, forward_);
        if (cam_.orthographic) return glm::dvec3(focal_ * x, -focal_ * y, z);
        if (z <= 1e-9) return std::nullopt;
        return glm::dvec3(focal_ * x / z, -focal_ * y / z, z);
    }
    /// The parameter along a 3D segment whose image is at `t` along the
    /// segment's image (1/depth is linear in the image).
    [[nodiscard]] double along(double t, double za, double zb) const {
        if (cam_.orthographic) return t;
        return t * za / ((1.0 - t) * zb + t * za);
    }
    [[nodiscard]] double depth(double t, double za, double zb) const {
        if (cam_.orthographic) return (1.0 - t) * za + t * zb;
        return 1.0 / ((1.0 - t) / za + t / zb);
    }

private:
    const field::Camera& cam_;
    glm::dvec3 forward_, right_, up_;
    double focal_ = 1.0;
};

// The images of the segments of the lines that may hide a line's stretch
// (silhouettes and creases: the outlines of the surface as the eye sees
// it), in a grid of the image's cells. Each line's segments are found in
// parallel; then, in a counting sort, every cell's segments lie side by side
// in the order of the lines and their segments, with no list per cell. The
// grid spans the image and half of it again on every side; a segment with a
// cell beyond (a point far off the image) is also listed apart, and a query
// there visits that list.
class ImageSegments {
public:
    struct Segment {
        glm::dvec3 a, b;  // (x, y, depth)
        std::uint32_t line, index;
    };
    ImageSegments(const Projector& project, const field::Camera& camera,
                  std::span<blackboard::FeatureLine* const> lines, double cell)
        : cell_(cell) {
        std::vector<std::vector<Segment>> of_line(lines.size());
        tbb::parallel_for(std::size_t{0}, lines.size(), [&](std::size_t i) {
            const blackboard::FeatureLine& l = *lines[i];
            if (l.kind != blackboard::FeatureKind::silhouette && l.kind != blackboard::FeatureKind::crease) return;
            const std::size_t n = l.points.size();
            const std::size_t segments = n < 2 ? 0 : l.closed ? n : n - 1;
            for (std::size_t s = 0; s < segments; ++s) {
                const auto pa = project(l.points[s]), pb = project(l.points[(s + 1) % n]);
                if (pa && pb) of_line[i].push_back({*pa, *pb, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(s)});
            }
        });
        std::size_t total = 0;
        for (const std::vector<Segment>& v : of_line) total += v.size();
        segments_.reserve(total);
        for (const std::vector<Segment>& v : of_line) segments_.insert(segments_.end(), v.begin(), v.end());
        // The image's pixels are centred on the view (x within ±width / 2);
        // the grid stops where the segments do, for an image much larger
        // than the model.
        const auto half_w = static_cast<std::int64_t>(std::ceil(camera.width / cell_)),
                   half_h = static_cast<std::int64_t>(std::ceil(camera.height / cell_));
        constexpr std::int64_t kMost = std::numeric_limits<std::int64_t>::max(), kLeast = std::numeric_limits<std::int64_t>::min();
        CellBox spanned{kMost, kLeast, kMost, kLeast};
        for (const Segment& g : segments_) {
            const CellBox box = cells_of(g.a, g.b);
            if (box.empty()) continue;
            spanned = {std::min(spanned.x0, box.x0), std::max(spanned.x1, box.x1), std::min(spanned.y0, box.y0),
                       std::max(spanned.y1, box.y1)};
        }
        grid_ = {std::max(-half_w, spanned.x0), std::min(half_w, spanned.x1), std::max(-half_h, spanned.y0),
                 std::min(half_h, spanned.y1)};
        if (grid_.empty()) grid_ = {};  // no cell: every segment beyond
        const std::int64_t w = grid_.x1 - grid_.x0 + 1;
        // Each cell's count, then where its segments end; placed from the
        // last segment back, each cell's come out in order.
        starts_.assign(static_cast<std::size_t>(w * (grid_.y1 - grid_.y0 + 1)) + 1, 0);
        for (std::uint32_t id = 0; id < segments_.size(); ++id) {
            const CellBox box = cells_of(segments_[id].a, segments_[id].b);
            bool beyond = false;
            box.each([&](std::int64_t x, std::int64_t y) {
                if (in_grid(x, y)) ++starts_[index(x, y) + 1];
                else beyond = true;
            });
            if (beyond) beyond_.push_back({id, box});
        }
        for (std::size_t c = 1; c < starts_.size(); ++c) starts_[c] += starts_[c - 1];
        ids_.resize(starts_.back());
        for (std::uint32_t id = static_cast<std::uint32_t>(segments_.size()); id-- > 0;)
            cells_of(segments_[id].a, segments_[id].b).each([&](std::int64_t x, std::int64_t y) {
                if (in_grid(x, y)) ids_[--starts_[index(x, y) + 1]] = id;
            });
        // starts_[c + 1] is now where cell c's segments begin: shift back.
        starts_.erase(starts_.begin());
        starts_.push_back(static_cast<std::uint32_t>(ids_.size()));
    }
    /// f(segment) for each segment whose cells the box of (a, b) meets, cell
    /// by cell, row by row (a segment may come more than once).
    template <class F>
    void near(const glm::dvec3& a, const glm::dvec3& b, F&& f) const {
        cells_of(a, b).each([&](std::int64_t x, std::int64_t y) {
            if (in_grid(x, y)) {
                const std::size_t c = index(x, y);
                for (std::uint32_t q = starts_[c]; q < starts_[c + 1]; ++q) f(segments_[ids_[q]]);
                return;
            }
            for (const auto& [id, box] : beyond_)
                if (box.contains(x, y)) f(segments_[id]);
        });
    }

private:
    /// Cells x0..x1 by y0..y1 (none where x0 > x1 or y0 > y1).
    struct CellBox {
        std::int64_t x0 = 1, x1 = 0, y0 = 1, y1 = 0;
        [[nodiscard]] bool empty() const { return x0 > x1 || y0 > y1; }
        [[nodiscard]] bool contains(std::int64_t x, std::int64_t y) const {
            return x >= x0 && x <= x1 && y >= y0 && y <= y1;
        }
        template <class F>
        void each(F&& f) const {  // row by row
            for (std::int64_t y = y0; y <= y1; ++y)
                for (std::int64_t x = x0; x <= x1; ++x) f(x, y);
        }
    };
    /// The cells of a segment's box; none for a segment across the whole
    /// image (not an outline's).
    [[nodiscard]] CellBox cells_of(const glm::dvec3& a, const glm::dvec3& b) const {
        constexpr double kLimit = 1 << 20;  // cells beyond are clamped: far off the image
        auto cell = [&](double v) { return static_cast<std::int64_t>(std::floor(std::clamp(v / cell_, -kLimit, kLimit))); };
        const CellBox box{cell(std::min(a.x, b.x)), cell(std::max(a.x, b.x)), cell(std::min(a.y, b.y)),
                          cell(std::max(a.y, b.y))};
        if ((box.x1 - box.x0 + 1) * (box.y1 - box.y0 + 1) > 4096) return {};
        return box;
    }
    [[nodiscard]] bool in_grid(std::int64_t x, std::int64_t y) const { return grid_.contains(x, y); }
    [[nodiscard]] std::size_t index(std::int64_t x, std::int64_t y) const {
        return static_cast<std::size_t>((y - grid_.y0) * (grid_.x1 - grid_.x0 + 1) + (x - grid_.x0));
    }
    double cell_;
    std::vector<Segment> segments_;
    CellBox grid_;                       ///< the cells of the grid
    std::vector<std::uint32_t> starts_;  ///< grid cell c's segments: ids_[starts_[c]] to ids_[starts_[c + 1]]
    std::vector<std::uint32_t> ids_;     ///< each grid cell's segments, in order
    std::vector<std::pair<std::uint32_t, CellBox>> beyond_;  ///< the segments with a cell beyond the grid, in order, and their cells
};

// Where the lines through two segments' images meet: (t along the first,
// u along the second), unbounded; none where they are parallel.
std::optional<glm::dvec2> crossing_lines(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
                                         const glm::dvec3& d) {
    const glm::dvec2 r(b.x - a.x, b.y - a.y), q(d.x - c.x, d.y - c.y), w(c.x - a.x, c.y - a.y);
    const double den = r.x * q.y - r.y * q.x;
    if (std::abs(den) < 1e-12 * (glm::dot(r, r) + glm::dot(q, q))) return std::nullopt;
    return glm::dvec2((w.x * q.y - w.y * q.x) / den, (w.x * r.y - w.y * r.x) / den);
}

// Where the images of two segments cross: (t along the first, u along the
// second), both in [0, 1].
std::optional<glm::dvec2> crossing(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d) {
    const auto tu = crossing_lines(a, b, c, d);
    if (!tu || tu->x < 0.0 || tu->x > 1.0 || tu->y < 0.0 || tu->y > 1.0) return std::nullopt;
    return tu;
}

}  // namespace

std::size_t refine_visibility_changes(const Visibility& visibility, const field::Camera& camera,
                                      std::span<blackboard::FeatureLine* const> lines,
                                      std::span<std::vector<bool>* const> visible,
                                      const std::function<field::Evaluator&()>& evaluator, const FeatureSnap& snap,
                                      int bisections, const std::function<bool()>& stop, RefineStats* stats) {
    const Projector project(camera);
    const ImageSegments outlines(project, camera, lines, 8.0);
    std::vector<std::vector<std::pair<std::size_t, glm::dvec3>>> found(lines.size());  // after point s, the change's point
    std::vector<std::array<std::size_t, 2>> how(lines.size(), {0, 0});                 // from outlines, by bisection
    tbb::parallel_for(std::size_t{0}, lines.size(), [&](std::size_t i) {
        if (stop && stop()) return;
        const blackboard::FeatureLine& l = *lines[i];
        const std::vector<bool>& vis = *visible[i];
        const std::size_t n = l.points.size();
        if (n < 2 || vis.size() != n) return;
        field::Evaluator& ev = evaluator();
        const std::size_t segments = l.closed ? n : n - 1;
        for (std::size_t s = 0; s < segments; ++s) {
            const std::size_t b = (s + 1) % n;
            if (vis[s] == vis[b]) continue;
            const glm::dvec3 &pa = l.points[s], &pb = l.points[b];
            const double length = glm::length(pb - pa);
            if (!(length > 0.0)) continue;
            const glm::dvec3 along = (pb - pa) / length;
            auto probe = [&](double t) { return snap(ev, l.kind, pa + t * (pb - pa), along, length); };
            // Where an outline in front crosses the segment's image, the
            // feature goes behind it (a T-junction): the crossing nearest
            // the visible end, checked by one march from its point.
            std::optional<glm::dvec3> shown;
            const auto ia = project(pa), ib = project(pb);
            if (ia && ib) {
                double best = vis[s] ? 2.0 : -1.0;
                const ImageSegments::Segment* by = nullptr;  // the outline crossing there
                double by_u = 0.0;
                outlines.near(*ia, *ib, [&](const ImageSegments::Segment& o) {
                    if (o.line == i) {  // not the line's own stretch
                        const std::size_t gap = o.index > s ? o.index - s : s - o.index;
                        if (std::min(gap, segments - gap) <= 1) return;
                    }
                    const auto tu = crossing(*ia, *ib, o.a, o.b);
                    if (!tu) return;
                    const double line_depth = project.depth(tu->x, ia->z, ib->z);
                    if (!(project.depth(tu->y, o.a.z, o.b.z) < line_depth * (1.0 - 1e-9))) return;  // behind it
                    if (vis[s] ? tu->x < best : tu->x > best) {
                        best = tu->x;
                        by = &o;
                        by_u = tu->y;
                    }
                });
                if (by) {
                    // u: the distance along the chord from the visible end.
                    const double h = std::ldexp(1.0, -bisections);
                    auto at = [&](double u) { return probe(vis[s] ? u : 1.0 - u); };
                    double t = project.along(best, ia->z, ib->z);
                    // Both chords lie off their curves (by their sagittas,
                    // up to a pixel where an outline bends): the two
                    // features' own points at the crossing, their images
                    // and the chords' directions through them, meet nearer
                    // the curves' crossing.
                    const blackboard::FeatureLine& ol = *lines[by->line];
                    const glm::dvec3 &oc = ol.points[by->index], &od = ol.points[(by->index + 1) % ol.points.size()];
                    const double ol_length = glm::length(od - oc);
                    const auto on_outline = ol_length > 0.0
                                                ? snap(ev, ol.kind, oc + project.along(by_u, by->a.z, by->b.z) * (od - oc),
                                                       (od - oc) / ol_length, ol_length)
                                                : std::nullopt;
                    const auto on_line = probe(t);
                    if (on_outline && on_line)
                        if (const auto io = project(*on_outline), il = project(*on_line); io && il) {
                            const glm::dvec3 o2 = *io + (by->b - by->a), l2 = *il + (*ib - *ia);
                            if (const auto tu = crossing_lines(*il, l2, *io, o2)) {
                                // The meeting point's parameter along the segment's
                                // image, less what the snap moved the line's point
                                // along it (a probe near there moves as much).
                                const glm::dvec2 ab(ib->x - ia->x, ib->y - ia->y);
                                auto image_t = [&](const glm::dvec2& p) {
                                    return glm::dot(p - glm::dvec2(ia->x, ia->y), ab) / glm::dot(ab, ab);
                                };
                                const glm::dvec2 m(il->x + tu->x * (l2.x - il->x), il->y + tu->x * (l2.y - il->y));
                                const double moved = image_t(glm::dvec2(il->x, il->y)) - best;
                                const double meet = image_t(m) - moved;
                                if (meet >= -0.5 && meet <= 1.5) t = project.along(std::clamp(meet, 0.0, 1.0), ia->z, ib->z);
                            }
                        }
                    double hidden = std::clamp((vis[s] ? t : 1.0 - t) + 0.5 * h, 0.0, 1.0);
                    // The crossing, half a resolution towards the visible
                    // end; where that is hidden still (the outline's chord
                    // lies inside its curve), steps of h, 2h, 4h, 8h on
                    // towards it, then bisection back to a bracket of h.
                    std::optional<double> seen;
                    // The probe at u moves `seen` or `hidden` there; false where its snap failed.
                    auto look = [&](double u) {
                        const auto q = at(u);
                        if (!q) return false;
                        if (visibility.visible(ev, *q)) {
                            seen = u;
                            shown = q;
                        } else {
                            hidden = u;
                        }
                        return true;
                    };
                    double step = h;
                    for (int k = 0; k < 5 && !seen; ++k, step = k == 1 ? h : 2.0 * step) {
                        const double u = std::max(0.0, hidden - step);
                        if (!look(u) || u == 0.0) break;
                    }
                    while (seen && hidden - *seen > h && look(0.5 * (*seen + hidden))) {
                    }
                }
            }
            if (shown) {
                ++how[i][0];
            } else {
                // Elsewhere (the feature turns away, an outline not traced):
                // bisection of the chord, each probe onto the feature and
                // marched; the visible end of the final bracket is kept.
                double lo = 0.0, hi = 1.0;  // lo on a's side
                for (int k = 0; k < bisections; ++k) {
                    const double t = 0.5 * (lo + hi);
                    const std::optional<glm::dvec3> q = probe(t);
                    if (!q) break;
                    const bool seen = visibility.visible(ev, *q);
                    (seen == vis[s] ? lo : hi) = t;
                    if (seen) shown = q;
                }
                if (shown) ++how[i][1];
            }
            if (shown) found[i].push_back({s, *shown});
        }
    });
    std::size_t total = 0;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        const auto& at = found[i];
        if (at.empty()) continue;
        blackboard::FeatureLine& l = *lines[i];
        std::vector<bool>& vis = *visible[i];
        std::vector<glm::dvec3> points;
        std::vector<bool> flags;
        points.reserve(l.points.size() + at.size());
        flags.reserve(l.points.size() + at.size());
        std::size_t next = 0;
        for (std::size_t s = 0; s < l.points.size(); ++s) {
            points.push_back(l.points[s]);
            flags.push_back(vis[s]);
            if (next < at.size() && at[next].first == s) {
                points.push_back(at[next].second);
                flags.push_back(true);
                ++next;
            }
        }
        l.points = std::move(points);
        vis = std::move(flags);
        total += at.size();
        if (stats) {
            stats->from_outlines += how[i][0];
            stats->by_bisection += how[i][1];
        }
    }
    return total;
}

}  // namespace smarticles::engine
