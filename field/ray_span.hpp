#pragma once
// The stretch of a ray inside one primitive's support (Field::ray_supports).

#include <cstdint>

namespace smarticles::field {

/// The ray's parameters [t0, t1] inside the support of `primitive`.
struct RaySpan {
    double t0, t1;
    std::uint32_t primitive;
};

}  // namespace smarticles::field
