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
// alone), so evaluation does not depend on the threads. A region built is
// found without a lock: its key and pointer are published in an open
// addressing table (atomics, written once each), which a lookup reads
// only. An evaluator that is new (one per chunk of points, say) finds every
// region there. With the shard locks alone, two threads' lookups handed
// each other the locks' cache lines: an evaluator per 512 random points of
// 150 balls took 0.117 s on one thread and 0.072 s on two (a serial
// fraction of 0.23); now 0.112 and 0.057 s (0.01).

#include "field/evaluator.hpp"

#include <algorithm>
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
    /// caller builds its own): a bound on the memory of a long run. `cells`:
    /// how many distinct keys there can be at most (the region grid's cells
    /// over the support), which bounds the lookup table too.
    explicit RegionCache(std::size_t capacity, std::size_t cells = ~std::size_t{0}) : capacity_(capacity) {
        std::size_t slots = 16;
        while (slots < 2 * std::min(capacity, cells)) slots *= 2;
        slots_ = std::make_unique<Slot[]>(slots);
        mask_ = slots - 1;
    }

    /// The region of cell `key`, from build() (returning a Region) if no one
    /// built it before; null where the cache is full.
    template <class Build>
    const Region* get(std::uint64_t key, Build&& build) {
        if (const Region* r = find(key)) return r;
        locked_.fetch_add(1, std::memory_order_relaxed);
        Shard& s = shards_[(key * 0x9e3779b97f4a7c15ull) >> (64 - kShardBits)];
        std::lock_guard lock(s.mutex);
        auto it = s.regions.find(key);
        if (it != s.regions.end()) return it->second.get();
        if (size_.load(std::memory_order_relaxed) >= capacity_) return nullptr;
        size_.fetch_add(1, std::memory_order_relaxed);
        const Region* r = s.regions.emplace(key, std::make_unique<Region>(build())).first->second.get();
        publish(key, r);
        return r;
    }
    /// Regions held.
    [[nodiscard]] std::size_t size() const { return size_.load(std::memory_order_relaxed); }
    /// Lookups that took a shard's lock: those of a region not built yet
    /// (or being built, or beyond the table), not of one built before.
    [[nodiscard]] std::uint64_t locked_lookups() const { return locked_.load(std::memory_order_relaxed); }

private:
    static constexpr int kShardBits = 6;
    struct Shard {
        std::mutex mutex;
        std::unordered_map<std::uint64_t, std::unique_ptr<Region>> regions;
    };
    /// A published region: its key + 1 (0: the slot is free) and pointer
    /// (null while its key is claimed and the pointer not yet stored).
    struct Slot {
        std::atomic<std::uint64_t> key{0};
        std::atomic<const Region*> region{nullptr};
    };
    [[nodiscard]] std::size_t home(std::uint64_t key) const {
        return static_cast<std::size_t>((key * 0x9e3779b97f4a7c15ull) >> 17) & mask_;
    }
    /// The region published for `key`, or null (not built, or not yet
    /// published: the caller takes the shard's lock and waits for it).
    const Region* find(std::uint64_t key) const {
        for (std::size_t h = home(key);; h = (h + 1) & mask_) {
            const std::uint64_t k = slots_[h].key.load(std::memory_order_acquire);
            if (k == key + 1) return slots_[h].region.load(std::memory_order_acquire);
            if (k == 0) return nullptr;
        }
    }
    /// Under the key's shard lock: no one else publishes this key. The
    /// table has room for twice the regions kept, so a free slot is found.
    /// A table half full publishes no more (a key beyond `cells`): those
    /// regions are found under their shard's lock.
    void publish(std::uint64_t key, const Region* r) {
        if (published_.fetch_add(1, std::memory_order_relaxed) >= (mask_ + 1) / 2) return;
        for (std::size_t h = home(key);; h = (h + 1) & mask_) {
            std::uint64_t expected = 0;
            if (slots_[h].key.compare_exchange_strong(expected, key + 1, std::memory_order_acq_rel)) {
                slots_[h].region.store(r, std::memory_order_release);
                return;
            }
        }
    }

    std::array<Shard, std::size_t{1} << kShardBits> shards_;
    std::atomic<std::size_t> size_{0};
    std::size_t capacity_;
    std::unique_ptr<Slot[]> slots_;
    std::size_t mask_ = 0;
    std::atomic<std::size_t> published_{0};
    std::atomic<std::uint64_t> locked_{0};
};

}  // namespace smarticles::field::detail
