#pragma once
// What the CLI says on stderr: log lines ("smarticles: warning: ..."), the
// progress bar, and the colours of both.
//
// Colours only on a terminal and only without NO_COLOR (https://no-color.org:
// set and not empty). Every line goes through one Terminal, which clears the
// progress bar before it writes and draws the bar again after, so that a
// message never lands on the bar. Bytes that are not printable UTF-8 (control
// characters, invalid sequences, e.g. from a model file) are printed escaped
// as \xNN.
//
// Threads: log lines may come from any thread (spdlog's default logger);
// the bar from the engine's manager thread. One mutex orders them.

#include <mutex>
#include <string>
#include <string_view>

namespace smarticles::cli {

/// The stderr of the process: log lines and the progress bar.
class Terminal {
public:
    /// The one terminal of the process.
    static Terminal& instance();

    /// Installs the spdlog default logger that writes through this terminal
    /// ("smarticles: ", "warning: " and "error: " prefixes) at level info.
    void set_up_logging();
    /// -q: warnings and errors only; -v: debug lines too.
    void set_verbosity(bool quiet, bool verbose);
    [[nodiscard]] bool quiet() const { return quiet_; }
    [[nodiscard]] bool colour() const { return colour_; }

    /// Writes one log line (level: spdlog's); thread-safe.
    void write_line(int level, std::string_view message);

    /// Shows the progress bar at `fraction` (clamped so that it only moves
    /// forward) with the stage's name; nothing unless stderr is a terminal
    /// and the verbosity is not quiet. Draws only when what it shows changes.
    void progress(double fraction, std::string_view stage);
    /// Erases the bar (before the summary) and forgets it.
    void end_progress();

    /// Escapes what is not printable UTF-8 as \xNN (and tabs, newlines).
    static std::string printable(std::string_view text);

private:
    Terminal();
    void draw_bar_locked();
    void clear_bar_locked();

    std::mutex mutex_;
    bool is_tty_ = false;
    bool colour_ = false;
    bool quiet_ = false;
    bool bar_shown_ = false;  ///< the bar is on the screen now
    bool bar_active_ = false; ///< a run is in progress (draw the bar again after a line)
    double fraction_ = 0.0;
    int percent_ = -1;
    int cells_ = -1;
    std::string stage_;
};

}  // namespace smarticles::cli
