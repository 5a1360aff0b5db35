#pragma once
// The prioritised task list (§3.5.3): places where a feature may be (rough
// points, points smarticles identified, the host's own tasks), each with
// the behaviour that follows it there, ordered by the behaviour's rank, then
// by the priority Φ of the voxel that holds it (eqs 3.1–3.6), then by age.
// Priorities follow the work: refresh() reads every open task's Φ again
// from the blackboard after each commit, so that voxels where work was done
// fall back and the others come forward.

#include "agents/behaviour.hpp"
#include "blackboard/blackboard.hpp"
#include "engine/line_linking.hpp"
#include "field/box.hpp"

#include <cstdint>
#include <unordered_map>
#include <optional>
#include <span>
#include <vector>

namespace smarticles::engine {

/// A place where a behaviour may find work.
struct Candidate {
    const agents::BehaviourInfo* behaviour = nullptr;
    glm::dvec3 point{0.0};
    double priority = 0.0;   ///< Φ of its voxel, as last refreshed
    double first_priority = 0.0;  ///< ... as at the first refresh after it was added
    bool refreshed = false;
    std::uint64_t order = 0; ///< age: the order it was added in
    bool done = false;       ///< tried, or found covered by a traced line
    /// The size of the feature it may lie on (0: a voxel's, the default):
    /// a traced line covers it within this distance.
    double scale = 0.0;
    /// The parts of the surface at its point (field::Sample::part; a
    /// crease candidate's two), once a choice needed them (BatchRules::parts_at).
    std::optional<agents::LineParts> parts;
    /// A point identified on its line (not a rough one, up to a voxel off
    /// it): a line covers it within this (0: the kind's radius, or its scale's).
    double covered = 0.0;
    /// The epoch (LineStamps) at which no committed line covered it; 0: not
    /// known. Until a line is committed near it, it is still not covered.
    std::uint64_t clear_at = 0;
    /// The voxel that holds it, once refresh() found it (Blackboard::find).
    const blackboard::Voxel* voxel = nullptr;
};

/// Items filed by the grid cell their point is in. Over the bounds given
/// the cells are an array (points beyond them go to its border cells),
/// else, or where the array would pass `max_cells`, a hash map. around(p)
/// visits the cells within one of p's in every axis: every item within a
/// cell of p is in one of them, either way. (An array cell is an empty
/// vector, 24 bytes: a million cells, 24 MiB, at most by default.)
template <class T>
class CellBins {
public:
    CellBins(double cell, const field::Box& bounds, std::size_t max_cells = std::size_t{1} << 20) : cell_(cell) {
        if (bounds.empty() || !(cell > 0.0)) return;
        const glm::dvec3 n = glm::floor(bounds.extent() / cell) + 1.0;
        if (!(n.x * n.y * n.z <= static_cast<double>(max_cells))) return;
        lo_ = bounds.lo;
        dims_ = glm::ivec3(n);
        dense_.resize(static_cast<std::size_t>(dims_.x) * dims_.y * dims_.z);
    }
    std::vector<T>& bin(const glm::dvec3& p) {
        if (dense_.empty()) return sparse_[cell_key(p, cell_)];
        const glm::ivec3 c = dense_cell(p);
        return dense_[index(c)];
    }
    /// f(const std::vector<T>&) for each cell around p (no cell twice).
    template <class F>
    void around(const glm::dvec3& p, F&& f) const {
        if (dense_.empty()) {
            for (int dk = -1; dk <= 1; ++dk)
                for (int dj = -1; dj <= 1; ++dj)
                    for (int di = -1; di <= 1; ++di)
                        if (auto it = sparse_.find(cell_key(p, cell_, di, dj, dk)); it != sparse_.end()) f(it->second);
            return;
        }
        const glm::ivec3 c = dense_cell(p);
        const glm::ivec3 a = glm::max(c - 1, glm::ivec3(0)), b = glm::min(c + 1, dims_ - 1);
        for (int k = a.z; k <= b.z; ++k)
            for (int j = a.y; j <= b.y; ++j)
                for (int i = a.x; i <= b.x; ++i)
                    if (const std::vector<T>& v = dense_[index({i, j, k})]; !v.empty()) f(v);
    }

private:
    [[nodiscard]] glm::ivec3 dense_cell(const glm::dvec3& p) const {
        const glm::dvec3 c = glm::floor((p - lo_) / cell_);
        glm::ivec3 out(0);
        for (int a = 0; a < 3; ++a)  // (a NaN goes to cell 0)
            out[a] = c[a] >= 0.0 ? (c[a] < dims_[a] - 1 ? static_cast<int>(c[a]) : dims_[a] - 1) : 0;
        return out;
    }
    [[nodiscard]] std::size_t index(const glm::ivec3& c) const {
        return (static_cast<std::size_t>(c.z) * dims_.y + c.y) * dims_.x + c.x;
    }
    double cell_;
    glm::dvec3 lo_{0.0};
    glm::ivec3 dims_{0};
    std::vector<std::vector<T>> dense_;
    std::unordered_map<std::uint64_t, std::vector<T>> sparse_;
};

class TaskList {
public:
    /// @param cell the grid cell for mark_around (at least its radius)
    /// @param bounds where the candidates are (CellBins: an array of cells over them)
    explicit TaskList(double cell, const field::Box& bounds = {}) : grid_(cell, bounds), refinements_(cell, bounds) {}

