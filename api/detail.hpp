#pragma once
// What the public API's implementation shares: the state behind a Model and
// a Node, and the conversions between the public value types and the
// modules' own. Not installed.

#include <smarticles/drawing.hpp>
#include <smarticles/error.hpp>
#include <smarticles/model.hpp>
#include <smarticles/node.hpp>
#include <smarticles/result.hpp>
#include <smarticles/style.hpp>

#include "engine/manager.hpp"
#include "field/field.hpp"
#include "field/loader.hpp"
#include "field/model.hpp"
#include "render/drawing.hpp"
#include "style/style.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace smarticles {

struct Node::Data {
    NodeKind kind = NodeKind::point;
    std::string attr;
    std::optional<double> weight;  ///< primitives; none: the format's default
    Vec3 v0, v1, v2;               ///< point: center; line: a, b; circle/disc: center, normal; rect: center, u, v
    double size = 0.0;             ///< circle: ring; disc: disc_radius
    double radius = 1.0;           ///< primitives: the radius of influence
    double ricci_n = 1.0;          ///< ricci
    Transform transform;           ///< transform
    Axis axis = Axis::z;           ///< twist, taper, bend
    double rate = 0.0;             ///< twist, taper, bend
    std::vector<Node> children;
};

struct Model::Impl {
    field::Model model;
    std::unique_ptr<const field::Field> field;
    std::vector<std::string> warnings;

    static Model wrap(std::shared_ptr<const Impl> impl);
};

struct Style::Impl {
    style::Style style;
};

namespace api {

/// The Error of a loader's error, with its JSON path, expectation and file.
Error model_error(const field::ModelError& e, const std::string& file = {});

glm::dvec3 to_glm(const Vec3& v);
Vec3 to_vec3(const glm::dvec3& v);
Camera to_public(const field::Camera& c);
field::Camera to_field(const Camera& c);

LineKind to_public(blackboard::FeatureKind k);
Stage to_public(blackboard::Stage s);
blackboard::FeatureKind to_internal(LineKind k);
Stroke to_public(const blackboard::Stroke& s);
ShadedTriangle to_public(const blackboard::ShadedTriangle& t);
blackboard::Stroke to_internal(const Stroke& s);
blackboard::ShadedTriangle to_internal(const ShadedTriangle& t);
blackboard::Stage to_internal(Stage s);

/// A public line from an engine line; `visible` may be null (all visible).
Line to_public(const blackboard::FeatureLine& line, const std::vector<bool>* visible, std::size_t id);
/// The engine's view of a public result, for the writers.
engine::RunResult to_engine(const Result& result);
/// A model holding only what the writers read of it: name and camera.
field::Model writer_model(const Result& result);


/// The agents' registry behind a public one.
const agents::BehaviourRegistry& registry(const Behaviours& behaviours);

}  // namespace api
}  // namespace smarticles
