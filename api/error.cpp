#include <smarticles/error.hpp>
#include <smarticles/version.hpp>

#include "api/detail.hpp"


namespace smarticles {

namespace {
std::string join(const std::string& file, const std::string& path, const std::string& message) {
    std::string s;
    for (const std::string* part : {&file, &path, &message}) {
        if (part->empty()) continue;
        if (!s.empty()) s += ": ";
        s += *part;
    }
    return s;
}
}  // namespace

Error::Error(Kind kind, std::string message, std::string json_path, std::string file, std::string expected,
             std::string got)
    : std::runtime_error(join(file, json_path, message)),
      kind_(kind),
      message_(std::move(message)),
      json_path_(std::move(json_path)),
      file_(std::move(file)),
      expected_(std::move(expected)),
      got_(std::move(got)) {}

const char* version() { return SMARTICLES_VERSION_STRING; }

namespace api {

Error model_error(const field::ModelError& e, const std::string& file) {
    // The loader keeps the parts of its one-line message apart; a file that
    // cannot be read is the only error that is not the model's.
    const bool unreadable = e.json_path().empty() && e.message().rfind("cannot read file", 0) == 0;
    return Error(unreadable ? Error::Kind::io : Error::Kind::model, e.message(), e.json_path(), file, e.expected(),
                 e.got());
}

}  // namespace api
}  // namespace smarticles
