#include "blackboard/blackboard.hpp"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace smarticles::blackboard {

void Voxel::add_gradient_direction(const glm::dvec3& g) {
    const double l = glm::length(g);
    if (!(l > 0.0) || gradient_directions.size() >= kMaxDirections) return;
    const glm::dvec3 u = g / l;
    // The widest angle is the arc cosine of the smallest cosine.
    double lowest = 1.0;
    for (const glm::dvec3& d : gradient_directions) lowest = std::min(lowest, glm::dot(u, d));
    if (!gradient_directions.empty())
        priority.theta = std::max(priority.theta, std::acos(std::clamp(lowest, -1.0, 1.0)));
    gradient_directions.push_back(u);
}

Blackboard::Blackboard(const field::Box& bounds, BlackboardOptions options) : resolution_(options.resolution) {
    if (options.shards == 0 || (options.shards & (options.shards - 1)) != 0)
        throw std::invalid_argument("blackboard: the shard count must be a power of two");
    if (options.resolution < 1 || options.resolution > 1024)
        throw std::invalid_argument("blackboard: the resolution must be in [1, 1024]");
    if (bounds.empty()) throw std::invalid_argument("blackboard: the model's bounds are empty");
    const glm::dvec3 e = bounds.extent();
    size_ = std::max({e.x, e.y, e.z}) / options.resolution;
    // Offset the grid by a fraction of a voxel so that symmetric models do
    // not put their surface exactly on grid planes.
    origin_ = bounds.lo - (0.5 + 1.0 / 64.0) * size_;
    mask_ = options.shards - 1;
    shards_ = std::vector<Shard>(options.shards);
}

VoxelKey Blackboard::key_of(const glm::dvec3& p) const {
    const glm::dvec3 c = glm::floor((p - origin_) / size_);
    // A coordinate beyond ±2^30 voxels, or not a number (a proposal where
    // the field overflowed), goes to ±2^30: a voxel no board holds, whose
    // neighbours' keys do not overflow either.
    auto index = [](double x) {
        constexpr double kFar = 1 << 30;
        if (!(x > -kFar)) return -static_cast<std::int32_t>(kFar);  // NaN too
        if (!(x < kFar)) return static_cast<std::int32_t>(kFar);
        return static_cast<std::int32_t>(x);
    };
    return {index(c.x), index(c.y), index(c.z)};
}

glm::dvec3 Blackboard::voxel_origin(const VoxelKey& k) const {
    return origin_ + size_ * glm::dvec3(k.i, k.j, k.k);
}

field::Box Blackboard::voxel_box(const VoxelKey& k) const {
    const glm::dvec3 o = voxel_origin(k);
    return {o, o + size_};
}

std::uint64_t Blackboard::voxel_id(const VoxelKey& k) { return grid_point(k.i, k.j, k.k); }

std::unique_ptr<Voxel> Blackboard::make_voxel(const VoxelKey& k) const {
    auto v = std::make_unique<Voxel>();
    v->key = k;
    v->id = voxel_id(k);
    v->origin = voxel_origin(k);
    return v;
}

bool Blackboard::contains(const VoxelKey& k) const {
    const Shard& s = shard(k);
    std::shared_lock lock(s.mutex);
    return s.voxels.count(k) != 0;
}

std::size_t Blackboard::size() const {
    std::size_t n = 0;
    for (const Shard& s : shards_) {
        std::shared_lock lock(s.mutex);
        n += s.voxels.size();
    }
    return n;
}

std::vector<VoxelKey> Blackboard::keys() const {
    std::vector<VoxelKey> out;
    for (const Shard& s : shards_) {
        std::shared_lock lock(s.mutex);
        for (const auto& [k, v] : s.voxels) out.push_back(k);
    }
    tbb::parallel_sort(out.begin(), out.end());
    return out;
}

std::vector<VoxelKey> Blackboard::neighbourhood(const VoxelKey& k, int n) const {
    std::vector<VoxelKey> out;
    for (int dk = -n; dk <= n; ++dk)
        for (int dj = -n; dj <= n; ++dj)
            for (int di = -n; di <= n; ++di) {
                const VoxelKey q{k.i + di, k.j + dj, k.k + dk};
                if (contains(q)) out.push_back(q);
            }
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace smarticles::blackboard
