// A model built in code: a snowman of three spheres joined by CSG unions, so
// that it has exactly two creases (closed circles where the spheres meet),
// traced and written as a layered SVG. A bad value is refused with the JSON
// path of the node that holds it.
//
//   example_build_model out.svg

#include <smarticles/smarticles.hpp>

#include <cstdio>

using smarticles::Node;

namespace {

smarticles::ModelSpec snowman(double head_radius) {
    smarticles::ModelSpec spec;
    spec.name = "snowman";
    // At iso 0.5 a point primitive of radius R is a sphere of radius 0.4542 R.
    spec.root = Node::union_({
        Node::point({0.0, -1.6, 0.0}, 4.0).with_attr("base"),
        Node::point({0.0, 0.6, 0.0}, 3.0).with_attr("body"),
        Node::point({0.0, 2.1, 0.0}, head_radius).with_attr("head"),
    });
    smarticles::Camera camera;
    camera.eye = {2.5, 2.5, 13.0};
    camera.target = {0.0, -0.2, 0.0};
    camera.width = camera.height = 600;
    spec.camera = camera;
    return spec;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: example_build_model out.svg\n");
        return 2;
    }
    try {
        // Every rule of the model format applies to a tree built in code.
        try {
            (void)smarticles::Model::build(snowman(-1.0));
            std::printf("a negative radius was accepted\n");
            return 1;
        } catch (const smarticles::Error& e) {
            std::printf("refused: %s (path %s)\n", e.what(), e.json_path().c_str());
        }

        const smarticles::Model model = smarticles::Model::build(snowman(2.2));
        std::printf("%s: %zu primitives, labels:", model.name().c_str(), model.primitive_count());
        for (const std::string& l : model.labels()) std::printf(" %s", l.c_str());
        std::printf("\n");

        smarticles::RunOptions options;
        options.threads = 2;
        const smarticles::Result result = model.run(options);
        std::size_t closed = 0;
        for (const smarticles::Line& l : result.lines)
            closed += l.kind == smarticles::LineKind::crease && l.stage == smarticles::Stage::traced && l.closed;
        std::printf("crease: %zu traced, %zu closed\n", result.count(smarticles::LineKind::crease), closed);
        std::printf("silhouette: %zu traced\n", result.count(smarticles::LineKind::silhouette));

        smarticles::DrawOptions draw;
        draw.hidden = true;
        const smarticles::Drawing drawing = smarticles::make_drawing(result, draw);
        for (const smarticles::DrawingLayer& layer : drawing.layers)
            std::printf("layer %s: %zu polylines\n", layer.style.id.c_str(), layer.polylines.size());
        smarticles::write_svg(drawing, argv[1]);
        std::printf("wrote %s\n", argv[1]);
        return 0;
    } catch (const smarticles::Error& e) {
        std::fprintf(stderr, "example_build_model: %s\n", e.what());
        return 2;
    }
}
