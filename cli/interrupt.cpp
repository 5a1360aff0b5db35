#include "cli/interrupt.hpp"

#include <signal.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <cstring>

namespace smarticles::cli {

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
/// An InterruptScope lives: the first signal only asks the run to stop.
std::atomic<bool> g_graceful{false};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "a signal handler may only touch lock-free atomics");

// The table of temporary files. An entry's state says who may touch its
// path: free, being written or cleared by its owner, listed, or taken by the
// handler (which then unlinks it; the owner leaves it alone, the process is
// ending).
enum State : int { kFree, kBusy, kListed, kRemoving };
struct Entry {
    std::atomic<int> state{kFree};
    char path[TemporaryFiles::kMaxPath];
};
std::array<Entry, TemporaryFiles::kCapacity> g_entries;

// The scopes that installed the handler, and what was there before them
// (only the thread that creates scopes touches these).
int g_scopes = 0;
struct sigaction g_previous_int, g_previous_term;

extern "C" void on_signal(int sig) {
    if (g_graceful.load(std::memory_order_relaxed) && !g_stop.exchange(true, std::memory_order_relaxed)) {
        int none = 0;
        g_signal.compare_exchange_strong(none, sig, std::memory_order_relaxed);
        return;
    }
    // A second signal, or one while outputs are written outside a run: the
    // temporary files go, then the signal's default action ends the process
    // (delivered when this handler returns, the signal being blocked in it).
    TemporaryFiles::remove_all();
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(sig, &dfl, nullptr);
    raise(sig);
}

void install() {
    if (g_scopes++ > 0) return;
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    // SA_RESTART: the writes of the outputs are not cut short by the first one.
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, &g_previous_int);
    sigaction(SIGTERM, &sa, &g_previous_term);
}

void uninstall() {
    if (--g_scopes > 0) return;
    sigaction(SIGINT, &g_previous_int, nullptr);
    sigaction(SIGTERM, &g_previous_term, nullptr);
}

}  // namespace

InterruptScope::InterruptScope() {
    install();
    g_graceful.store(true, std::memory_order_relaxed);
}

InterruptScope::~InterruptScope() {
    g_graceful.store(false, std::memory_order_relaxed);
    uninstall();
}

const std::atomic<bool>& InterruptScope::stop_flag() { return g_stop; }

int InterruptScope::signal_caught() { return g_signal.load(std::memory_order_relaxed); }

CleanupScope::CleanupScope() { install(); }

CleanupScope::~CleanupScope() { uninstall(); }

int TemporaryFiles::add(const std::string& path) {
    if (path.size() >= kMaxPath) return -1;
    for (std::size_t i = 0; i < kCapacity; ++i) {
        int expected = kFree;
        if (!g_entries[i].state.compare_exchange_strong(expected, kBusy, std::memory_order_acquire)) continue;
        std::memcpy(g_entries[i].path, path.c_str(), path.size() + 1);
        g_entries[i].state.store(kListed, std::memory_order_release);
        return static_cast<int>(i);
    }
    return -1;
}

void TemporaryFiles::drop(int entry) {
    if (entry < 0 || static_cast<std::size_t>(entry) >= kCapacity) return;
    int expected = kListed;
    if (g_entries[entry].state.compare_exchange_strong(expected, kBusy, std::memory_order_acquire))
        g_entries[entry].state.store(kFree, std::memory_order_release);
}

void TemporaryFiles::remove_all() noexcept {
    for (Entry& e : g_entries) {
        int expected = kListed;
        if (e.state.compare_exchange_strong(expected, kRemoving, std::memory_order_acquire)) ::unlink(e.path);
    }
}

std::size_t TemporaryFiles::size() {
    std::size_t n = 0;
    for (const Entry& e : g_entries) n += e.state.load(std::memory_order_relaxed) != kFree;
    return n;
}

}  // namespace smarticles::cli
