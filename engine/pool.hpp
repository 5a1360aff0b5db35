#pragma once
// The free-smarticle pool (§3.4.1): smarticles return to it when their task
// is done and are handed out again, with their identity, before new ones
// are made. Used by the manager's thread only.

#include "agents/smarticle.hpp"

#include <memory>
#include <vector>

namespace smarticles::engine {

class SmarticlePool {
public:
    SmarticlePool(blackboard::Blackboard& board, const agents::TracedIndex& traced) : board_(board), traced_(traced) {}

    /// A free smarticle, or a new one when none is free.
    agents::Smarticle* acquire() {
        if (free_.empty()) {
            all_.push_back(std::make_unique<agents::Smarticle>(all_.size(), board_, traced_));
            return all_.back().get();
        }
        agents::Smarticle* s = free_.back();
        free_.pop_back();
        return s;
    }
    void release(agents::Smarticle* s) { free_.push_back(s); }
    /// Smarticles made so far.
    [[nodiscard]] std::size_t created() const { return all_.size(); }

private:
    blackboard::Blackboard& board_;
    const agents::TracedIndex& traced_;
    std::vector<std::unique_ptr<agents::Smarticle>> all_;
    std::vector<agents::Smarticle*> free_;
};

}  // namespace smarticles::engine
