#pragma once
/// @file
/// @brief Models: loaded from JSON or built in code, compiled once, run many times.

#include <smarticles/behaviour.hpp>
#include <smarticles/camera.hpp>
#include <smarticles/node.hpp>
#include <smarticles/result.hpp>
#include <smarticles/run_options.hpp>
#include <smarticles/vec.hpp>

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles {

/// @brief Explicit limits on what a model may hold; a model over a limit is
/// refused with an Error naming the limit.
struct LoadLimits {
    std::size_t max_depth = 256;              ///< nesting depth of the BlobTree
    std::size_t max_nodes = 1'000'000;        ///< nodes in the BlobTree
    std::size_t max_file_bytes = 256u << 20;  ///< size of a model file or text
};

/// @brief A model described in code: what a model file holds.
struct ModelSpec {
    std::string name = "model";     ///< the model's name (features.json's "model")
    double iso = 0.5;               ///< the iso value of the surface (> 0)
    Node root = Node::point({}, 1.0);  ///< the BlobTree
    std::optional<Camera> camera{};   ///< the view; none: one that frames the model
    std::vector<Light> lights{};      ///< the lights; none: one above right of the eye
};

/// @brief The model document of a ModelSpec, as JSON text in the model
/// format: what a model file built from it would hold.
/// @throw Error (Kind::model) for a non-finite number, naming its JSON path
std::string to_json(const ModelSpec& spec);

/// @brief A model and its compiled field, together.
///
/// A Model is immutable once made: its tree is compiled once (the field's
/// tape and the Embree BVH over the primitives) and every run reads it.
/// Copies share the compiled field, so copying is cheap; a Model may be run
/// from any number of threads at once, each run owning its blackboard and
/// smarticles.
class Model {
public:
    /// @brief A model from JSON text (the model format, docs/model-format.md).
    /// @param json_text the document
    /// @param limits the limits on the tree and the text's size
    /// @param default_name the name when the document has none
    /// @throw Error (Kind::model) naming the JSON path and what was expected
    static Model parse(std::string_view json_text, const LoadLimits& limits = {},
                       std::string default_name = "model");
    /// @brief A model from a file; its name defaults to the file's stem.
    /// @throw Error (Kind::io when it cannot be read, Kind::model when it is
    /// not a valid model), with Error::file() set to `path`
    static Model load(const std::string& path, const LoadLimits& limits = {});
    /// @brief A model built in code, checked by the same rules as a file.
    /// @throw Error (Kind::model) naming the JSON path of the bad value in
    /// the tree (`root.children[1].radius`, `camera.fov_deg`)
    static Model build(const ModelSpec& spec, const LoadLimits& limits = {});

    /// @brief The model's name.
    [[nodiscard]] const std::string& name() const;
    /// @brief The iso value of the surface.
    [[nodiscard]] double iso() const;
    /// @brief The camera in use: the model's own or the default framing its bounds.
    [[nodiscard]] Camera camera() const;
    /// @brief Whether the camera came with the model (file or ModelSpec).
    [[nodiscard]] bool camera_given() const;
    /// @brief The lights in use (at least one).
    [[nodiscard]] std::vector<Light> lights() const;
    /// @brief Bounds of where the field may exceed 0, so of the surface.
    [[nodiscard]] Box bounds() const;
    /// @brief Nodes of the BlobTree.
    [[nodiscard]] std::size_t node_count() const;
    /// @brief Primitives (leaves) of the BlobTree.
    [[nodiscard]] std::size_t primitive_count() const;
    /// @brief Nesting depth of the BlobTree (a lone primitive has depth 1).
    [[nodiscard]] std::size_t depth() const;
    /// @brief Distinct `attr` labels, in the order they first appear.
    [[nodiscard]] std::vector<std::string> labels() const;
    /// @brief What the loader noticed but accepted (unknown keys), one line
    /// each, starting with the JSON path.
    [[nodiscard]] const std::vector<std::string>& warnings() const;

    /// @brief Runs the smarticle system on the model: traces every feature
    /// outline it identifies (silhouettes, creases, curvature sign changes)
    /// and removes hidden lines.
    ///
    /// The result depends on the model, the seed, the resolution, the LOD and
    /// the camera, not on the number of threads. A run stopped by a budget,
    /// the stop flag or a callback returns what it traced until then, with
    /// visibility, marked Result::partial.
    /// @param options threads, seed, resolution, LOD, budgets and callbacks
    /// @return the lines, statistics and the camera they were traced for
    /// @throw Error (Kind::options) for options out of range
    [[nodiscard]] Result run(const RunOptions& options = {}) const;

    /// @brief The field's value, gradient and outward normal at a point, for
    /// checking a result against the surface (f = iso on it). One field
    /// evaluation, counted in no run; safe to call from any thread.
    [[nodiscard]] SurfaceSample sample(const Vec3& p) const;

    struct Impl;
    /// @brief The library's own state behind the model.
    [[nodiscard]] const Impl& impl() const { return *impl_; }

private:
    explicit Model(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
    std::shared_ptr<const Impl> impl_;
};

}  // namespace smarticles
