#pragma once
// A small, strict XML reader for the tests of what smarticles writes: the
// declaration, elements with quoted attributes, empty elements, text and
// comments, with every end tag matching its start tag and nothing after the
// root. It throws on any mistake (the position and what was expected), and
// returns the tree, so that a test can ask for layers, paths and attributes
// without matching text.

#include <cctype>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles::test {

struct XmlElement {
    std::string name;
    std::map<std::string, std::string> attributes;
    std::vector<XmlElement> children;

    [[nodiscard]] bool has(const std::string& key) const { return attributes.count(key) != 0; }
    [[nodiscard]] const std::string& at(const std::string& key) const {
        const auto it = attributes.find(key);
        if (it == attributes.end()) throw std::runtime_error("<" + name + "> has no attribute " + key);
        return it->second;
    }
    /// Every descendant (and itself) named `n`, in document order.
    void collect(const std::string& n, std::vector<const XmlElement*>& out) const {
        if (name == n) out.push_back(this);
        for (const XmlElement& c : children) c.collect(n, out);
    }
    [[nodiscard]] std::vector<const XmlElement*> all(const std::string& n) const {
        std::vector<const XmlElement*> out;
        collect(n, out);
        return out;
    }
};

class XmlReader {
public:
    explicit XmlReader(std::string_view text) : s_(text) {}

    XmlElement document() {
        if (s_.substr(0, 5) == "<?xml") {
            const std::size_t end = s_.find("?>");
            if (end == std::string_view::npos) fail("an end of the XML declaration");
            i_ = end + 2;
        }
        skip_misc();
        XmlElement root = element();
        skip_misc();
        if (i_ != s_.size()) fail("the end of the document after the root element");
        return root;
    }

private:
    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error("XML at byte " + std::to_string(i_) + ": expected " + what);
    }
    void skip_space() {
        while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    void skip_misc() {
        for (;;) {
            skip_space();
            if (s_.substr(i_, 4) == "<!--") {
                const std::size_t end = s_.find("-->", i_ + 4);
                if (end == std::string_view::npos) fail("the end of a comment");
                i_ = end + 3;
            } else {
                return;
            }
        }
    }
    static bool name_char(char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == ':' || c == '.';
    }
    std::string name() {
        const std::size_t start = i_;
        if (i_ >= s_.size() || !(std::isalpha(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_')) fail("a name");
        while (i_ < s_.size() && name_char(s_[i_])) ++i_;
        return std::string(s_.substr(start, i_ - start));
    }
    void text_until_lt() {
        while (i_ < s_.size() && s_[i_] != '<') {
            if (s_[i_] == '&') entity();
            else if (s_[i_] == '>') fail("text without '>'");
            else ++i_;
        }
    }
    void entity() {
        const std::size_t end = s_.find(';', i_);
        if (end == std::string_view::npos) fail("an entity ending in ';'");
        const std::string_view e = s_.substr(i_ + 1, end - i_ - 1);
        if (e != "amp" && e != "lt" && e != "gt" && e != "quot" && e != "apos" && (e.empty() || e[0] != '#'))
            fail("a known entity");
        i_ = end + 1;
    }
    XmlElement element() {
        if (i_ >= s_.size() || s_[i_] != '<') fail("'<'");
        ++i_;
        XmlElement e;
        e.name = name();
        for (;;) {
            const std::size_t before = i_;
            skip_space();
            if (i_ >= s_.size()) fail("the end of a start tag");
            if (s_[i_] == '/') {
                if (s_.substr(i_, 2) != "/>") fail("'/>'");
                i_ += 2;
                return e;
            }
            if (s_[i_] == '>') {
                ++i_;
                break;
            }
            if (before == i_) fail("a space before an attribute");
            const std::string key = name();
            skip_space();
            if (i_ >= s_.size() || s_[i_] != '=') fail("'=' after attribute " + key);
            ++i_;
            skip_space();
            if (i_ >= s_.size() || (s_[i_] != '"' && s_[i_] != '\'')) fail("a quoted value of " + key);
            const char q = s_[i_++];
            const std::size_t start = i_;
            while (i_ < s_.size() && s_[i_] != q) {
                if (s_[i_] == '<') fail("no '<' in attribute " + key);
                if (s_[i_] == '&') entity();
                else ++i_;
            }
            if (i_ >= s_.size()) fail("the end of attribute " + key);
            if (!e.attributes.emplace(key, std::string(s_.substr(start, i_ - start))).second)
                fail("attribute " + key + " once only");
            ++i_;
        }
        for (;;) {
            text_until_lt();
            if (i_ >= s_.size()) fail("</" + e.name + ">");
            if (s_.substr(i_, 4) == "<!--") {
                skip_misc();
                continue;
            }
            if (s_.substr(i_, 2) == "</") {
                i_ += 2;
                if (name() != e.name) fail("</" + e.name + ">");
                skip_space();
                if (i_ >= s_.size() || s_[i_] != '>') fail("'>'");
                ++i_;
                return e;
            }
            e.children.push_back(element());
        }
    }

    std::string_view s_;
    std::size_t i_ = 0;
};

/// The document's root element.
/// @throw std::runtime_error when the text is not well-formed XML
inline XmlElement parse_xml(std::string_view text) { return XmlReader(text).document(); }

/// The ids of the Inkscape layers (`<g inkscape:groupmode="layer">`) of an
/// SVG, in document order.
inline std::vector<std::string> svg_layers(const XmlElement& svg) {
    std::vector<std::string> ids;
    for (const XmlElement* g : svg.all("g"))
        if (g->has("inkscape:groupmode") && g->at("inkscape:groupmode") == "layer") ids.push_back(g->at("id"));
    return ids;
}

/// The layer `<g>` with that id, or nullptr.
inline const XmlElement* svg_layer(const XmlElement& svg, const std::string& id) {
    for (const XmlElement* g : svg.all("g"))
        if (g->has("id") && g->at("id") == id) return g;
    return nullptr;
}

}  // namespace smarticles::test
