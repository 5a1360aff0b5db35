#pragma once
// features.json (SPEC §5.1): the lines as data, in object space.

#include "engine/manager.hpp"

#include <ostream>
#include <string>

namespace smarticles::engine {

/// The document as text (2-space indented). Identical for the same inputs
/// apart from "stats". Top-level "partial" is RunResult::partial: true when a
/// budget, the host's stop flag or a callback stopped the run.
std::string features_json(const field::Model& model, const RunResult& result);

/// Writes features_json() to a stream; @throw std::runtime_error when it fails.
void write_features_json(std::ostream& out, const field::Model& model, const RunResult& result);

/// Writes it to a file, flushed and closed before it returns;
/// @throw std::runtime_error naming the path on failure.
void write_features_json(const std::string& path, const field::Model& model, const RunResult& result);

}  // namespace smarticles::engine
