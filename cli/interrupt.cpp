#include "cli/interrupt.hpp"

#include <signal.h>

#include <csignal>

namespace smarticles::cli {

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "a signal handler may only touch lock-free atomics");

struct sigaction g_previous_int, g_previous_term;

extern "C" void on_signal(int sig) {
    int none = 0;
    g_signal.compare_exchange_strong(none, sig, std::memory_order_relaxed);
    g_stop.store(true, std::memory_order_relaxed);
}

}  // namespace

InterruptScope::InterruptScope() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    // SA_RESETHAND: the next signal of this kind takes the default action
    // (the process ends at once); SA_RESTART: the writes of the outputs are
    // not cut short by the first one.
    sa.sa_flags = SA_RESETHAND | SA_RESTART;
    sigaction(SIGINT, &sa, &g_previous_int);
    sigaction(SIGTERM, &sa, &g_previous_term);
}

InterruptScope::~InterruptScope() {
    sigaction(SIGINT, &g_previous_int, nullptr);
    sigaction(SIGTERM, &g_previous_term, nullptr);
}

const std::atomic<bool>& InterruptScope::stop_flag() { return g_stop; }

int InterruptScope::signal_caught() { return g_signal.load(std::memory_order_relaxed); }

}  // namespace smarticles::cli
