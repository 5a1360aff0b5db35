#pragma once
// The manager's commit (§3.6.3), between system iterations: what the
// smarticles wrote into the voxels' inboxes while they ran is put in the
// order of its keys (task, team member, sequence) and folded into each voxel
// — path sub-segments into the path statistics, the tallies and θ's
// gradient directions, identified feature points into the voxel's list —
// so that the blackboard after a commit is the same for any thread count
// and any interleaving of the tasks' writes.

#include "blackboard/blackboard.hpp"

#include <cstdint>
#include <vector>

namespace smarticles::engine {

struct Committed {
    /// The feature points identified in the iteration, in key order.
    std::vector<blackboard::FeaturePoint> points;
    /// The voxels whose committed data changed, sorted.
    std::vector<blackboard::VoxelKey> voxels;
};

/// Commits the inboxes of `touched` (any order, repeats allowed), each voxel
/// in parallel.
Committed commit_inboxes(blackboard::Blackboard& board, std::vector<blackboard::VoxelKey> touched);

}  // namespace smarticles::engine
