#pragma once
// Reading models (SPEC §2) from JSON with precise errors: every problem names
// the JSON path and what was expected, e.g.
//   root.children[3].radius: expected a positive number, got -1
//
// Reading costs time and memory linear in the file, whatever its nesting:
// the JSON is parsed without recursion (nlohmann's SAX parser into a
// document built here), the tree is read with an explicit stack, and the
// paths kept for messages are shortened as they are built. Bytes from the
// file are escaped in every message and warning (see printable()).

#include "field/model.hpp"

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles::field {

/// @brief Explicit limits on what a model file may hold. Any value is
/// accepted: limits beyond what the loader can represent are clamped (the
/// node count to 2³² − 1, the depth to what fits the JSON depth count).
struct LoadLimits {
    std::size_t max_depth = 256;                 ///< nesting depth of the BlobTree
    std::size_t max_nodes = 1'000'000;           ///< nodes in the BlobTree
    std::size_t max_file_bytes = 256u << 20;     ///< size of the file
};

/// @brief A model that cannot be read; what() is one line, starting with the
/// JSON path when there is one, with the file's bytes escaped. The parts of
/// that line are kept on their own too, escaped the same way, for hosts that
/// show them apart (the public smarticles::Error).
class ModelError : public std::runtime_error {
public:
    /// An error with no place in the document (a syntax error, an unreadable file).
    explicit ModelError(const std::string& message);
    /// An error at `json_path` (empty: none), what() being "json_path: message";
    /// `expected` and `got` repeat the message's "expected E, got G" parts
    /// (empty when the message has none).
    ModelError(const std::string& json_path, const std::string& message, const std::string& expected,
               const std::string& got = {});

    /// The JSON path of the offending value (shortened with "..." when long), or empty.
    [[nodiscard]] const std::string& json_path() const noexcept { return json_path_; }
    /// what() without the JSON path.
    [[nodiscard]] const std::string& message() const noexcept { return message_; }
    /// What was expected there ("a positive number"), or empty.
    [[nodiscard]] const std::string& expected() const noexcept { return expected_; }
    /// What was found instead ("-1"), or empty.
    [[nodiscard]] const std::string& got() const noexcept { return got_; }

private:
    std::string json_path_, message_, expected_, got_;
};

struct LoadResult {
    Model model;
    /// Unknown keys and numbers whose effect is questionable (what would
    /// happen), one line each, escaped like errors.
    std::vector<std::string> warnings;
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
/// With iso > 0, of where each node's field may reach iso: each primitive's
/// support shrunk to where its kernel reaches iso, unions, intersections and
/// differences as before, blends and Ricci blends their supports (a sum
/// reaches iso where no operand does).
std::vector<Box> node_bounds(const BlobTree& tree, double iso = 0.0);

/// @brief Text made safe for a terminal and a log line: valid UTF-8 is kept,
/// except control characters (C0, DEL, C1), which become \\xNN (\\u00NN for
/// C1); bytes that are not valid UTF-8 become \\xNN.
std::string printable(std::string_view text);

}  // namespace smarticles::field
