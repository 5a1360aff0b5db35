// Stopping runs: a host that has seen enough (the line callback returns
// false), a budget of field evaluations, a time limit, and the stop flag
// set from another thread. A stopped run returns what it traced until then,
// with visibility, marked partial with the reason, having done less work
// (a stop ends the run after the batch of tasks it is in).
//
//   example_cancel

#include <smarticles/smarticles.hpp>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

using smarticles::Node;

namespace {

int failures = 0;

void expect(bool ok, const char* what) {
    if (!ok) {
        ++failures;
        std::printf("  FAILED: %s\n", what);
    }
}

std::size_t traced(const smarticles::Result& r) {
    std::size_t n = 0;
    for (const smarticles::Line& l : r.lines) n += l.stage == smarticles::Stage::traced;
    return n;
}

void report(const char* what, const smarticles::Result& r) {
    std::printf("%s: %s%s%s, %zu traced lines, %llu field evaluations\n", what, r.partial ? "partial (" : "complete",
                r.stop_reason.c_str(), r.partial ? ")" : "", traced(r),
                static_cast<unsigned long long>(r.stats.field_evals));
}

}  // namespace

int main() {
    try {
        // A chain of three spheres: two creases and several silhouette arcs.
        smarticles::ModelSpec spec;
        spec.name = "chain";
        spec.root = Node::union_({Node::point({-1.2, 0, 0}, 2.0), Node::point({0, 0, 0}, 2.0),
                                  Node::point({1.2, 0, 0}, 2.0)});
        const smarticles::Model model = smarticles::Model::build(spec);
        smarticles::RunOptions base;
        base.threads = 2;

        const smarticles::Result full = model.run(base);
        report("full run", full);
        expect(!full.partial && full.stop_reason.empty() && traced(full) >= 3, "a complete run with lines");

        // The host has seen enough after the first traced line.
        smarticles::RunOptions first = base;
        int events = 0;
        first.on_line = [&](const smarticles::Line& l) {
            ++events;
            return !(l.stage == smarticles::Stage::traced && l.points.size() >= 2);
        };
        const smarticles::Result one = model.run(first);
        report("stopped by the line callback", one);
        std::printf("  line callback called %d time(s)\n", events);
        expect(one.partial && one.stop_reason == "stopped", "partial, stopped");
        expect(events == 1 && traced(one) >= 1, "one event, and the lines traced until then");
        expect(one.stats.field_evals < full.stats.field_evals, "less work than the full run");

        // A budget of a quarter of the full run's field evaluations.
        smarticles::RunOptions budget = base;
        budget.max_evals = full.stats.field_evals / 4;
        const smarticles::Result cheap = model.run(budget);
        report("stopped by max_evals", cheap);
        expect(cheap.partial && cheap.stop_reason == "max_evals", "partial, max_evals");
        expect(cheap.stats.field_evals >= budget.max_evals && cheap.stats.field_evals < full.stats.field_evals,
               "at least the budget and less than the full run");

        // A time limit shorter than any run.
        smarticles::RunOptions quick = base;
        quick.time_limit = 1e-9;
        const smarticles::Result late = model.run(quick);
        report("stopped by time_limit", late);
        expect(late.partial && late.stop_reason == "time_limit", "partial, time_limit");

        // The stop flag, set by another thread once the run is tracing. The
        // progress callback waits until the flag is set, so that the run
        // sees it at its next check.
        std::atomic<bool> stop{false};
        std::mutex m;
        std::condition_variable cv;
        bool tracing = false;
        std::thread host([&] {
            std::unique_lock lock(m);
            cv.wait(lock, [&] { return tracing; });
            stop = true;
            cv.notify_all();
        });
        smarticles::RunOptions flagged = base;
        flagged.stop = &stop;
        flagged.on_progress = [&](const smarticles::Progress& p) {
            if (p.stage == "tracing" && !stop) {
                std::unique_lock lock(m);
                tracing = true;
                cv.notify_all();
                cv.wait(lock, [&] { return stop.load(); });
            }
            return true;
        };
        const smarticles::Result flag = model.run(flagged);
        host.join();
        report("stopped by the flag", flag);
        expect(flag.partial && flag.stop_reason == "stopped", "partial, stopped");
        expect(flag.stats.field_evals < full.stats.field_evals, "less work than the full run");

        std::printf("%s\n", failures == 0 ? "all stops behaved" : "some stops misbehaved");
        return failures == 0 ? 0 : 1;
    } catch (const smarticles::Error& e) {
        std::fprintf(stderr, "example_cancel: %s\n", e.what());
        return 2;
    }
}
