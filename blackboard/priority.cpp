#include "blackboard/priority.hpp"

#include "blackboard/blackboard.hpp"

#include <algorithm>
#include <cmath>

namespace smarticles::blackboard {

double corner_workload(int inside) {
    switch (inside) {
    case 1: case 7: return 0.25;
    case 2: case 6: return 0.50;
    case 3: case 5: return 0.75;
    case 4: return 1.00;
    default: return 0.0;
    }
}

NeighbourhoodMaxima neighbourhood_maxima(std::span<const WorkloadInput> voxels) {
    NeighbourhoodMaxima m;
    for (const WorkloadInput& v : voxels) {
        m.psi_c = std::max(m.psi_c, corner_workload(v.corners_inside));
        m.theta = std::max(m.theta, v.theta);
        m.samples = std::max(m.samples, static_cast<double>(v.samples));
    }
    return m;
}

PriorityTerms compute_priority(const WorkloadInput& v, const NeighbourhoodMaxima& m) {
    PriorityTerms p;
    p.theta = v.theta;
    p.psi_c = corner_workload(v.corners_inside);
    p.psi_g = m.theta > 0.0 ? v.theta / m.theta : 0.0;           // (3.1)
    p.psi_d = m.psi_d > 0.0 ? v.lod / m.psi_d : 0.0;
    const double psi_g_max = m.theta > 0.0 ? 1.0 : 0.0;            // max of θ/Θ_max is 1
    const double denom = m.psi_c + psi_g_max + m.psi_d;
    p.psi = denom > 0.0 ? (p.psi_c + p.psi_g + p.psi_d) / denom : 0.0;  // (3.2)
    p.sigma = m.samples > 0.0 ? static_cast<double>(v.samples) / m.samples : 0.0;  // (3.3)
    p.sigma_g = p.psi_g / std::ldexp(1.0, static_cast<int>(std::min<std::uint64_t>(v.feature_points, 1000)));  // (3.4)
    p.psi_prime = denom > 0.0 ? (p.psi_c + p.sigma_g + p.psi_d) / denom : 0.0;  // (3.5)
    p.phi = p.psi_prime - p.psi_prime * p.sigma;                                // (3.6), SPEC §2.4
    return p;
}

WorkloadInput workload_input(const Voxel& v) {
    WorkloadInput in;
    in.corners_inside = v.corners_inside;
    in.theta = v.priority.theta;
    in.lod = v.lod;
    in.feature_points = v.tallies.feature_points;
    in.samples = v.tallies.samples;
    return in;
}

void update_priorities(Blackboard& board, std::span<const VoxelKey> voxels, int n) {
    // Read every input first, then write: each voxel's terms depend on its
    // neighbours' inputs as they were, whatever the order.
    std::vector<PriorityTerms> terms(voxels.size());
    for (std::size_t i = 0; i < voxels.size(); ++i) {
        std::vector<WorkloadInput> hood;
        for (const VoxelKey& q : board.neighbourhood(voxels[i], n))
            board.read(q, [&](const Voxel& v) { hood.push_back(workload_input(v)); });
        WorkloadInput self;
        board.read(voxels[i], [&](const Voxel& v) { self = workload_input(v); });
        terms[i] = compute_priority(self, neighbourhood_maxima(hood));
    }
    for (std::size_t i = 0; i < voxels.size(); ++i)
        board.update_existing(voxels[i], [&](Voxel& v) {
            const double theta = v.priority.theta;
            v.priority = terms[i];
            v.priority.theta = theta;
        });
}

}  // namespace smarticles::blackboard
