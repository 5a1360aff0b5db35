#pragma once
// The smarticles::Error a call throws; the test fails when it throws none.

#include <smarticles/smarticles.hpp>

#include <catch2/catch.hpp>

namespace smarticles::test {

template <class F>
Error error_of(F&& f) {
    try {
        f();
    } catch (const Error& e) {
        return e;
    }
    FAIL("no smarticles::Error thrown");
    return Error(Error::Kind::options, "");
}

}  // namespace smarticles::test
