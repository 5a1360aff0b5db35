#pragma once
// Streaming statistics (Welford): mean, range and standard deviation of a
// sample stream without keeping the samples (§3.6.2).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace smarticles::blackboard {

struct RunningStats {
    std::uint64_t count = 0;
    double mean = 0.0;
    double m2 = 0.0;
    double min = std::numeric_limits<double>::infinity();
    double max = -std::numeric_limits<double>::infinity();

    void add(double x) {
        ++count;
        const double d = x - mean;
        mean += d / static_cast<double>(count);
        m2 += d * (x - mean);
        min = std::min(min, x);
        max = std::max(max, x);
    }
    [[nodiscard]] double range() const { return count ? max - min : 0.0; }
    /// Population standard deviation.
    [[nodiscard]] double stddev() const { return count ? std::sqrt(m2 / static_cast<double>(count)) : 0.0; }
};

/// Statistics of field value and gradient magnitude for one kind of sample.
struct SampleStats {
    RunningStats value;
    RunningStats gradient;
    RunningStats mean_curvature;  ///< of the samples that carry curvature
    void add(double v, double grad_norm) {
        value.add(v);
        gradient.add(grad_norm);
    }
    void add(double v, double grad_norm, double h) {
        add(v, grad_norm);
        mean_curvature.add(h);
    }
};

}  // namespace smarticles::blackboard
