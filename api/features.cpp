// The features document of public results, through the engine's writer.

#include <smarticles/features.hpp>

#include "api/detail.hpp"
#include "engine/features_json.hpp"

namespace smarticles {

std::string features_json(const Result& result) {
    return engine::features_json(api::writer_model(result), api::to_engine(result));
}

void write_features_json(const Result& result, const std::string& path) {
    try {
        engine::write_features_json(path, api::writer_model(result), api::to_engine(result));
    } catch (const std::runtime_error& e) {
        throw Error(Error::Kind::io, e.what());
    }
}

}  // namespace smarticles
