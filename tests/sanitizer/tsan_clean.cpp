// Correct use of tbb::parallel_for, tbb::parallel_reduce and
// tbb::concurrent_hash_map. Under ThreadSanitizer (halt_on_error=1) it must
// finish with no report: any report here is a false positive, which is what an
// uninstrumented oneTBB produces. It also checks that the oneTBB loaded at run
// time is the one the test was linked against.
#include <tbb/blocked_range.h>
#include <tbb/concurrent_hash_map.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits.h>
#include <string>
#include <vector>

namespace {

int failures = 0;

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "tsan_clean: FAILED: %s\n", what);
    ++failures;
  }
}

std::string real_path(const char* path) {
  char buf[PATH_MAX];
  return realpath(path, buf) ? std::string(buf) : std::string(path);
}

// The shared object that defines a function exported by libtbb.
void check_loaded_tbb() {
#ifdef SMARTICLES_TBB_LIBRARY
  Dl_info info{};
  const auto* fn = reinterpret_cast<const void*>(&tbb::detail::r1::max_concurrency);
  if (dladdr(fn, &info) == 0 || info.dli_fname == nullptr) {
    check(false, "dladdr found no library for tbb::detail::r1::max_concurrency");
    return;
  }
  const std::string loaded = real_path(info.dli_fname);
  const std::string linked = real_path(SMARTICLES_TBB_LIBRARY);
  std::printf("tsan_clean: oneTBB loaded from %s\n", loaded.c_str());
  check(loaded == linked, "the loaded oneTBB is not the one the test was linked against");
#endif
}

}  // namespace

int main() {
  check_loaded_tbb();

  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, 2);
  tbb::task_arena arena(2);
  arena.execute([&] {
    constexpr std::size_t n = 1 << 16;

    // parallel_for: disjoint writes, read after the join.
    std::vector<long> values(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          values[i] = static_cast<long>(i % 97);
                        }
                      });
    long expected = 0;
    for (std::size_t i = 0; i < n; ++i) expected += static_cast<long>(i % 97);

    // parallel_reduce over the values written above.
    const long sum = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, 256), 0L,
        [&](const tbb::blocked_range<std::size_t>& r, long acc) {
          for (std::size_t i = r.begin(); i != r.end(); ++i) acc += values[i];
          return acc;
        },
        std::plus<long>());
    check(sum == expected, "parallel_reduce sum");

    // concurrent_hash_map: concurrent inserts and updates under accessors.
    constexpr int keys = 512;
    constexpr int rounds = 16;
    tbb::concurrent_hash_map<int, long> counts;
    tbb::parallel_for(tbb::blocked_range<int>(0, keys * rounds, 64),
                      [&](const tbb::blocked_range<int>& r) {
                        for (int i = r.begin(); i != r.end(); ++i) {
                          tbb::concurrent_hash_map<int, long>::accessor a;
                          counts.insert(a, i % keys);
                          a->second += 1;
                        }
                      });
    check(counts.size() == static_cast<std::size_t>(keys), "concurrent_hash_map size");
    long total = 0;
    for (int k = 0; k < keys; ++k) {
      tbb::concurrent_hash_map<int, long>::const_accessor a;
      check(counts.find(a, k), "concurrent_hash_map key present");
      if (!a.empty()) {
        check(a->second == rounds, "concurrent_hash_map count");
        total += a->second;
      }
    }
    check(total == static_cast<long>(keys) * rounds, "concurrent_hash_map total");
  });

  if (failures == 0) std::puts("tsan_clean: ok");
  return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
