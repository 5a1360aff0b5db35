#pragma once
// Counting field evaluations, the seed's cost measure (§7.1.1). Each
// evaluator owns one slot and is the only writer of it, so an increment is a
// plain relaxed load and store on its own cache line; total() sums all slots
// on demand and may run while evaluators count.

#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <vector>

namespace smarticles::field {

class EvaluationCounter {
public:
    struct alignas(64) Slot {
        std::atomic<std::uint64_t> count{0};
        void add(std::uint64_t n) { count.store(count.load(std::memory_order_relaxed) + n, std::memory_order_relaxed); }
    };

    /// A slot for one evaluator; counts stay in the total after release.
    Slot* acquire() {
        std::lock_guard lock(mutex_);
        if (!free_.empty()) {
            Slot* s = free_.back();
            free_.pop_back();
            return s;
        }
        return &slots_.emplace_back();
    }
    void release(Slot* s) {
        std::lock_guard lock(mutex_);
        free_.push_back(s);
    }
    /// Adds n evaluations counted elsewhere (e.g. by a stage's own counter).
    void add(std::uint64_t n) {
        Slot* s = acquire();
        s->add(n);
        release(s);
    }
    /// Evaluations counted so far by all evaluators of this counter.
    [[nodiscard]] std::uint64_t total() const {
        std::lock_guard lock(mutex_);
        std::uint64_t sum = 0;
        for (const Slot& s : slots_) sum += s.count.load(std::memory_order_relaxed);
        return sum;
    }

private:
    mutable std::mutex mutex_;
    std::deque<Slot> slots_;
    std::vector<Slot*> free_;
};

}  // namespace smarticles::field
