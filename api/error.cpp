#include <smarticles/error.hpp>
#include <smarticles/version.hpp>

#include "api/detail.hpp"

#include <regex>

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

Error::Error(Kind kind, std::string message, std::string json_path, std::string file)
    : std::runtime_error(join(file, json_path, message)),
      kind_(kind),
      message_(std::move(message)),
      json_path_(std::move(json_path)),
      file_(std::move(file)) {}

const char* version() { return SMARTICLES_VERSION_STRING; }

namespace api {

Error model_error(const std::string& message, const std::string& file) {
    // The loader's messages start with the JSON path when there is one:
    // names, indices and dots (a long path is cut with "..."), no spaces.
    static const std::regex kWithPath(R"(^([A-Za-z_][A-Za-z0-9_.\[\]]*): ([\s\S]*)$)");
    std::smatch m;
    if (std::regex_match(message, m, kWithPath)) return Error(Error::Kind::model, m[2].str(), m[1].str(), file);
    const bool unreadable = message.rfind("cannot read file", 0) == 0;
    return Error(unreadable ? Error::Kind::io : Error::Kind::model, message, {}, file);
}

}  // namespace api
}  // namespace smarticles
