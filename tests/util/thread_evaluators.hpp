#pragma once
// One evaluator per thread for a field, for library calls that take
// `std::function<field::Evaluator&()>` and run on the TBB pool.

#include "field/evaluator.hpp"

#include <tbb/enumerable_thread_specific.h>

#include <memory>

namespace smarticles::test {

class ThreadEvaluators {
public:
    explicit ThreadEvaluators(const field::Field& f) : field_(f) {}
    field::Evaluator& operator()() {
        auto& e = evaluators_.local();
        if (!e) e = std::make_unique<field::Evaluator>(field_);
        return *e;
    }

private:
    const field::Field& field_;
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators_;
};

}  // namespace smarticles::test
