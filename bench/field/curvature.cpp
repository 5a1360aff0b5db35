// Curvature samples at points on the surface: the closed-form Hessian (one
// walk of the tape) against the numerical reference (central differences of
// the analytic gradient, seven walks), on the pear and a 150-sphere union.
//
//   bench_field --benchmark_filter=Curvature
//
// The points follow short walks along the surface (as tracers sample), so
// that consecutive samples share the evaluator's region cache.
// `evals_per_sample` is what the field's counter records per sample.

#include "field/evaluator.hpp"
#include "field/loader.hpp"
#include "tests/util/random_models.hpp"

#include <benchmark/benchmark.h>

#include <memory>
#include <random>

using namespace smarticles;

namespace {

constexpr std::size_t kSamples = 4096;

struct Scene {
    std::unique_ptr<field::Field> field;
    std::vector<glm::dvec3> points;
};

// Newton steps onto the iso-surface (SPEC's surface correction).
bool project(const field::Field& f, field::Evaluator& ev, glm::dvec3& p) {
    for (int k = 0; k < 30; ++k) {
        const field::Sample s = ev.sample(p);
        const double g2 = glm::dot(s.gradient, s.gradient);
        if (!(g2 > 1e-12)) return false;
        p -= (s.value - f.iso()) * s.gradient / g2;
        if (std::abs(s.value - f.iso()) < 1e-10) return true;
    }
    return false;
}

Scene make_scene(const field::Model& model) {
    Scene s;
    s.field = std::make_unique<field::Field>(model);
    field::Evaluator ev(*s.field);
    const field::Box box = s.field->bounds();
    const double step = 0.005 * box.diagonal();
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> n(0.0, 1.0);
    while (s.points.size() < kSamples) {
        glm::dvec3 p = box.lo + glm::dvec3{u(rng), u(rng), u(rng)} * box.extent();
        if (!project(*s.field, ev, p)) continue;
        for (int k = 0; k < 64 && s.points.size() < kSamples; ++k) {
            s.points.push_back(p);
            p += step * glm::normalize(glm::dvec3{n(rng), n(rng), n(rng)});
            if (!project(*s.field, ev, p)) break;
        }
    }
    return s;
}

Scene& pear() {
    static Scene s = make_scene(field::load_model_file(SMARTICLES_SOURCE_DIR "/models/pear.json").model);
    return s;
}

Scene& cluster150() {
    static Scene s = make_scene(test::sphere_cluster(150, 150, 6.0, 1.0));
    return s;
}

template <bool kClosedForm>
void run(benchmark::State& state, Scene& s) {
    field::Evaluator ev(*s.field);
    std::vector<field::Curvature> out(s.points.size());
    auto sample_all = [&] {
        if constexpr (kClosedForm) {
            ev.curvatures(s.points, out);
        } else {
            for (std::size_t i = 0; i < s.points.size(); ++i) out[i] = ev.curvature_numerical(s.points[i]);
        }
    };
    sample_all();  // warm-up: the regions are built
    const std::uint64_t before = ev.evaluations();
    for (auto _ : state) {
        sample_all();
        benchmark::DoNotOptimize(out.data());
    }
    const auto samples = static_cast<double>(state.iterations() * s.points.size());
    state.SetItemsProcessed(static_cast<std::int64_t>(samples));
    state.counters["ns_per_sample"] =
        benchmark::Counter(samples, benchmark::Counter::kIsRate | benchmark::Counter::kInvert, benchmark::Counter::kIs1000);
    state.counters["evals_per_sample"] = static_cast<double>(ev.evaluations() - before) / samples;
}

void BM_CurvatureClosedFormPear(benchmark::State& st) { run<true>(st, pear()); }
void BM_CurvatureNumericalPear(benchmark::State& st) { run<false>(st, pear()); }
void BM_CurvatureClosedFormCluster150(benchmark::State& st) { run<true>(st, cluster150()); }
void BM_CurvatureNumericalCluster150(benchmark::State& st) { run<false>(st, cluster150()); }

}  // namespace

BENCHMARK(BM_CurvatureClosedFormPear)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CurvatureNumericalPear)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CurvatureClosedFormCluster150)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CurvatureNumericalCluster150)->Unit(benchmark::kMicrosecond);
