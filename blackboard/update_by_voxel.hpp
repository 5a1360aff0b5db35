#pragma once
// Many updates to many voxels, in parallel and deterministically: the items
// are grouped by voxel (a stable sort, so each voxel's items keep their
// order), and each voxel is one task that applies its items in that order
// under its shard's lock. The result is what applying the items one by one
// would give, for any thread count, since no item touches another voxel.

#include "blackboard/blackboard.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <utility>
#include <vector>

namespace smarticles::blackboard {

/// Applies apply(voxel, item) for every (key, item), grouped by key; sorts
/// `items` by key on the way.
template <class Item, class Apply>
void update_by_voxel(Blackboard& board, std::vector<std::pair<VoxelKey, Item>>& items, Apply apply) {
    std::stable_sort(items.begin(), items.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<std::size_t> groups;
    for (std::size_t g = 0; g < items.size(); ++g)
        if (g == 0 || items[g].first != items[g - 1].first) groups.push_back(g);
    groups.push_back(items.size());
    tbb::parallel_for(std::size_t{0}, groups.size() - 1, [&](std::size_t g) {
        board.update(items[groups[g]].first, [&](Voxel& v) {
            for (std::size_t q = groups[g]; q < groups[g + 1]; ++q) apply(v, items[q].second);
        });
    });
}

}  // namespace smarticles::blackboard
