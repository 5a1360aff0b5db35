#pragma once
// Reading models (SPEC §2) from JSON with precise errors: every problem names
// the JSON path and what was expected, e.g.
//   root.children[3].radius: expected a positive number, got -1

#include "field/model.hpp"

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles::field {

/// @brief Explicit limits on what a model file may hold.
struct LoadLimits {
    std::size_t max_depth = 256;                 ///< nesting depth of the BlobTree
    std::size_t max_nodes = 1'000'000;           ///< nodes in the BlobTree
    std::size_t max_file_bytes = 256u << 20;     ///< size of the file
};

/// @brief A model that cannot be read; what() is one line, starting with the
/// JSON path when there is one.
class ModelError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct LoadResult {
    Model model;
    std::vector<std::string> warnings;  ///< unknown keys and other oddities, one line each
};

/// @brief Parses a model from JSON text.
/// @param text the JSON document
/// @param default_name the model's name when the document has none
/// @throw ModelError naming the JSON path and what was expected
LoadResult parse_model(std::string_view text, const LoadLimits& limits = {},
                       std::string default_name = "model");

/// @brief Reads and parses a model file (the name defaults to the file's stem).
/// @throw ModelError when the file cannot be read or is not a valid model
LoadResult load_model_file(const std::string& path, const LoadLimits& limits = {});

/// Bounds of every node of a tree whose children precede their parents:
/// primitive supports, combined through operators and mapped through warps.
std::vector<Box> node_bounds(const BlobTree& tree);

}  // namespace smarticles::field
