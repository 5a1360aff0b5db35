#include "field/blob_tree.hpp"

#include <algorithm>
#include <unordered_set>

namespace smarticles::field {

const char* to_string(NodeKind kind) {
    switch (kind) {
    case NodeKind::point: return "point";
    case NodeKind::line: return "line";
    case NodeKind::circle: return "circle";
    case NodeKind::disc: return "disc";
    case NodeKind::rect: return "rect";
    case NodeKind::blend: return "blend";
    case NodeKind::union_: return "union";
    case NodeKind::intersection: return "intersection";
    case NodeKind::difference: return "difference";
    case NodeKind::ricci: return "ricci";
    case NodeKind::transform: return "transform";
    case NodeKind::twist: return "twist";
    case NodeKind::taper: return "taper";
    case NodeKind::bend: return "bend";
    }
    return "?";
}

std::size_t BlobTree::primitive_count() const {
    return static_cast<std::size_t>(
        std::count_if(nodes.begin(), nodes.end(), [](const Node& n) { return is_primitive(n.kind); }));
}

std::size_t BlobTree::depth() const {
    // Children precede their parents, so one forward pass suffices.
    std::vector<std::size_t> d(nodes.size(), 1);
    for (std::size_t i = 0; i < nodes.size(); ++i)
        for (auto c : nodes[i].children) d[i] = std::max(d[i], d[c] + 1);
    return nodes.empty() ? 0 : d[root];
}

std::vector<std::string> BlobTree::labels() const {
    std::vector<std::string> out;
    std::unordered_set<std::string> seen;
    if (nodes.empty()) return out;
    std::vector<std::uint32_t> stack{root};
    while (!stack.empty()) {
        const Node& n = nodes[stack.back()];
        stack.pop_back();
        if (!n.attr.empty() && seen.insert(n.attr).second) out.push_back(n.attr);
        for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) stack.push_back(*it);
    }
    return out;
}

}  // namespace smarticles::field
