#pragma once
// SIGINT and SIGTERM. During a render (InterruptScope) the first one asks
// the engine to stop (EngineOptions::stop), so that the run returns what it
// traced and the CLI writes it, marked partial, before it exits with 128 +
// the signal's number (130, 143). A second one (of either kind) ends the
// process at once, as the signal's default action does, but first removes
// the temporary files of the outputs being written (TemporaryFiles), so that
// the previous files stay as they were and nothing is left beside them.
// While outputs are written outside a render (CleanupScope: `mesh`, and the
// checks of the output paths before a render) the first signal does that.
//
// The handler only touches lock-free atomics, a fixed table of paths and
// async-signal-safe calls (unlink, sigaction, raise).

#include <atomic>
#include <cstddef>
#include <string>

namespace smarticles::cli {

/// Installs the handlers (sigaction) for SIGINT and SIGTERM for the lifetime
/// of this object, and restores the previous ones after it.
class InterruptScope {
public:
    InterruptScope();
    ~InterruptScope();
    InterruptScope(const InterruptScope&) = delete;
    InterruptScope& operator=(const InterruptScope&) = delete;

    /// Set by the first SIGINT or SIGTERM; the engine polls it.
    [[nodiscard]] static const std::atomic<bool>& stop_flag();
    /// The first signal caught (SIGINT or SIGTERM), or 0.
    [[nodiscard]] static int signal_caught();
};

/// While one lives (and no InterruptScope does), SIGINT and SIGTERM remove
/// the temporary files and end the process as their default action would.
/// Scopes nest.
class CleanupScope {
public:
    CleanupScope();
    ~CleanupScope();
    CleanupScope(const CleanupScope&) = delete;
    CleanupScope& operator=(const CleanupScope&) = delete;
};

/// The temporary files a signal that ends the process removes first: a
/// fixed table, since the handler may not allocate. A path is added before
/// its file is created and dropped once the file was removed or renamed, so
/// that no moment leaves a file unlisted. All calls from one thread at a time
/// (the handler may run on any thread).
class TemporaryFiles {
public:
    static constexpr std::size_t kCapacity = 32;
    static constexpr std::size_t kMaxPath = 4096;  ///< with the terminating NUL (Linux's PATH_MAX)

    /// Lists a path; returns its entry, or -1 when the table is full or the
    /// path too long (the file is then not removed by a signal).
    static int add(const std::string& path);
    /// Drops an entry of add() (-1: nothing).
    static void drop(int entry);
    /// Unlinks every listed file; async-signal-safe. The handler calls it.
    static void remove_all() noexcept;
    /// Entries in use (for tests).
    [[nodiscard]] static std::size_t size();
};

}  // namespace smarticles::cli
