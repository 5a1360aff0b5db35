#pragma once
// features.json (SPEC §5.1): the lines as data, in object space.

#include "engine/manager.hpp"

#include <string>

namespace smarticles::engine {

/// The document as text (2-space indented). Identical for the same inputs
/// apart from "stats".
std::string features_json(const field::Model& model, const RunResult& result);

/// Writes it; @throw std::runtime_error naming the path on failure.
void write_features_json(const std::string& path, const field::Model& model, const RunResult& result);

}  // namespace smarticles::engine