    /// @param parts the parts of the surface at p, when known (Candidate::parts)
    /// @param covered Candidate::covered
    void add(const agents::BehaviourInfo& behaviour, const glm::dvec3& p, double scale = 0.0,
             std::optional<agents::LineParts> parts = std::nullopt, double covered = 0.0);
    /// Reads every open candidate's Φ from the board and puts the open ones
    /// in the list's order (rank, Φ descending, age); drops the done ones.
    /// Reads the voxels without their locks: only while nothing updates
    /// the board.
    void refresh(const blackboard::Blackboard& board);
    /// The open candidates in order, as of the last refresh().
    [[nodiscard]] const std::vector<std::size_t>& order() const { return order_; }
    Candidate& operator[](std::size_t i) { return all_[i]; }
    const Candidate& operator[](std::size_t i) const { return all_[i]; }
    [[nodiscard]] std::size_t size() const { return all_.size(); }
    [[nodiscard]] std::size_t done() const { return done_; }
    void mark_done(std::size_t i);
    /// Marks done the candidates of a behaviour within `radius` (≤ cell) of p
    /// (a candidate with Candidate::covered only within that), where a task
    /// seeded at p on a feature of size `scale` (0: the run's step) failed.
    /// A candidate of a smaller feature, which its task would trace at a
    /// finer step, only within that step (2 × its scale).
    void mark_around(const agents::BehaviourInfo* behaviour, const glm::dvec3& p, double radius, double scale = 0.0);
    /// Gives the candidates of a behaviour within `radius` (≤ cell) of p,
    /// open ones and those added later (the points smarticles identify
    /// there), a feature scale of at most `scale`: they lie by a feature
    /// smaller than the voxels, and trace it with steps to match.
    void refine_around(const agents::BehaviourInfo* behaviour, const glm::dvec3& p, double radius, double scale);
    /// What, for each q in turn, refine_around(t, points[q], radii[q],
    /// scales[q]) for every t of `refined` and then add(behaviour,
    /// points[q], scales[q]) do, with the candidates' scans in parallel. The
    /// same list: a candidate's scale ends as the least of its own and of
    /// every refinement of its behaviour that reaches it, in any order
    /// (scales are positive).
    void add_small_features(std::span<const agents::BehaviourInfo* const> refined, const agents::BehaviourInfo& behaviour,
                            std::span<const glm::dvec3> points, std::span<const double> radii,
                            std::span<const double> scales);

private:
    void push(const agents::BehaviourInfo& behaviour, const glm::dvec3& p, double scale,
              std::optional<agents::LineParts> parts = std::nullopt, double covered = 0.0);
    /// `scale` (0: none) lowered to every refinement of the behaviour within its radius of p.
    [[nodiscard]] double refined_scale(const agents::BehaviourInfo& behaviour, const glm::dvec3& p, double scale) const;
    template <class F>
    void for_each_around(const agents::BehaviourInfo* behaviour, const glm::dvec3& p, double radius, F&& f);

    std::vector<Candidate> all_;
    std::vector<std::size_t> order_;
    /// refresh()'s arrays, kept from one refresh to the next.
    struct Entry {
        decltype(agents::BehaviourInfo::rank) rank;
        double priority;
        std::uint64_t age;
        std::size_t index;
    };
    std::vector<Entry> entries_, stay_, move_;
    static constexpr char kStays = 0, kMoved = 1, kDropped = 2;
    std::vector<char> moved_;  ///< each listed candidate: kStays, kMoved or kDropped (done)
    std::size_t done_ = 0;
    CellBins<std::size_t> grid_;
    struct Refinement {
        const agents::BehaviourInfo* behaviour;
        glm::dvec3 point;
        double radius, scale;
    };
    CellBins<Refinement> refinements_;
};

/// Exploration targets (§3.5.3's last priority, §5.6): the surface voxels no
/// path has sampled yet and no explorer has been sent to, by Φ descending
/// (then by key), at most `limit`. Reads committed data only.
std::vector<blackboard::VoxelKey> under_sampled(const blackboard::Blackboard& board,
                                                const std::vector<blackboard::VoxelKey>& keys,
                                                const std::vector<char>& explored, std::size_t limit);

}  // namespace smarticles::engine
