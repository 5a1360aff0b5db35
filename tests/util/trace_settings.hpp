#pragma once
// Tracing settings for the tracer tests: a step of half a voxel of the
// board and the loop and traced-line criteria that follow from it.

#include "agents/tracing.hpp"
#include "blackboard/blackboard.hpp"
#include "field/field.hpp"

namespace smarticles::test {

inline agents::TraceSettings trace_settings(const field::Field& f, const blackboard::Blackboard& board) {
    agents::TraceSettings ts;
    ts.step = 0.5 * board.voxel_size();
    ts.precision = 1e-7;
    ts.criteria.loop_radius = 1.5 * ts.step;
    ts.criteria.min_loop_length = 4.0 * ts.step;
    ts.criteria.traced_radius = 0.5 * ts.step;
    ts.criteria.bounds = f.support();
    return ts;
}

}  // namespace smarticles::test
