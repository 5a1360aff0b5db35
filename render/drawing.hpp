#pragma once
// A drawing in image space: the layers of SPEC §5.2 with their polylines
// in pixels of the camera's image, independent of the output format.

#include "blackboard/feature.hpp"
#include "field/model.hpp"

#include <glm/glm.hpp>

#include <optional>
#include <string>
#include <vector>

namespace smarticles::render {

/// Camera projection to pixels (origin top left, y down).
class Projection {
public:
    explicit Projection(const field::Camera& camera);
    /// Pixel position of p, or nullopt behind the eye.
    [[nodiscard]] std::optional<glm::dvec2> project(const glm::dvec3& p) const;

private:
    field::Camera cam_;
    glm::dvec3 right_, up_, forward_;
    double focal_;
};

struct Style {
    double width = 1.0;     ///< stroke width in pixels
    std::string colour = "#000000";
    bool dashed = false;
};

struct Layer {
    std::string id;  ///< also its Inkscape label
    Style style;
    std::vector<std::vector<glm::dvec2>> polylines;
};

struct Drawing {
    int width = 800, height = 800;
    std::vector<Layer> layers;  ///< bottom to top
};

/// A line with per-point visibility, as the engine returns it.
struct LineInput {
    const blackboard::FeatureLine* line;
    const std::vector<bool>* visible;
};

struct DrawingOptions {
    bool hidden = false;  ///< add the hidden parts as a dashed layer
    bool rough = false;   ///< draw rough lines too (a layer of their own)
};

/// Layers, bottom to top: hidden (if asked), rough (if asked), curvature,
/// creases, silhouettes. Visible runs of traced lines go to their kind's
/// layer, hidden runs to the hidden layer.
Drawing make_drawing(const field::Camera& camera, const std::vector<LineInput>& lines, const DrawingOptions& options);

}  // namespace smarticles::render
