#pragma once
// The blackboard (§3.6): a sparse voxel grid holding only voxels near the
// surface, shared by every smarticle task.
//
// Concurrency: the grid is split into S shards (a power of two), a voxel's
// shard chosen by a hash of its key; each shard has its own reader-writer
// lock and hash map. read() takes the shard's lock shared, update() takes it
// exclusively, so tasks on different shards never contend. The callbacks run
// under the lock: keep them short and never call back into the blackboard
// from them. Voxels are never removed; pointers stay valid for the
// blackboard's lifetime but must only be dereferenced under the lock.

#include "blackboard/voxel.hpp"
#include "field/box.hpp"

#include <memory>
#include <mutex>
#include <shared_mutex>
#include <unordered_map>
#include <vector>

namespace smarticles::blackboard {

struct BlackboardOptions {
    std::uint32_t shards = 64;  ///< a power of two
    int resolution = 20;        ///< voxels along the longest axis of the bounds (§3.6: 10³–25³)
};

class Blackboard {
public:
    /// @throw std::invalid_argument for a shard count that is not a power of
    /// two, a resolution outside [1, 1024] or empty bounds
    Blackboard(const field::Box& bounds, BlackboardOptions options = {});

    [[nodiscard]] double voxel_size() const { return size_; }
    [[nodiscard]] const glm::dvec3& origin() const { return origin_; }
    [[nodiscard]] int resolution() const { return resolution_; }
    [[nodiscard]] std::uint32_t shard_count() const { return static_cast<std::uint32_t>(shards_.size()); }

    /// The voxel containing p (for a point more than 2^30 voxels off, or
    /// not a number, a voxel 2^30 off along that axis: none the board holds).
    [[nodiscard]] VoxelKey key_of(const glm::dvec3& p) const;
    [[nodiscard]] glm::dvec3 voxel_origin(const VoxelKey& k) const;
    [[nodiscard]] field::Box voxel_box(const VoxelKey& k) const;
    /// The deterministic id of a voxel key.
    [[nodiscard]] static std::uint64_t voxel_id(const VoxelKey& k);

    /// Runs fn(const Voxel&) under a shared lock; false when the voxel is absent.
    template <class Fn>
    bool read(const VoxelKey& k, Fn&& fn) const {
        const Shard& s = shard(k);
        std::shared_lock lock(s.mutex);
        auto it = s.voxels.find(k);
        if (it == s.voxels.end()) return false;
        fn(static_cast<const Voxel&>(*it->second));
        return true;
    }
    /// The voxel, or null when absent. Its address holds for the board's
    /// life (voxels are never removed); reading it through the pointer,
    /// without its shard's lock, is safe only while nothing updates the
    /// board (between a run's phases, as the manager's task list does).
    [[nodiscard]] const Voxel* find(const VoxelKey& k) const {
        const Shard& s = shard(k);
        std::shared_lock lock(s.mutex);
        auto it = s.voxels.find(k);
        return it == s.voxels.end() ? nullptr : it->second.get();
    }
    /// Runs fn(Voxel&) under an exclusive lock, creating the voxel if absent;
    /// returns true when it was created.
    template <class Fn>
    bool update(const VoxelKey& k, Fn&& fn) {
        Shard& s = shard(k);
        std::unique_lock lock(s.mutex);
        auto [it, created] = s.voxels.try_emplace(k);
        if (created) it->second = make_voxel(k);
        fn(*it->second);
        return created;
    }
    /// Runs fn(Voxel&) under an exclusive lock if the voxel exists.
    template <class Fn>
    bool update_existing(const VoxelKey& k, Fn&& fn) {
        Shard& s = shard(k);
        std::unique_lock lock(s.mutex);
        auto it = s.voxels.find(k);
        if (it == s.voxels.end()) return false;
        fn(*it->second);
        return true;
    }

    /// Runs fn(const Voxel&) on every voxel of shard s (< shard_count())
    /// under the shard's shared lock, in no particular order.
    template <class Fn>
    void read_shard(std::uint32_t s, Fn&& fn) const {
        const Shard& sh = shards_[s];
        std::shared_lock lock(sh.mutex);
        for (const auto& [k, v] : sh.voxels) fn(static_cast<const Voxel&>(*v));
    }
    /// Runs fn(Voxel&) on every voxel of shard s under the shard's
    /// exclusive lock, in no particular order.
    template <class Fn>
    void update_shard(std::uint32_t s, Fn&& fn) {
        Shard& sh = shards_[s];
        std::unique_lock lock(sh.mutex);
        for (auto& [k, v] : sh.voxels) fn(*v);
    }
    [[nodiscard]] bool contains(const VoxelKey& k) const;
    [[nodiscard]] std::size_t size() const;
    /// All voxel keys, sorted (a deterministic order for any thread count).
    [[nodiscard]] std::vector<VoxelKey> keys() const;
    /// Keys of the existing voxels within n of k in every axis (§3.3), sorted.
    [[nodiscard]] std::vector<VoxelKey> neighbourhood(const VoxelKey& k, int n) const;

private:
    struct alignas(64) Shard {
        mutable std::shared_mutex mutex;
        std::unordered_map<VoxelKey, std::unique_ptr<Voxel>, VoxelKeyHash> voxels;
    };
    Shard& shard(const VoxelKey& k) { return shards_[hash_key(k) & mask_]; }
    const Shard& shard(const VoxelKey& k) const { return shards_[hash_key(k) & mask_]; }
    std::unique_ptr<Voxel> make_voxel(const VoxelKey& k) const;

    glm::dvec3 origin_{0.0};
    double size_ = 1.0;
    int resolution_ = 20;
    std::uint64_t mask_ = 0;
    std::vector<Shard> shards_;
};

}  // namespace smarticles::blackboard
