// Deliberate data race inside a tbb::parallel_for body: two tasks increment a
// plain int. Under ThreadSanitizer (halt_on_error=1) the program is stopped
// with a report and a non-zero status; ctest expects that failure (WILL_FAIL),
// so this test fails exactly when TSan does not see a race in task bodies.
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cstdio>

#if defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define SMARTICLES_TSAN 1
#endif
#endif
#if defined(__SANITIZE_THREAD__)
#define SMARTICLES_TSAN 1
#endif

namespace {
int counter = 0;  // plain int: the race
}

int main() {
#ifndef SMARTICLES_TSAN
  std::puts("tsan_canary: built without -fsanitize=thread");
  return 0;  // reads as a failure under WILL_FAIL
#else
  // Two threads even on a single-core machine.
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, 2);
  tbb::task_arena arena(2);
  // Each task waits (bounded) until the other has started, then increments,
  // so the two increments run on different threads at the same time. The
  // wait uses relaxed atomics, which order nothing, so the increments stay
  // unsynchronised. (The increment comes after the wait on purpose: TSan
  // misses a race in a fair share of runs when the first racing access is
  // made right as a new worker thread starts its first task.)
  std::atomic<int> started{0};
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, 2, 1),
        [&](const tbb::blocked_range<int>&) {
          started.fetch_add(1, std::memory_order_relaxed);
          const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
          while (started.load(std::memory_order_relaxed) < 2 &&
                 std::chrono::steady_clock::now() < deadline) {
          }
          ++counter;
        },
        tbb::simple_partitioner());
  });
  std::printf("tsan_canary: no race reported (counter = %d, tasks met: %s)\n", counter,
              started.load() == 2 ? "yes" : "no");
  return 0;  // reads as a failure under WILL_FAIL
#endif
}
