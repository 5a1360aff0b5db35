#pragma once
/// @file
/// @brief The one exception type the public API throws.

#include <stdexcept>
#include <string>

namespace smarticles {

/// @brief Every failure of the public API: a model that cannot be read or
/// built, run options out of range, a file that cannot be written.
///
/// what() is one line for a person, made of the file (when there is one),
/// the JSON path (when there is one) and the message, joined by ": ", e.g.
/// `bad.json: root.children[3].radius: expected a positive number, got -1`.
/// The parts are also available on their own, for a host that shows them in
/// its own way: json_path(), message(), and for a value of the wrong kind or
/// out of range expected() and got() (`a positive number`, `-1`). Exceptions thrown by the caller's own callbacks are not
/// wrapped: they leave Model::run() as they were thrown.
class Error : public std::runtime_error {
public:
    /// @brief What failed.
    enum class Kind {
        model,    ///< the model: JSON syntax, a key's value, a limit, a tree without a surface
        options,  ///< a run or drawing option out of range
        io,       ///< a file that cannot be read or written
    };

    /// @brief An error of the given kind.
    /// @param kind what failed
    /// @param message what was expected and what was found
    /// @param json_path where in the model document, or empty
    /// @param file the file concerned, or empty
    /// @param expected what was expected at `json_path`, or empty
    /// @param got what was found there instead, or empty
    Error(Kind kind, std::string message, std::string json_path = {}, std::string file = {},
          std::string expected = {}, std::string got = {});

    /// @brief What failed.
    [[nodiscard]] Kind kind() const noexcept { return kind_; }
    /// @brief The message alone, without file and JSON path.
    [[nodiscard]] const std::string& message() const noexcept { return message_; }
    /// @brief The JSON path of the offending value (`root.children[3].radius`,
    /// `camera.fov_deg`, `lights[0]`), empty when the error has no place in
    /// the document (a syntax error names line and column in the message).
    [[nodiscard]] const std::string& json_path() const noexcept { return json_path_; }
    /// @brief The file concerned, empty when none (a model parsed from text).
    [[nodiscard]] const std::string& file() const noexcept { return file_; }
    /// @brief What the value at json_path() should have been, as the message
    /// words it (`a positive number`), empty when the message states no
    /// expectation (a syntax error, a limit, an unreadable file).
    [[nodiscard]] const std::string& expected() const noexcept { return expected_; }
    /// @brief What was found there instead, as the message shows it (`-1`,
    /// `"abc"`; long values cut with "..."), empty when the message names none.
    [[nodiscard]] const std::string& got() const noexcept { return got_; }

private:
    Kind kind_;
    std::string message_;
    std::string json_path_;
    std::string file_;
    std::string expected_;
    std::string got_;
};

}  // namespace smarticles
