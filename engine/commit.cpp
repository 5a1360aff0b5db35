#include "engine/commit.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>

namespace smarticles::engine {

using blackboard::Voxel;
using blackboard::VoxelKey;

Committed commit_inboxes(blackboard::Blackboard& board, std::vector<VoxelKey> touched) {
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    std::vector<std::vector<std::pair<std::uint64_t, blackboard::FeaturePoint>>> found(touched.size());
    tbb::parallel_for(std::size_t{0}, touched.size(), [&](std::size_t i) {
        board.update_existing(touched[i], [&](Voxel& v) {
            auto by_key = [](const auto& a, const auto& b) { return a.first < b.first; };
            auto& segments = v.inbox.segments;
            std::sort(segments.begin(), segments.end(), by_key);
            for (auto& [key, seg] : segments) {
                ++v.tallies.smarticles_visited;
                v.tallies.samples += seg.steps.size();
                for (const auto& st : seg.steps) {
                    v.path_stats.add(st.value, glm::length(st.gradient), st.mean_curvature);
                    v.add_gradient_direction(st.gradient);
                }
                v.segments.push_back(std::move(seg));
            }
            auto& points = v.inbox.points;
            std::sort(points.begin(), points.end(), by_key);
            for (const auto& [key, fp] : points) {
                v.feature_points.push_back(fp);
                ++v.tallies.feature_points;
            }
            found[i] = std::move(points);
            v.inbox = {};
        });
    });
    std::vector<std::pair<std::uint64_t, blackboard::FeaturePoint>> all;
    for (auto& f : found) all.insert(all.end(), f.begin(), f.end());
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    Committed out;
    for (const auto& [key, fp] : all) out.points.push_back(fp);
    out.voxels = std::move(touched);
    return out;
}

}  // namespace smarticles::engine
