// Many models rendered concurrently in one process: each run owns its
// blackboard and smarticles and reports only its own statistics. Every
// model is first run alone on one thread, then all at once, each on its own
// thread with an arena of two; the lines and the counts must be the same.
//
//   example_concurrent [out_dir]

#include <smarticles/smarticles.hpp>

#include <cstdio>
#include <string>
#include <thread>
#include <vector>

using smarticles::Node;

namespace {

// A chain of k spheres along x, joined by unions: k - 1 creases.
smarticles::Model chain(int k) {
    smarticles::ModelSpec spec;
    spec.name = "chain_" + std::to_string(k);
    std::vector<Node> spheres;
    for (int i = 0; i < k; ++i) spheres.push_back(Node::point({1.2 * i - 0.6 * (k - 1), 0.0, 0.0}, 2.0));
    spec.root = Node::union_(std::move(spheres));
    return smarticles::Model::build(spec);
}

bool same_lines(const smarticles::Result& a, const smarticles::Result& b) {
    if (a.lines.size() != b.lines.size()) return false;
    for (std::size_t i = 0; i < a.lines.size(); ++i) {
        const auto &la = a.lines[i], &lb = b.lines[i];
        if (la.kind != lb.kind || la.stage != lb.stage || la.closed != lb.closed || la.points.size() != lb.points.size())
            return false;
        for (std::size_t j = 0; j < la.points.size(); ++j)
            if (la.points[j].position != lb.points[j].position || la.points[j].visible != lb.points[j].visible)
                return false;
    }
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        std::vector<smarticles::Model> models;
        for (int k = 1; k <= 4; ++k) models.push_back(chain(k));

        std::vector<smarticles::Result> alone;
        for (const auto& m : models) {
            smarticles::RunOptions options;
            options.threads = 1;
            alone.push_back(m.run(options));
        }

        std::vector<smarticles::Result> together(models.size());
        std::vector<std::thread> threads;
        for (std::size_t i = 0; i < models.size(); ++i)
            threads.emplace_back([&, i] {
                smarticles::RunOptions options;
                options.threads = 2;
                together[i] = models[i].run(options);
            });
        for (auto& t : threads) t.join();

        int failures = 0;
        for (std::size_t i = 0; i < models.size(); ++i) {
            const auto &a = alone[i].stats, &t = together[i].stats;
            const bool same = same_lines(alone[i], together[i]) && a.field_evals == t.field_evals && a.steps == t.steps;
            failures += !same;
            std::printf("%s: %zu creases, %zu lines, %s alone and concurrently\n", models[i].name().c_str(),
                        together[i].count(smarticles::LineKind::crease), together[i].lines.size(),
                        same ? "the same lines and counts" : "DIFFERENT lines or counts");
            if (!same)
                std::printf("  field evaluations %llu vs %llu, steps %llu vs %llu\n",
                            static_cast<unsigned long long>(a.field_evals), static_cast<unsigned long long>(t.field_evals),
                            static_cast<unsigned long long>(a.steps), static_cast<unsigned long long>(t.steps));
            if (argc > 1)
                smarticles::write_svg(smarticles::make_drawing(together[i]),
                                      std::string(argv[1]) + "/" + models[i].name() + ".svg");
        }
        return failures == 0 ? 0 : 1;
    } catch (const smarticles::Error& e) {
        std::fprintf(stderr, "example_concurrent: %s\n", e.what());
        return 2;
    }
}
