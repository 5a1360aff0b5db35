#pragma once
/// @file
/// @brief The lines as data: the `smarticles-features/1` document
/// (docs/features-format.md, schema docs/schema/features.schema.json).

#include <smarticles/result.hpp>

#include <string>

namespace smarticles {

/// @brief The features document of a result, as JSON text (2-space
/// indented). Identical for identical results apart from "stats".
std::string features_json(const Result& result);

/// @brief Writes the features document.
/// @throw Error (Kind::io) naming the path when it cannot be written
void write_features_json(const Result& result, const std::string& path);

}  // namespace smarticles
