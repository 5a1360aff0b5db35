#include "engine/line_linking.hpp"

#include <algorithm>
#include <tuple>
#include <unordered_map>

namespace smarticles::engine {

using agents::SurfacePoint;
using blackboard::FeatureKind;
using blackboard::FeatureLine;

namespace {

/// How many of a line's last segments an end of another line is compared
/// with, to tell two stretches of one line that overlap.
constexpr std::size_t kOverlapSegments = 8;

}  // namespace

std::uint64_t cell_key(const glm::dvec3& p, double cell, int di, int dj, int dk) {
    const glm::dvec3 c = glm::floor(p / cell);
    return blackboard::grid_point(static_cast<std::int32_t>(c.x) + di, static_cast<std::int32_t>(c.y) + dj,
                                  static_cast<std::int32_t>(c.z) + dk);
}

void mark_running_along(const agents::TraceOutcome& o, FeatureKind kind, const agents::TracedIndex& traced,
                        double radius, std::optional<double> other_part_radius, std::vector<char>& along) {
    const std::size_t n = o.points.size();
    along.resize(n, 0);
    for (std::size_t i = 0; i < n; ++i)
        if (!along[i])
            along[i] = traced.near_line(
                kind, o.points[i].position, radius,
                o.points[i + 1 < n ? i + 1 : i].position - o.points[i > 0 ? i - 1 : i].position,
                other_part_radius ? std::optional<agents::OnPart>(agents::OnPart{o.points[i].part, *other_part_radius})
                                  : std::nullopt);
}

// Splits a traced line where it runs along lines traced before (two
// smarticles of one iteration may have traced the same feature). Lines that
// only cross or meet it (junctions) keep every point.
std::vector<NewPart> new_parts(const agents::TraceOutcome& o, FeatureKind kind, const agents::TracedIndex& traced,
                               double radius, std::optional<double> other_part_radius) {
    std::vector<char> along;
    mark_running_along(o, kind, traced, radius, other_part_radius, along);
    return new_parts(o, kind, std::move(along));
}

std::vector<NewPart> new_parts(const agents::TraceOutcome& o, FeatureKind kind, std::vector<char> along) {
    std::vector<NewPart> parts;
    const std::size_t n = o.points.size();
    along.resize(n, 0);
    // A point runs along a traced line when one of its kind is within
    // `radius` and heads the same way; a run of fewer than kMinRun such
    // points is where two lines meet (a junction, or two tasks' stretches
    // meeting half-way), and is kept.
    constexpr std::size_t kMinRun = 3;
    for (std::size_t i = 0; i < n;) {
        if (!along[i]) {
            ++i;
            continue;
        }
        std::size_t j = i;
        while (j < n && along[j]) ++j;
        if (j - i < kMinRun && j - i < n) std::fill(along.begin() + static_cast<std::ptrdiff_t>(i), along.begin() + static_cast<std::ptrdiff_t>(j), 0);
        i = j;
    }
    NewPart cur{{kind, blackboard::Stage::traced, false, {}}, {}};
    auto flush = [&] {
        if (cur.line.points.size() >= 2) parts.push_back(cur);
        cur.line.points.clear();
        cur.surface_parts.clear();
    };
    bool all_kept = true;
    for (std::size_t i = 0; i < n; ++i) {
        if (along[i]) {
            all_kept = false;
            flush();
        } else {
            cur.line.points.push_back(o.points[i].position);
            cur.surface_parts.push_back(agents::line_parts(o.points[i]));
        }
    }
    flush();
    if (o.closed && all_kept && parts.size() == 1) parts[0].line.closed = true;
    // A closed line cut somewhere: its last part continues into its first.
    if (o.closed && !all_kept && parts.size() >= 2 && !along[0] && !along[n - 1]) {
        NewPart& first = parts.front();
        const NewPart& last = parts.back();
        first.line.points.insert(first.line.points.begin(), last.line.points.begin(), last.line.points.end());
        first.surface_parts.insert(first.surface_parts.begin(), last.surface_parts.begin(), last.surface_parts.end());
        parts.pop_back();
    }
    return parts;
}

// Joins open traced lines of one kind whose ends are close (§2.4.1: "link
// the endpoints from any two silhouette chains that are within a certain
// distance"), and closes lines whose own ends meet. Two ends are linked
// when each line heads for the other end (within 60°; within 25° when the
// gap is more than one and a half steps of the lines), nearest pairs first,
// each end at most once: at a junction an end takes the line it continues,
// not whichever came first.
void link_end_points(std::vector<FeatureLine>& lines, double radius) {
    struct End {
        std::size_t line;
        bool back;
    };
    const std::size_t n = lines.size();
    auto open = [&](std::size_t i) { return !lines[i].closed && lines[i].points.size() >= 2; };
    auto point = [&](const End& e) -> const glm::dvec3& {
        const auto& p = lines[e.line].points;
        return e.back ? p.back() : p.front();
    };
    // Each line's step (its longest: steps shorten where a line turns): a
    // pair is linked within three steps of the coarser line (and `radius`),
    // so that the lines of small features are not joined across gaps wider
    // than the features; beyond one and a half steps both lines must head
    // straight for the other end.
    std::vector<double> spacing(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        const auto& p = lines[i].points;
        for (std::size_t k = 1; k < p.size(); ++k) spacing[i] = std::max(spacing[i], glm::length(p[k] - p[k - 1]));
    }
    auto outward = [&](const End& e) {
        const auto& p = lines[e.line].points;
        return e.back ? agents::unit_or_zero(p[p.size() - 1] - p[p.size() - 2]) : agents::unit_or_zero(p[0] - p[1]);
    };
    // Whether p lies within `reach` of the last kOverlapSegments segments of
    // the line of end e, counted from that end.
    auto near_line = [&](const glm::dvec3& p, const End& e, double reach) {
        const auto& q = lines[e.line].points;
        const std::size_t m = std::min(q.size() - 1, kOverlapSegments);
        auto at = [&](std::size_t k) -> const glm::dvec3& { return e.back ? q[q.size() - 1 - k] : q[k]; };
        for (std::size_t k = 0; k < m; ++k)
            if (agents::distance_to_segment(p, at(k), at(k + 1)) <= reach) return true;
        return false;
    };
    // Candidate pairs through a grid of cells `radius` wide.
    std::vector<End> ends;
    for (std::size_t i = 0; i < n; ++i)
        if (open(i)) {
            ends.push_back({i, false});
            ends.push_back({i, true});
        }
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    auto cell = [&](const glm::dvec3& p, int di, int dj, int dk) { return cell_key(p, radius, di, dj, dk); };
    for (std::size_t e = 0; e < ends.size(); ++e) grid[cell(point(ends[e]), 0, 0, 0)].push_back(static_cast<std::uint32_t>(e));
    struct Pair {
        double distance;
        std::uint32_t a, b;
    };
    std::vector<Pair> pairs;
    constexpr double kCos60 = 0.5;
    constexpr double kCos25 = 0.90630778703665;
    for (std::size_t e = 0; e < ends.size(); ++e)
        for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    auto it = grid.find(cell(point(ends[e]), di, dj, dk));
                    if (it == grid.end()) continue;
                    for (const std::uint32_t f : it->second) {
                        if (f <= e) continue;
                        const End &x = ends[e], &y = ends[f];
                        if (lines[x.line].kind != lines[y.line].kind) continue;
                        if (x.line == y.line && lines[x.line].points.size() <= 3) continue;
                        const glm::dvec3 v = point(y) - point(x);
                        const double d = glm::length(v);
                        const double step = std::max(spacing[x.line], spacing[y.line]);
                        const double reach = std::min(radius, 3.0 * step);
                        if (d > reach) continue;
                        const double cos_heading = d <= 1.5 * step ? kCos60 : kCos25;
                        // Ends at one point that continue each other (not
                        // two of the three lines that end at a junction);
                        // heading for each other; or overlapping by up to a
                        // third of the radius while running on opposite ways
                        // (two stretches of one line that met a little late:
                        // an end lies on the other line, within a quarter of
                        // a step of its last segments). Two lines that end
                        // near each other on opposite ways but off each
                        // other are not one line: where two balls'
                        // silhouettes end on the crease between them, they
                        // end on it a little apart (in depth), each at its
                        // junction, and the crease joins them.
                        const bool heads = d <= 1e-3 * reach
                                               ? glm::dot(outward(x), outward(y)) <= -kCos25
                                               : (glm::dot(outward(x), v) >= cos_heading * d &&
                                                  glm::dot(outward(y), -v) >= cos_heading * d) ||
                                                     (d <= reach / 3.0 && glm::dot(outward(x), outward(y)) <= -kCos60 &&
                                                      (near_line(point(x), y, 0.25 * step) ||
                                                       near_line(point(y), x, 0.25 * step)));
                        if (heads) pairs.push_back({d, static_cast<std::uint32_t>(e), f});
                    }
                }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& p, const Pair& q) {
        return std::tie(p.distance, p.a, p.b) < std::tie(q.distance, q.a, q.b);
    });
    constexpr std::uint32_t kNone = ~0u;
    std::vector<std::uint32_t> link(ends.size(), kNone);
    for (const Pair& p : pairs)
        if (link[p.a] == kNone && link[p.b] == kNone) {
            link[p.a] = p.b;
            link[p.b] = p.a;
        }
    // Ends e are 2k (front) and 2k + 1 (back) of the k-th open line.
    std::vector<std::size_t> index_of(n, 0);
    for (std::size_t e = 0; e < ends.size(); e += 2) index_of[ends[e].line] = e;
    std::vector<char> used(n, 0);
    std::vector<FeatureLine> out;
    // Follows the links from line `first`, entered at end `entry`.
    auto chain = [&](std::size_t first, std::uint32_t entry) {
        FeatureLine joined{lines[first].kind, lines[first].stage, false, {}};
        std::size_t line = first;
        std::uint32_t in = entry;
        while (true) {
            used[line] = 1;
            const auto& p = lines[line].points;
            // Where two lines overlap, the points of the next one behind the
            // joined end are left out (the join does not turn back).
            std::size_t skip = 0;
            if (joined.points.size() >= 2) {
                const glm::dvec3 last = joined.points.back();
                const glm::dvec3 ahead = last - joined.points[joined.points.size() - 2];
                auto at = [&](std::size_t k) -> const glm::dvec3& { return ends[in].back ? p[p.size() - 1 - k] : p[k]; };
                while (skip + 2 < p.size() && glm::dot(at(skip) - last, ahead) <= 0.0) ++skip;
            }
            if (ends[in].back) joined.points.insert(joined.points.end(), p.rbegin() + static_cast<std::ptrdiff_t>(skip), p.rend());
            else joined.points.insert(joined.points.end(), p.begin() + static_cast<std::ptrdiff_t>(skip), p.end());
            const std::uint32_t exit = in ^ 1u;
            const std::uint32_t next = link[exit];
            if (next == kNone) break;
            if (ends[next].line == first && next == entry) {
                joined.closed = true;
                break;
            }
            if (used[ends[next].line]) break;
            line = ends[next].line;
            in = next;
        }
        out.push_back(std::move(joined));
    };
    for (std::size_t i = 0; i < n; ++i) {
        if (!open(i)) continue;
        const auto f = static_cast<std::uint32_t>(index_of[i]);
        if (!used[i] && link[f] == kNone) chain(i, f);
        else if (!used[i] && link[f + 1] == kNone) chain(i, f + 1);
    }
    for (std::size_t i = 0; i < n; ++i) {  // what is left are loops of lines
        if (!open(i) || used[i]) continue;
        chain(i, static_cast<std::uint32_t>(index_of[i]));
    }
    for (std::size_t i = 0; i < n; ++i)
        if (!open(i)) out.push_back(std::move(lines[i]));
    lines = std::move(out);
}

void drop_stubs(std::vector<FeatureLine>& lines) {
    std::erase_if(lines, [](const FeatureLine& l) { return !l.closed && l.points.size() < kMinLinePoints; });
}

}  // namespace smarticles::engine
