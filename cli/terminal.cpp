#include "cli/terminal.hpp"

#include <fmt/format.h>
#include <spdlog/sinks/sink.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>

namespace smarticles::cli {

namespace {

constexpr std::string_view kClearLine = "\r\033[K";
constexpr int kBarCells = 30;

// One write(2) per piece of text: stderr is unbuffered, and a line written
// in one call is not torn by another process writing to the same terminal.
void put(std::string_view s) {
    while (!s.empty()) {
        const ssize_t n = ::write(STDERR_FILENO, s.data(), s.size());
        if (n <= 0) return;  // nowhere left to complain to
        s.remove_prefix(static_cast<std::size_t>(n));
    }
}

// Length of the valid, printable UTF-8 sequence at the start of s, or 0.
std::size_t printable_sequence(std::string_view s) {
    const auto b = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
    const unsigned char c = b(0);
    if (c >= 0x20 && c < 0x7f) return 1;
    std::size_t n = 0;
    char32_t cp = 0, min = 0;
    if (c >= 0xc2 && c <= 0xdf) n = 2, cp = c & 0x1f, min = 0x80;
    else if (c >= 0xe0 && c <= 0xef) n = 3, cp = c & 0x0f, min = 0x800;
    else if (c >= 0xf0 && c <= 0xf4) n = 4, cp = c & 0x07, min = 0x10000;
    else return 0;
    if (s.size() < n) return 0;
    for (std::size_t i = 1; i < n; ++i) {
        if ((b(i) & 0xc0) != 0x80) return 0;
        cp = (cp << 6) | (b(i) & 0x3f);
    }
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return 0;
    if (cp >= 0x80 && cp <= 0x9f) return 0;  // C1 controls (CSI and friends)
    return n;
}

// The spdlog sink of the default logger: every line through the Terminal.
class TerminalSink final : public spdlog::sinks::sink {
public:
    void log(const spdlog::details::log_msg& msg) override {
        Terminal::instance().write_line(static_cast<int>(msg.level),
                                        std::string_view(msg.payload.data(), msg.payload.size()));
    }
    void flush() override {}
    void set_pattern(const std::string&) override {}
    void set_formatter(std::unique_ptr<spdlog::formatter>) override {}
};

}  // namespace

Terminal& Terminal::instance() {
    static Terminal terminal;
    return terminal;
}

Terminal::Terminal() {
    is_tty_ = ::isatty(STDERR_FILENO) == 1;
    const char* no_colour = std::getenv("NO_COLOR");
    colour_ = is_tty_ && (no_colour == nullptr || *no_colour == '\0');
}

void Terminal::set_up_logging() {
    auto logger = std::make_shared<spdlog::logger>("smarticles", std::make_shared<TerminalSink>());
    spdlog::set_default_logger(logger);
    spdlog::set_level(spdlog::level::info);
}

void Terminal::set_verbosity(bool quiet, bool verbose) {
    quiet_ = quiet && !verbose;
    spdlog::set_level(verbose ? spdlog::level::debug : quiet ? spdlog::level::warn : spdlog::level::info);
}

std::string Terminal::printable(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    while (!text.empty()) {
        const std::size_t n = printable_sequence(text);
        if (n == 0) {
            out += fmt::format("\\x{:02x}", static_cast<unsigned char>(text[0]));
            text.remove_prefix(1);
        } else {
            out.append(text.substr(0, n));
            text.remove_prefix(n);
        }
    }
    return out;
}

void Terminal::write_line(int level, std::string_view message) {
    std::string line = "smarticles: ";
    const auto lvl = static_cast<spdlog::level::level_enum>(level);
    if (lvl >= spdlog::level::err) line += colour_ ? "\033[1;31merror:\033[0m " : "error: ";
    else if (lvl == spdlog::level::warn) line += colour_ ? "\033[1;35mwarning:\033[0m " : "warning: ";
    line += printable(message);
    line += '\n';
    const std::lock_guard lock(mutex_);
    clear_bar_locked();
    put(line);
    if (bar_active_) draw_bar_locked();
}

void Terminal::progress(double fraction, std::string_view stage) {
    if (!is_tty_ || quiet_) return;
    const std::lock_guard lock(mutex_);
    bar_active_ = true;
    if (std::isfinite(fraction)) fraction_ = std::clamp(std::max(fraction_, fraction), 0.0, 1.0);
    const int percent = static_cast<int>(std::floor(100.0 * fraction_));
    const int cells = static_cast<int>(std::floor(kBarCells * fraction_));
    if (percent == percent_ && cells == cells_ && stage == stage_ && bar_shown_) return;
    percent_ = percent;
    cells_ = cells;
    stage_ = stage;
    draw_bar_locked();
}

void Terminal::end_progress() {
    const std::lock_guard lock(mutex_);
    clear_bar_locked();
    bar_active_ = false;
    fraction_ = 0.0;
    percent_ = cells_ = -1;
    stage_.clear();
}

void Terminal::draw_bar_locked() {
    put(fmt::format("{}[{}{}] {:3d}% {}", kClearLine, std::string(static_cast<std::size_t>(cells_), '#'),
                    std::string(static_cast<std::size_t>(kBarCells - cells_), ' '), percent_, printable(stage_)));
    bar_shown_ = true;
}

void Terminal::clear_bar_locked() {
    if (!bar_shown_) return;
    put(kClearLine);
    bar_shown_ = false;
}

}  // namespace smarticles::cli
