// Colour accents on the rough mesh (§6.3), against what each corner must be:
// around a skeleton the blend (1−α)·colour + α·background with α = d²/dist_max²
// (d to the skeleton's segments); by primitive the contribution ratio of
// contributions(); hidden triangles dropped, partly hidden ones split; the
// painter's order; overlapping requests averaged; the same for any thread
// count; bad requests named.

#include "blackboard/mesh.hpp"
#include "blackboard/polygoniser.hpp"
#include "engine/shading.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <tuple>

using namespace smarticles;
using engine::LineShade;
using engine::PrimitiveShade;
using engine::ShadingRequest;

namespace {

/// A model polygonised as the engine does, with what shade() takes.
struct Scene {
    field::Model model;
    std::unique_ptr<field::Field> field;
    std::unique_ptr<blackboard::Blackboard> board;
    blackboard::Mesh mesh;
    field::Camera camera;
    std::unique_ptr<engine::Visibility> visibility;
    tbb::enumerable_thread_specific<std::unique_ptr<field::Evaluator>> evaluators;

    Scene(field::Model m, int resolution) : model(std::move(m)) {
        field = std::make_unique<field::Field>(model);
        board = std::make_unique<blackboard::Blackboard>(field->bounds(), blackboard::BlackboardOptions{64, resolution});
        blackboard::polygonise(*field, *board);
        mesh = blackboard::collect_mesh(*board);
        camera = field::default_camera(field->bounds());
        make_visibility();
    }
    void make_visibility() { visibility = std::make_unique<engine::Visibility>(*field, camera, 0.2 * voxel()); }
    [[nodiscard]] double voxel() const { return board->voxel_size(); }
    field::Evaluator& evaluator() {
        auto& ev = evaluators.local();
        if (!ev) ev = std::make_unique<field::Evaluator>(*field);
        return *ev;
    }
    std::vector<blackboard::ShadedTriangle> shade(const ShadingRequest& r) {
        return engine::shade(*field, camera, mesh, glm::dvec3(voxel()), r,
                             [this]() -> field::Evaluator& { return evaluator(); }, *visibility);
    }
    /// The mesh vertex facing the eye most directly (largest z, the camera on +z).
    [[nodiscard]] glm::dvec3 front_vertex() const {
        return *std::max_element(mesh.positions.begin(), mesh.positions.end(),
                                 [](const glm::dvec3& a, const glm::dvec3& b) { return a.z < b.z; });
    }
};

field::Model sphere(double radius = 2.0) {
    test::TreeBuilder b;
    b.point({0, 0, 0}, radius, 1.0, "ball");
    return b.model();
}

/// Three spheres blended: "left" on −x, two labelled "right" (a group) on +x.
field::Model three_spheres() {
    test::TreeBuilder b;
    const auto l = b.point({-0.7, 0, 0}, 1.6, 1.0, "left");
    const auto r1 = b.point({0.7, 0.35, 0}, 1.3);
    const auto r2 = b.point({0.7, -0.35, 0}, 1.3);
    field::Node group;
    group.kind = field::NodeKind::blend;
    group.children = {r1, r2};
    group.attr = "right";
    const auto g = b.add(group);
    b.op(field::NodeKind::blend, {l, g});
    return b.model();
}

double distance2_to_polyline(const glm::dvec3& p, const std::vector<glm::dvec3>& s) {
    if (s.size() == 1) return glm::dot(p - s[0], p - s[0]);
    double best = 1e300;
    for (std::size_t i = 0; i + 1 < s.size(); ++i) {
        const glm::dvec3 ab = s[i + 1] - s[i];
        const double len2 = glm::dot(ab, ab);
        const double t = len2 > 0.0 ? std::clamp(glm::dot(p - s[i], ab) / len2, 0.0, 1.0) : 0.0;
        const glm::dvec3 d = p - (s[i] + t * ab);
        best = std::min(best, glm::dot(d, d));
    }
    return best;
}

/// Checks that every mesh triangle with a corner within dist_max of the
/// skeleton and its three corners visible is in the output (its corners are
/// moved onto the surface by no more than the polygoniser's tolerance);
/// returns how many there are.
std::size_t all_reached_are_there(Scene& s, const std::vector<blackboard::ShadedTriangle>& out,
                                  const std::vector<glm::dvec3>& skeleton, double dist_max) {
    std::vector<glm::dvec3> got;
    for (const auto& t : out) got.insert(got.end(), t.corners.begin(), t.corners.end());
    std::sort(got.begin(), got.end(), [](const glm::dvec3& a, const glm::dvec3& b) { return a.x < b.x; });
    field::Box around;
    for (const glm::dvec3& p : skeleton) around.extend(p);
    around = around.inflated(dist_max);
    field::Evaluator& ev = s.evaluator();
    std::size_t reached = 0;
    for (const auto& tri : s.mesh.triangles) {
        bool near = false, seen = true;
        for (const auto v : tri) {
            const glm::dvec3& q = s.mesh.positions[v];
            near = near || (around.contains(q) && distance2_to_polyline(q, skeleton) < dist_max * dist_max);
        }
        if (!near) continue;
        for (const auto v : tri) seen = seen && s.visibility->visible(ev, s.mesh.positions[v]);
        if (!seen) continue;
        ++reached;
        for (const auto v : tri) {
            const glm::dvec3& q = s.mesh.positions[v];
            auto it = std::lower_bound(got.begin(), got.end(), q.x - 1e-9,
                                       [](const glm::dvec3& a, double x) { return a.x < x; });
            double closest = 1e300;
            for (; it != got.end() && it->x <= q.x + 1e-9; ++it) closest = std::min(closest, glm::length(*it - q));
            CAPTURE(q.x, q.y, q.z);
            CHECK(closest < 1e-9);
        }
    }
    return reached;
}

double max_diff(const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 d = glm::abs(a - b);
    return std::max({d.x, d.y, d.z});
}

using Key = std::tuple<double, double, double>;
Key key(const glm::dvec3& p) { return {p.x, p.y, p.z}; }

/// Each output corner's colour and weight by its exact position.
std::map<Key, std::pair<glm::dvec3, double>> corners_of(const std::vector<blackboard::ShadedTriangle>& t) {
    std::map<Key, std::pair<glm::dvec3, double>> out;
    for (const auto& s : t)
        for (int k = 0; k < 3; ++k) out[key(s.corners[k])] = {s.colours[k], s.weights[k]};
    return out;
}

double longest_edge(const std::array<glm::dvec3, 3>& c) {
    return std::max({glm::length(c[1] - c[0]), glm::length(c[2] - c[1]), glm::length(c[0] - c[2])});
}

std::string error_of(Scene& s, const ShadingRequest& r) {
    try {
        s.shade(r);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace

TEST_CASE("engine::shade: colour round a skeleton") {
    Scene s(sphere(), 16);
    const double dist_max = 3.0 * s.voxel();
    const glm::dvec3 colour{1.0, 0.6, 0.2}, background{0.9, 0.95, 1.0};
    ShadingRequest r;
    r.background = background;

    SECTION("a point: the user's colour on it, the background from dist_max on, the blend between") {
        const glm::dvec3 p = s.front_vertex();
        r.lines.push_back({{p}, colour, 3});
        const auto out = s.shade(r);
        REQUIRE(!out.empty());
        bool on_point = false, beyond = false;
        for (const auto& t : out) {
            bool any = false;
            for (int k = 0; k < 3; ++k) {
                const glm::dvec3& c = t.corners[k];
                const double d2 = glm::dot(c - p, c - p);
                const double alpha = std::min(d2 / (dist_max * dist_max), 1.0);
                CAPTURE(c.x, c.y, c.z, std::sqrt(d2), dist_max);
                CHECK(t.weights[k] == Approx(1.0 - alpha).margin(1e-12));
                CHECK(max_diff(t.colours[k], (1.0 - alpha) * colour + alpha * background) < 1e-12);
                if (d2 >= dist_max * dist_max) {
                    beyond = true;
                    CHECK(t.colours[k] == background);
                    CHECK(t.weights[k] == 0.0);
                }
                if (d2 < 1e-18) {
                    on_point = true;
                    CHECK(max_diff(t.colours[k], colour) < 1e-9);
                }
                any = any || t.weights[k] > 0.0;
            }
            CHECK(any);  // only triangles the request colours
        }
        CHECK(on_point);
        CHECK(beyond);
        CHECK(all_reached_are_there(s, out, {p}, dist_max) > 10);
    }

    SECTION("a neighbourhood of one voxel: every triangle it reaches, and only the voxels near it visited") {
        const glm::dvec3 p = s.front_vertex();
        r.lines.push_back({{p}, colour, 1});
        const auto out = s.shade(r);
        CHECK(all_reached_are_there(s, out, {p}, s.voxel()) > 2);
        // A skeleton off the surface by more than its dist_max colours
        // nothing and costs (projecting the corners of the voxels round it)
        // a small fraction of one evaluation per mesh vertex.
        Scene fine(sphere(), 32);
        ShadingRequest off;
        off.lines.push_back({{fine.front_vertex() + glm::dvec3(0.0, 0.0, 1.5 * fine.voxel())}, colour, 1});
        const std::uint64_t before = fine.field->evaluations();
        CHECK(fine.shade(off).empty());
        const std::uint64_t cost = fine.field->evaluations() - before;
        CAPTURE(cost, fine.mesh.positions.size());
        CHECK(cost * 10 < fine.mesh.positions.size());
    }

    SECTION("skeleton points just off the surface: the corners barely within reach are coloured") {
        // A point off each of many vertices by 0.9 dist_max along the
        // normal reaches only a few corners, at the edge of its reach.
        std::size_t reached = 0;
        for (std::size_t v = 0; v < s.mesh.positions.size(); v += 9) {
            const glm::dvec3 p = s.mesh.positions[v] + 0.9 * s.voxel() * s.mesh.normals[v];
            ShadingRequest one;
            one.lines.push_back({{p}, colour, 1});
            reached += all_reached_are_there(s, s.shade(one), {p}, s.voxel());
        }
        CHECK(reached > 20);
    }

    SECTION("α grows with the distance along a ray across the surface") {
        const glm::dvec3 p = s.front_vertex();
        r.lines.push_back({{p}, colour, 3});
        const auto out = s.shade(r);
        // The corners near the plane y = p.y on the front, in order of x
        // from the skeleton point: one ray on the surface each way.
        std::vector<std::pair<double, double>> ray;  // (distance, α)
        for (const auto& t : out)
            for (int k = 0; k < 3; ++k)
                if (std::abs(t.corners[k].y - p.y) < 0.3 * s.voxel() && t.corners[k].x >= p.x)
                    ray.push_back({glm::length(t.corners[k] - p), 1.0 - t.weights[k]});
        std::sort(ray.begin(), ray.end());
        REQUIRE(ray.size() > 5);
        CHECK(ray.front().second < 0.05);
        CHECK(ray.back().second == 1.0);
        for (std::size_t i = 1; i < ray.size(); ++i) {
            CAPTURE(i, ray[i - 1].first, ray[i].first);
            CHECK(ray[i].second >= ray[i - 1].second);
        }
    }

    SECTION("a polyline: the distance is to its segments, not only its points") {
        // A chord across the front, its two ends far from the middle.
        const double z = 0.5;
        const std::vector<glm::dvec3> skeleton{{-0.6, -0.3, z}, {0.6, 0.3, z}};
        r.lines.push_back({skeleton, colour, 2});
        const double dm = 2.0 * s.voxel();
        const auto out = s.shade(r);
        REQUIRE(!out.empty());
        std::size_t between = 0;
        for (const auto& t : out)
            for (int k = 0; k < 3; ++k) {
                const glm::dvec3& c = t.corners[k];
                const double d2 = distance2_to_polyline(c, skeleton);
                CHECK(t.weights[k] == Approx(1.0 - std::min(d2 / (dm * dm), 1.0)).margin(1e-12));
                const double to_ends = std::min(glm::length(c - skeleton[0]), glm::length(c - skeleton[1]));
                if (to_ends > dm && t.weights[k] > 0.0) ++between;
            }
        CHECK(between > 0);  // coloured by the segment's middle alone
        CHECK(all_reached_are_there(s, out, skeleton, dm) > 10);
    }

    SECTION("a polyline of 10 000 points: each corner from its closest segment") {
        // A circle of latitude on the front, sampled densely.
        std::vector<glm::dvec3> skeleton;
        const double rs = 2.0 * std::sqrt(1.0 - std::cbrt(0.5));
        for (int i = 0; i < 10000; ++i) {
            const double t = std::numbers::pi * i / 9999.0;
            skeleton.push_back({0.6 * rs * std::cos(t), 0.6 * rs * std::sin(t) - 0.3, 0.8 * rs});
        }
        r.lines.push_back({skeleton, colour, 1});
        const double dm = s.voxel();
        const auto out = s.shade(r);
        REQUIRE(out.size() > 20);
        CHECK(all_reached_are_there(s, out, skeleton, dm) > 10);
        for (std::size_t i = 0; i < out.size(); i += 7)
            for (int k = 0; k < 3; ++k) {
                const double d2 = distance2_to_polyline(out[i].corners[k], skeleton);
                CHECK(out[i].weights[k] == Approx(1.0 - std::min(d2 / (dm * dm), 1.0)).margin(1e-12));
            }
    }
}

TEST_CASE("engine::shade: colour of a primitive or group") {
    Scene s(three_spheres(), 18);
    // Seen from +z, everything of interest is in front.
    field::Evaluator& ev = s.evaluator();
    const glm::dvec3 colour{0.4, 0.6, 1.0}, background{1.0, 1.0, 1.0};
    const field::Field& f = *s.field;
    auto ratio = [&](const glm::dvec3& p, auto&& chosen) {
        double mine = 0.0, largest = 0.0;
        for (const field::Contribution& c : ev.contributions(p)) {
            largest = std::max(largest, std::abs(c.value));
            if (chosen(c.primitive)) mine += std::abs(c.value);
        }
        return largest > 0.0 ? std::min(mine / largest, 1.0) : 0.0;
    };
    auto largest_is = [&](const glm::dvec3& p, const std::string& label) { return ev.attribute(p).label == label; };

    SECTION("solid: only where the label is the largest contributor") {
        ShadingRequest r;
        r.primitives.push_back({std::nullopt, "right", colour, false});
        const auto out = s.shade(r);
        REQUIRE(!out.empty());
        std::size_t in = 0, out_of = 0;
        for (const auto& t : out)
            for (int k = 0; k < 3; ++k) {
                const bool right = largest_is(t.corners[k], "right");
                CAPTURE(t.corners[k].x, t.corners[k].y, t.corners[k].z);
                CHECK(t.weights[k] == (right ? 1.0 : 0.0));
                CHECK(t.colours[k] == (right ? colour : background));
                (right ? in : out_of)++;
            }
        CHECK(in > 20);
        CHECK(out_of > 0);  // the edge where "left" takes over
        // No corner of "left" anywhere but next to the boundary.
        for (const auto& t : out)
            for (int k = 0; k < 3; ++k) CHECK(t.corners[k].x > -0.7);
    }

    SECTION("blended: the weight is the label's summed contribution over the largest") {
        ShadingRequest r;
        r.primitives.push_back({std::nullopt, "right", colour, true});
        const auto out = s.shade(r);
        REQUIRE(!out.empty());
        std::size_t faded = 0, full = 0;
        for (const auto& t : out)
            for (int k = 0; k < 3; ++k) {
                const double w = ratio(t.corners[k], [&](std::uint32_t p) { return f.primitive_label(p) == "right"; });
                CAPTURE(t.corners[k].x, t.corners[k].y, t.corners[k].z);
                CHECK(t.weights[k] == Approx(w).margin(1e-12));
                CHECK(max_diff(t.colours[k], w * colour + (1.0 - w) * background) < 1e-12);
                faded += w > 0.0 && w < 1.0;
                full += w == 1.0;
            }
        CHECK(faded > 10);
        CHECK(full > 10);
    }

    SECTION("by a point: its largest contributor alone, the point off the surface") {
        ShadingRequest r;
        r.primitives.push_back({glm::dvec3(0.7, 0.35, 0.0), "", colour, true});
        REQUIRE(ev.attribute({0.7, 0.35, 0.0}).primitive == 1);
        const auto out = s.shade(r);
        REQUIRE(!out.empty());
        for (const auto& t : out)
            for (int k = 0; k < 3; ++k) {
                const double w = ratio(t.corners[k], [](std::uint32_t p) { return p == 1; });
                CHECK(t.weights[k] == Approx(w).margin(1e-12));
            }
    }
}

TEST_CASE("engine::shade: only the visible parts and in painter's order") {
    Scene s(sphere(), 16);
    field::Evaluator& ev = s.evaluator();
    ShadingRequest r;
    r.primitives.push_back({std::nullopt, "ball", {0.4, 0.6, 1.0}, false});
    const double rs = 2.0 * std::sqrt(1.0 - std::cbrt(0.5));

    SECTION("the far side is absent, the rim split") {
        const auto out = s.shade(r);
        REQUIRE(!out.empty());
        double mesh_longest = 0.0;
        for (const auto& t : s.mesh.triangles)
            mesh_longest = std::max(mesh_longest, longest_edge({s.mesh.positions[t[0]], s.mesh.positions[t[1]],
                                                                s.mesh.positions[t[2]]}));
        std::size_t partly = 0;
        for (const auto& t : out) {
            int seen = 0;
            for (int k = 0; k < 3; ++k) {
                seen += s.visibility->visible(ev, t.corners[k]);
                CHECK(std::abs(ev.value(t.corners[k]) - s.field->iso()) < 1e-9);  // projected, the midpoints too
            }
            CHECK(seen > 0);
            // Nothing behind the sphere's contour (the eye is at +z, far).
            CHECK(std::min({t.corners[0].z, t.corners[1].z, t.corners[2].z}) > -0.25 * rs);
            if (seen < 3) {
                ++partly;
                CHECK(longest_edge(t.corners) < 0.35 * mesh_longest);
            }
        }
        CHECK(partly > 0);
        // About half of the sphere: every front triangle, none of the back.
        double area = 0.0;
        for (const auto& t : out) area += 0.5 * glm::length(glm::cross(t.corners[1] - t.corners[0], t.corners[2] - t.corners[0]));
        CHECK(area == Approx(0.5 * s.mesh.area()).epsilon(0.1));
    }

    SECTION("painter's order: the depth along the view vector never grows") {
        for (const bool ortho : {false, true}) {
            s.camera.orthographic = ortho;
            s.camera.eye = glm::dvec3(3.0, 2.0, 5.0);
            s.make_visibility();
            const auto out = s.shade(r);
            REQUIRE(out.size() > 10);
            double last = std::numeric_limits<double>::infinity();
            for (const auto& t : out) {
                const glm::dvec3 c = (t.corners[0] + t.corners[1] + t.corners[2]) / 3.0;
                const double depth = glm::dot(c - s.camera.eye, s.camera.view_vector(c));
                CAPTURE(ortho);
                CHECK(depth <= last);
                last = depth;
            }
        }
    }
}

TEST_CASE("engine::shade: overlapping requests average their colours") {
    Scene s(three_spheres(), 16);
    const glm::dvec3 red{1.0, 0.2, 0.2}, blue{0.2, 0.4, 1.0}, background{1.0, 1.0, 1.0};

    SECTION("the same neighbourhood in two colours: the plain average") {
        const glm::dvec3 p = s.front_vertex();
        ShadingRequest one, two, both;
        one.lines.push_back({{p}, red, 3});
        two.lines.push_back({{p}, blue, 3});
        both.lines = {one.lines[0], two.lines[0]};
        const auto a = corners_of(s.shade(one)), b = corners_of(s.shade(two)), ab = corners_of(s.shade(both));
        REQUIRE(ab.size() == a.size());
        for (const auto& [k, cw] : ab) {
            REQUIRE(a.count(k));
            CHECK(max_diff(cw.first, 0.5 * (a.at(k).first + b.at(k).first)) < 1e-12);
            CHECK(cw.second == Approx(a.at(k).second).margin(1e-12));
        }
    }

    SECTION("a line and a primitive: each colour weighted by how much of it is kept") {
        ShadingRequest line, prim, both;
        line.lines.push_back({{s.front_vertex()}, red, 4});
        prim.primitives.push_back({std::nullopt, "left", blue, true});
        both.lines = line.lines;
        both.primitives = prim.primitives;
        const auto a = corners_of(s.shade(line)), b = corners_of(s.shade(prim)), ab = corners_of(s.shade(both));
        std::size_t overlapping = 0;
        for (const auto& [k, cw] : ab) {
            const auto wa = a.count(k) ? a.at(k) : std::pair{background, 0.0};
            const auto wb = b.count(k) ? b.at(k) : std::pair{background, 0.0};
            const double sum = wa.second + wb.second;
            if (sum == 0.0) {  // a corner of a triangle coloured at its other corners
                CHECK(cw.first == background);
                CHECK(cw.second == 0.0);
                continue;
            }
            CHECK(max_diff(cw.first, (wa.second * wa.first + wb.second * wb.first) / sum) < 1e-12);
            CHECK(cw.second == Approx((wa.second * wa.second + wb.second * wb.second) / sum).margin(1e-12));
            overlapping += wa.second > 0.0 && wb.second > 0.0;
        }
        CHECK(overlapping > 5);
    }
}

TEST_CASE("engine::shade: the same output for any thread count") {
    Scene s(three_spheres(), 18);
    // Looking along −z with parallel rays, many triangles (those whose
    // corners lie in one grid plane z = const) are at exactly the same
    // depth: their order is the mesh's, whatever the tasks' schedule.
    s.camera.orthographic = true;
    s.make_visibility();
    ShadingRequest r;
    r.lines.push_back({{s.front_vertex(), s.front_vertex() + glm::dvec3(0.6, 0.3, -0.2)}, {1.0, 0.6, 0.2}, 3});
    r.primitives.push_back({std::nullopt, "right", {0.4, 0.6, 1.0}, true});
    auto run = [&](int threads) {
        std::vector<blackboard::ShadedTriangle> out;
        tbb::task_arena(threads).execute([&] { out = s.shade(r); });
        return out;
    };
    const auto one = run(1), two = run(2);
    REQUIRE(one.size() > 50);
    REQUIRE(one.size() == two.size());
    for (std::size_t i = 0; i < one.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            CAPTURE(i, k);
            CHECK(one[i].corners[k] == two[i].corners[k]);
            CHECK(one[i].colours[k] == two[i].colours[k]);
            CHECK(one[i].weights[k] == two[i].weights[k]);
        }
}

TEST_CASE("engine::shade: bad requests are named") {
    Scene s(three_spheres(), 10);
    ShadingRequest r;
    SECTION("nothing asked: nothing coloured") { CHECK(s.shade(r).empty()); }
    SECTION("an empty skeleton") {
        r.lines.push_back({{{0, 0, 1}}});
        r.lines.push_back({});
        CHECK(error_of(s, r) == "lines[1].skeleton: expected a point or a polyline, got no points");
    }
    SECTION("a neighbourhood out of range") {
        r.lines.push_back({{{0, 0, 1}}, {1, 0, 0}, 0});
        CHECK(error_of(s, r) == "lines[0].neighbourhood: expected 1 to 1024 voxels, got 0");
    }
    SECTION("a skeleton point that is not finite") {
        r.lines.push_back({{{0, 0, 1}, {0, std::nan(""), 1}}});
        CHECK(error_of(s, r) == "lines[0].skeleton[1]: expected a finite point, got (0, nan, 1)");
    }
    SECTION("a colour out of [0, 1]") {
        r.primitives.push_back({std::nullopt, "left", {0.5, 1.5, 0.0}});
        CHECK(error_of(s, r) == "primitives[0].colour: expected RGB components in [0, 1], got (0.5, 1.5, 0)");
        r.primitives.clear();
        r.background = {-0.1, 0, 0};
        CHECK(error_of(s, r) == "background: expected RGB components in [0, 1], got (-0.1, 0, 0)");
    }
    SECTION("an unknown attr") {
        r.primitives.push_back({std::nullopt, "middle"});
        CHECK(error_of(s, r) == "primitives[0].attr: no primitive is labelled \"middle\" (the labels: \"left\", \"right\")");
    }
    SECTION("a point where no primitive contributes") {
        r.primitives.push_back({glm::dvec3(0.0, 0.0, 5.0), ""});
        CHECK(error_of(s, r) == "primitives[0].point: no primitive contributes at (0, 0, 5)");
    }
    SECTION("neither or both of a point and an attr") {
        r.primitives.push_back({std::nullopt, ""});
        CHECK(error_of(s, r) == "primitives[0]: expected a point or an attr");
        r.primitives[0] = {glm::dvec3(0.0), "left"};
        CHECK(error_of(s, r) == "primitives[0]: expected a point or an attr, not both");
    }
    SECTION("a voxel size that is not positive") {
        r.lines.push_back({{{0, 0, 1}}});
        try {
            engine::shade(*s.field, s.camera, s.mesh, glm::dvec3(0.1, 0.0, 0.1), r,
                          [&]() -> field::Evaluator& { return s.evaluator(); }, *s.visibility);
            FAIL("no error");
        } catch (const std::invalid_argument& e) {
            CHECK(std::string(e.what()) == "voxel size: expected positive edges, got (0.1, 0, 0.1)");
        }
    }
}

TEST_CASE("engine::labels and engine::palette_colour") {
    SECTION("the primitives' labels in tree order, inherited from the nearest labelled ancestor") {
        test::TreeBuilder b;
        const auto a = b.point({0, 0, 0}, 1.0);               // unlabelled
        const auto s1 = b.point({1, 0, 0}, 1.0, 1.0, "stalk");
        const auto s2 = b.point({2, 0, 0}, 1.0);              // inherits "body"
        field::Node body;
        body.kind = field::NodeKind::blend;
        body.children = {s1, s2};
        body.attr = "body";
        const auto g = b.add(body);
        const auto c = b.point({3, 0, 0}, 1.0, 1.0, "stalk");  // a label seen before
        field::Node empty_group;  // a label that no primitive carries
        empty_group.kind = field::NodeKind::blend;
        empty_group.attr = "unused";
        empty_group.children = {c};
        const auto e = b.add(empty_group);
        b.op(field::NodeKind::blend, {a, g, e});
        const field::Model m = b.model();
        CHECK(engine::labels(m) == std::vector<std::string>{"stalk", "body"});
        const field::Field f(m);
        std::vector<std::string> from_field;
        for (std::uint32_t i = 0; i < f.primitive_count(); ++i) {
            const std::string& l = f.primitive_label(i);
            if (!l.empty() && std::find(from_field.begin(), from_field.end(), l) == from_field.end()) from_field.push_back(l);
        }
        CHECK(engine::labels(m) == from_field);
    }
    SECTION("distinct light colours: black lines read over each") {
        auto luminance = [](const glm::dvec3& c) {
            auto lin = [](double u) { return u <= 0.04045 ? u / 12.92 : std::pow((u + 0.055) / 1.055, 2.4); };
            return 0.2126 * lin(c.x) + 0.7152 * lin(c.y) + 0.0722 * lin(c.z);
        };
        for (std::size_t i = 0; i < 64; ++i) {
            const glm::dvec3 c = engine::palette_colour(i);
            CAPTURE(i, c.x, c.y, c.z);
            for (int a = 0; a < 3; ++a) CHECK((c[a] >= 0.0 && c[a] <= 1.0));
            CHECK((luminance(c) + 0.05) / 0.05 >= 7.0);
            if (i < 24)
                for (std::size_t j = 0; j < i; ++j) CHECK(max_diff(c, engine::palette_colour(j)) > 0.04);
        }
        CHECK(engine::palette_colour(3) == glm::dvec3(0xfb, 0x80, 0x72) / 255.0);
    }
}
