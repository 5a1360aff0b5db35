// libFuzzer harness for the model loader: any bytes either load as a model
// that compiles into a Field, or fail with one ModelError line that holds no
// raw control byte; never a crash, a hang, a sanitizer report or another
// exception.

#include "field/field.hpp"
#include "field/loader.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace {

void check_line(const char* what, const std::string& text) {
    for (const char c : text) {
        if (c == '\n' || (static_cast<unsigned char>(c) < 0x20) || c == 0x7f) {
            std::fprintf(stderr, "%s with a raw control byte: %s\n", what, text.c_str());
            std::abort();
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace smarticles::field;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    LoadLimits limits;
    limits.max_nodes = 4096;
    LoadResult loaded;
    try {
        loaded = parse_model(text, limits);
    } catch (const ModelError& e) {
        check_line("ModelError", e.what());
        return 0;
    }
    for (const auto& w : loaded.warnings) check_line("warning", w);
    // A model the loader accepts compiles: its tree is valid and its bounds finite.
    const Field field(loaded.model);
    if (!field.bounds().empty() && !std::isfinite(field.bounds().diagonal())) {
        std::fprintf(stderr, "loaded a model with infinite bounds\n");
        std::abort();
    }
    return 0;
}
