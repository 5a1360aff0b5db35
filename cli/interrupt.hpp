#pragma once
// SIGINT and SIGTERM during a render: the first one asks the engine to stop
// (EngineOptions::stop), so that the run returns what it traced and the CLI
// writes it, marked partial, before it exits with 128 + the signal's number
// (130, 143). A second signal of the same kind ends the process at once: the
// handler is installed with SA_RESETHAND, so the second one meets the
// default action.
//
// The handler only stores to lock-free atomics (async-signal-safe).

#include <atomic>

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

}  // namespace smarticles::cli
