#pragma once
// The pruned tapes of the field's regions (Evaluator, Restriction::region),
// built once for all the evaluators of a field: every thread of every stage
// evaluates through its own Evaluator, and each used to build the regions
// it met itself (on 2 000 spheres at two threads, 106 k regions built for
// 22 k distinct ones), a cost that grows with the threads.
//
// Thread safety: get() may be called from any threads at once. A region is
// built under its shard's lock by the first caller and is immutable from
// then on; the pointer stays valid for the Field's life. A region is the
// same whichever thread builds it (it depends on the field and its box
// alone), so evaluation does not depend on the threads.

#include "field/evaluator.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <unordered_map>

namespace smarticles::field::detail {

/// The shared cache's bound: as many regions as one evaluator keeps.
inline constexpr std::size_t kSharedRegions = std::size_t{1} << 16;

class RegionCache {
public:
    /// At most `capacity` regions are kept (then get() returns null and the
    /// caller builds its own): a bound on the memory of a long run.
    explicit RegionCache(std::size_t capacity) : capacity_(capacity) {}

    /// The region of cell `key`, from build() (returning a Region) if no one
    /// built it before; null where the cache is full.
    template <class Build>
    const Region* get(std::uint64_t key, Build&& build) {
        Shard& s = shards_[(key * 0x9e3779b97f4a7c15ull) >> (64 - kShardBits)];
        std::lock_guard lock(s.mutex);
        auto it = s.regions.find(key);
        if (it != s.regions.end()) return it->second.get();
        if (size_.load(std::memory_order_relaxed) >= capacity_) return nullptr;
        size_.fetch_add(1, std::memory_order_relaxed);
        return s.regions.emplace(key, std::make_unique<Region>(build())).first->second.get();
    }
    /// Regions held.
    [[nodiscard]] std::size_t size() const { return size_.load(std::memory_order_relaxed); }

private:
    static constexpr int kShardBits = 6;
    struct Shard {
        std::mutex mutex;
        std::unordered_map<std::uint64_t, std::unique_ptr<Region>> regions;
    };
    std::array<Shard, std::size_t{1} << kShardBits> shards_;
    std::atomic<std::size_t> size_{0};
    std::size_t capacity_;
};

}  // namespace smarticles::field::detail
