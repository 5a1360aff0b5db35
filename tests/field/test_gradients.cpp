// Analytic gradients against central differences for every node type,
// warps included.

#include "field/evaluator.hpp"
#include "tests/util/random_models.hpp"

#include <catch2/catch.hpp>

#include <random>

using namespace smarticles;

TEST_CASE("Evaluator::evaluate gradient matches central differences") {
    for (auto& [name, model] : test::node_type_models()) {
        SECTION(name) {
            const field::Field f(model);
            field::Evaluator ev(f, field::Restriction::full);
            const field::Box box = f.support();
            std::mt19937 rng(42);
            std::uniform_real_distribution<double> u(0.0, 1.0);
            const double h = 1e-6 * box.diagonal();
            int tested = 0, kinks = 0;
            for (int i = 0; tested < 400 && i < 20000; ++i) {
                const glm::dvec3 p = box.lo + glm::dvec3{u(rng), u(rng), u(rng)} * box.extent();
                const field::Sample s = ev.sample(p);
                if (std::abs(s.value) < 1e-3) continue;  // outside every support: 0 and 0
                glm::dvec3 fd;
                bool kink = false;
                for (int j = 0; j < 3; ++j) {
                    glm::dvec3 a = p, b = p;
                    a[j] += h;
                    b[j] -= h;
                    const double fa = ev.value(a), fb = ev.value(b);
                    fd[j] = (fa - fb) / (2.0 * h);
                    // A crease between p - h and p + h shows as a second
                    // difference of order h instead of h².
                    kink = kink || std::abs(fa - 2.0 * s.value + fb) > 1e-8;
                }
                if (kink) {
                    ++kinks;
                    continue;
                }
                ++tested;
                CAPTURE(name, p.x, p.y, p.z, s.gradient.x, s.gradient.y, s.gradient.z, fd.x, fd.y, fd.z);
                REQUIRE(glm::length(s.gradient - fd) <= 1e-5 * (1.0 + glm::length(fd)));
            }
            CAPTURE(name, tested, kinks);
            CHECK(tested == 400);
            CHECK(kinks < tested / 10);
        }
    }
}
