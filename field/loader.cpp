#include "field/loader.hpp"

#include "field/detail/primitive_kernel.hpp"
#include "field/detail/warp_map.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <sstream>

namespace smarticles::field {

using nlohmann::json;

namespace {

// JSON nesting allowed per BlobTree level: the node object and its
// "children" array.
constexpr std::size_t kJsonLevelsPerNode = 2;
constexpr std::size_t kJsonSlack = 8;
// JSON values (keys included) allowed per node of the node limit, plus some
// for the camera, the lights and unknown keys: a rect, the largest node,
// takes 25.
constexpr std::size_t kJsonValuesPerNode = 32;
constexpr std::size_t kJsonValuesSlack = 1u << 16;
constexpr std::size_t kMaxLights = 64;
constexpr std::size_t kMaxWarnings = 100;  // more are counted, not listed
constexpr int kMaxImageSide = 16384;
// Lengths (radii, coordinates) outside this range lose the kernel to
// underflow or the float BVH to rounding: refused with a clear message.
constexpr double kMinLength = 1e-6;
constexpr double kMaxLength = 1e6;
// Bounds of any node, in its own frame and in the model's, stay within this
// (a transform's scale cannot blow them up to where the diagonal overflows).
constexpr double kMaxCoordinate = 1e7;
// Primitive weights and the scale of transforms stay within these magnitudes.
constexpr double kMinWeight = 1e-6, kMaxWeight = 1e6;
constexpr double kMinScale = 1e-6, kMaxScale = 1e6;
// Ricci exponents below this overflow (Σ f_i^n)^(1/n) for large child counts.
constexpr double kMinRicciN = 0.05;
// A twist turning its child's bounds by more than this is unresolvable noise.
constexpr double kMaxTwistRadians = 1000.0;
// Warnings: iso below this fraction of the largest weight lies where the
// kernel flattens out; a primitive whose support is smaller than this
// fraction of the model's extent is narrower than an eighth of a voxel at
// coarse resolutions (the engine finds thin primitives from their skeletons
// and traces them with steps down to an eighth of its own).
constexpr double kLowIsoFraction = 0.01;
// Below this fraction of the largest weight the kernel is too flat at the
// surface (|∇f| ~ iso^(2/3)) for the polygoniser and the trackers.
constexpr double kMinIsoFraction = 1e-7;
constexpr double kSmallPrimitiveFraction = 1.0 / (0.45 * 40.0 * 8.0);  // an eighth of a voxel at --res 40

// --- Escaping -------------------------------------------------------------

// Length of the UTF-8 sequence starting at s[i] (1 to 4), or 0 when the bytes
// there are not a valid sequence (overlong forms and surrogates excluded).
std::size_t utf8_length(std::string_view s, std::size_t i) {
    const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char c = b(i);
    if (c < 0x80) return 1;
    std::size_t n;
    std::uint32_t cp;
    if (c >= 0xc2 && c <= 0xdf) { n = 2; cp = c & 0x1fu; }
    else if (c >= 0xe0 && c <= 0xef) { n = 3; cp = c & 0x0fu; }
    else if (c >= 0xf0 && c <= 0xf4) { n = 4; cp = c & 0x07u; }
    else return 0;
    if (i + n > s.size()) return 0;
    for (std::size_t k = 1; k < n; ++k) {
        if ((b(i + k) & 0xc0u) != 0x80u) return 0;
        cp = (cp << 6) | (b(i + k) & 0x3fu);
    }
    if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10ffff))) return 0;
    if (cp >= 0xd800 && cp <= 0xdfff) return 0;
    return n;
}

// Cuts s to at most n bytes without splitting a UTF-8 sequence.
std::string_view utf8_prefix(std::string_view s, std::size_t n) {
    if (s.size() <= n) return s;
    while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xc0u) == 0x80u) --n;
    return s.substr(0, n);
}
std::string_view utf8_suffix(std::string_view s, std::size_t n) {
    if (s.size() <= n) return s;
    std::size_t start = s.size() - n;
    while (start < s.size() && (static_cast<unsigned char>(s[start]) & 0xc0u) == 0x80u) ++start;
    return s.substr(start);
}

// --- Paths ------------------------------------------------------------------

// A JSON path for messages, e.g. root.children[3].radius. Deep paths keep
// their beginning and their end only, so that a path costs O(1) memory and
// time to extend whatever the depth, and messages stay one short line.
class JsonPath {
public:
    JsonPath() = default;
    explicit JsonPath(std::string_view root) : head_(root), size_(root.size()) {}

    [[nodiscard]] JsonPath key(std::string_view k) const { return append(".", k); }
    [[nodiscard]] JsonPath index(std::size_t i) const { return append("[", std::to_string(i) + "]"); }

    /// The path as printed: whole up to kShown bytes, else its first kHead
    /// and last kTail bytes around "...".
    [[nodiscard]] std::string str() const {
        if (size_ <= kShown) return head_;
        return std::string(utf8_prefix(head_, kHead)) + "..." +
               std::string(utf8_suffix(tail_.empty() ? head_ : tail_, kTail));
    }

private:
    static constexpr std::size_t kShown = 160, kHead = 60, kTail = 90;
    static constexpr std::size_t kKeep = 256;  // bytes of the tail kept (> kTail + any component)

    [[nodiscard]] JsonPath append(std::string_view sep, std::string_view comp) const {
        JsonPath p;
        p.size_ = size_ + sep.size() + comp.size();
        if (tail_.empty() && p.size_ <= kKeep) {
            p.head_.reserve(p.size_);
            p.head_.append(head_).append(sep).append(comp);
            return p;
        }
        // Long: keep the head and the last kKeep bytes.
        p.head_ = tail_.empty() ? head_.substr(0, kKeep) : head_;
        std::string t = tail_.empty() ? head_ : tail_;
        t.append(sep).append(comp);
        p.tail_ = t.size() > kKeep ? t.substr(t.size() - kKeep) : std::move(t);
        return p;
    }

    std::string head_;   // the whole path while short, else its first kKeep bytes
    std::string tail_;   // empty while short, else the last kKeep bytes
    std::size_t size_ = 0;
};

// --- The document -------------------------------------------------------------

// A parsed JSON document in two flat arrays: every value is a 16-byte Item,
// the elements of a container lie side by side (an object's as key, value,
// key, value, ...), and string bytes share one buffer. Building it costs no
// allocation per value, and reading it no recursion.
class Document {
public:
    enum class Type : std::uint8_t { null, boolean, integer, unsigned_, floating, string, array, object };
    struct Item {
        Type type = Type::null;
        std::uint32_t count = 0;  // string: bytes; array: elements; object: entries
        union {
            double d;
            std::int64_t i;
            std::uint64_t u;
            bool b;
            std::uint64_t first;  // string: offset in chars; container: index of its first element
        };
        Item() : u(0) {}
    };
    std::vector<Item> items;
    std::string chars;
    std::uint64_t root = 0;
};

// A read-only view of one value of a Document, with the subset of
// nlohmann::json's interface the reader uses.
class Value {
public:
    using Type = Document::Type;
    Value(const Document& d, std::uint64_t i) : d_(&d), i_(i) {}

    [[nodiscard]] Type type() const { return item().type; }
    [[nodiscard]] bool is_object() const { return type() == Type::object; }
    [[nodiscard]] bool is_array() const { return type() == Type::array; }
    [[nodiscard]] bool is_string() const { return type() == Type::string; }
    [[nodiscard]] bool is_boolean() const { return type() == Type::boolean; }
    [[nodiscard]] bool is_number_integer() const { return type() == Type::integer || type() == Type::unsigned_; }
    [[nodiscard]] bool is_number_float() const { return type() == Type::floating; }
    [[nodiscard]] bool is_number() const { return is_number_integer() || is_number_float(); }

    [[nodiscard]] double number() const {
        switch (type()) {
        case Type::integer: return static_cast<double>(item().i);
        case Type::unsigned_: return static_cast<double>(item().u);
        case Type::floating: return item().d;
        default: return 0.0;
        }
    }
    // An integer value clamped to the range of long long.
    [[nodiscard]] long long integer() const {
        if (type() == Type::integer) return item().i;
        if (type() == Type::unsigned_)
            return item().u > static_cast<std::uint64_t>(std::numeric_limits<long long>::max())
                       ? std::numeric_limits<long long>::max()
                       : static_cast<long long>(item().u);
        return 0;
    }
    [[nodiscard]] std::uint64_t unsigned_integer() const { return item().u; }
    [[nodiscard]] bool boolean() const { return item().b; }
    [[nodiscard]] std::string_view str() const {
        return is_string() ? std::string_view(d_->chars).substr(item().first, item().count) : std::string_view();
    }
    [[nodiscard]] bool operator==(std::string_view s) const { return is_string() && str() == s; }

    // Containers.
    [[nodiscard]] std::size_t size() const { return is_array() || is_object() ? item().count : 0; }
    [[nodiscard]] bool empty() const { return size() == 0; }
    [[nodiscard]] Value operator[](std::size_t k) const { return {*d_, item().first + k}; }  // array element
    [[nodiscard]] Value key(std::size_t k) const { return {*d_, item().first + 2 * k}; }     // object key
    [[nodiscard]] Value value(std::size_t k) const { return {*d_, item().first + 2 * k + 1}; }
    [[nodiscard]] std::optional<Value> find(std::string_view k) const {
        if (!is_object()) return std::nullopt;
        for (std::size_t e = 0; e < size(); ++e)
            if (key(e).str() == k) return value(e);
        return std::nullopt;
    }
    [[nodiscard]] bool contains(std::string_view k) const { return find(k).has_value(); }
    // An object's value that must exist.
    [[nodiscard]] Value at(std::string_view k) const { return *find(k); }

private:
    [[nodiscard]] const Document::Item& item() const { return d_->items[i_]; }
    const Document* d_;
    std::uint64_t i_;
};

// nlohmann's SAX parser is iterative; this handler builds the Document with
// an explicit stack (nlohmann's own DOM builder allocates for every value,
// and the depth-limit callback of json::parse would turn it quadratic in the
// number of siblings), enforces the nesting limit as it goes and rejects
// duplicate keys.
class DocumentBuilder {
public:
    using Item = Document::Item;
    using Type = Document::Type;
    DocumentBuilder(Document& doc, std::size_t max_depth, std::size_t blob_depth, std::size_t max_values,
                    std::size_t max_nodes)
        : doc_(doc), max_depth_(max_depth), blob_depth_(blob_depth), max_values_(max_values), max_nodes_(max_nodes) {}

    bool null() { return push(Item{}); }
    bool boolean(bool v) {
        Item it;
        it.type = Type::boolean;
        it.b = v;
        return push(it);
    }
    bool number_integer(json::number_integer_t v) {
        Item it;
        it.type = Type::integer;
        it.i = v;
        return push(it);
    }
    bool number_unsigned(json::number_unsigned_t v) {
        Item it;
        it.type = Type::unsigned_;
        it.u = v;
        return push(it);
    }
    bool number_float(json::number_float_t v, const std::string&) {
        Item it;
        it.type = Type::floating;
        it.d = v;
        return push(it);
    }
    bool string(std::string& v) { return push(string_item(v)); }
    bool binary(json::binary_t&) { return error("invalid JSON: binary values are not JSON"); }

    bool start_object(std::size_t) { return open(Type::object); }
    bool start_array(std::size_t) { return open(Type::array); }
    bool end_object() { return close(); }
    bool end_array() { return close(); }

    bool key(std::string& k) {
        Level& l = open_.back();
        if (is_duplicate(l, k)) {
            const JsonPath p = open_.size() == 1 ? JsonPath(k) : path_here().key(k);
            return error(printable(p.str() + ": duplicate key (expected each key once per object)"));
        }
        pending_.push_back(string_item(k));
        return true;
    }

    bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) {
        std::string msg = e.what();
        if (e.id == 406) {
            // out_of_range 406 for 1e999: strip nlohmann's "[json.exception...] " tag.
            const auto tag = msg.find("] ");
            if (tag != std::string::npos) msg = msg.substr(tag + 2);
            return error(printable("invalid JSON: " + msg + " (numbers must be finite)"));
        }
        const auto at = msg.find("parse error");
        msg = at == std::string::npos ? msg : msg.substr(at);
        return error(printable("invalid JSON: " + msg));
    }

    [[nodiscard]] const std::string& message() const { return message_; }

    // After a successful parse: moves the root into the document.
    void finish() {
        doc_.items.push_back(pending_.back());
        doc_.root = doc_.items.size() - 1;
        pending_.clear();
    }

private:
    // An open container: its elements so far are pending_[start, end).
    struct Level {
        Type type;
        std::size_t start;
        std::unique_ptr<std::unordered_set<std::string>> keys;  // large objects: the keys seen
    };
    static constexpr std::size_t kScanKeys = 16;  // objects with more keys use a hash set

    bool error(std::string msg) {
        if (message_.empty()) message_ = std::move(msg);
        return false;
    }

    Item string_item(const std::string& s) {
        Item it;
        it.type = Type::string;
        it.first = doc_.chars.size();
        it.count = static_cast<std::uint32_t>(s.size());
        if (s.size() > std::numeric_limits<std::uint32_t>::max()) it.count = std::numeric_limits<std::uint32_t>::max();
        doc_.chars.append(s, 0, it.count);
        return it;
    }

    std::string_view chars(const Item& it) const { return std::string_view(doc_.chars).substr(it.first, it.count); }

    bool is_duplicate(Level& l, const std::string& k) {
        const std::size_t entries = (pending_.size() - l.start) / 2;
        if (!l.keys && entries < kScanKeys) {
            for (std::size_t e = l.start; e < pending_.size(); e += 2)
                if (chars(pending_[e]) == k) return true;
            return false;
        }
        if (!l.keys) {
            l.keys = std::make_unique<std::unordered_set<std::string>>();
            for (std::size_t e = l.start; e < pending_.size(); e += 2) l.keys->emplace(chars(pending_[e]));
        }
        return !l.keys->insert(k).second;
    }

    bool count_value() {
        if (++values_ <= max_values_) return true;
        return error("invalid JSON: more than " + std::to_string(max_values_) + " values (the limit for " +
                     std::to_string(max_nodes_) + " nodes)");
    }

    bool push(const Item& it) {
        if (!count_value()) return false;
        pending_.push_back(it);
        return true;
    }

    bool open(Type t) {
        if (open_.size() + 1 > max_depth_)
            return error("invalid JSON: nesting deeper than " + std::to_string(max_depth_) +
                         " levels (the limit for " + std::to_string(blob_depth_) + " BlobTree levels)");
        if (!count_value()) return false;
        open_.push_back(Level{t, pending_.size(), nullptr});
        return true;
    }

    // Moves the container's elements into the document, side by side, and
    // leaves the container itself pending in its parent.
    bool close() {
        Level& l = open_.back();
        Item c;
        c.type = l.type;
        const std::size_t n = pending_.size() - l.start;
        if (n / 2 > std::numeric_limits<std::uint32_t>::max() ||
            (l.type == Type::array && n > std::numeric_limits<std::uint32_t>::max()))
            return error("invalid JSON: a container of more than 4294967295 elements");
        c.count = static_cast<std::uint32_t>(l.type == Type::object ? n / 2 : n);
        c.first = doc_.items.size();
        doc_.items.insert(doc_.items.end(), pending_.begin() + static_cast<std::ptrdiff_t>(l.start), pending_.end());
        pending_.resize(l.start);
        open_.pop_back();
        pending_.push_back(c);
        return true;
    }

    // Path of the innermost open container (for duplicate keys).
    JsonPath path_here() const {
        JsonPath p;
        for (std::size_t i = 1; i < open_.size(); ++i) {
            const Level& parent = open_[i - 1];
            const std::size_t start = open_[i].start;  // the child's elements follow the parent's
            if (parent.type == Type::array) {
                const std::size_t index = start - parent.start;
                p = i == 1 ? JsonPath("[" + std::to_string(index) + "]") : p.index(index);
            } else {
                const std::string_view k = chars(pending_[start - 1]);  // the key before the child
                p = i == 1 ? JsonPath(k) : p.key(k);
            }
        }
        return p;
    }

    Document& doc_;
    std::size_t max_depth_, blob_depth_, max_values_, max_nodes_;
    std::size_t values_ = 0;
    std::vector<Level> open_;
    std::vector<Item> pending_;
    std::string message_;
};

// --- Messages -----------------------------------------------------------------

// At most max_len bytes of a JSON value as JSON text, without recursion
// deeper than the text shown (each level adds a byte).
void describe_into(const Value& j, std::string& out, std::size_t max_len) {
    if (out.size() > max_len) return;
    switch (j.type()) {
    case Value::Type::object:
        out += '{';
        for (std::size_t e = 0; e < j.size() && out.size() <= max_len; ++e) {
            if (e) out += ',';
            // Strings from the parser are valid UTF-8 (its lexer checks), so
            // dump() does not throw; control characters come out as \u00NN.
            out += json(std::string(j.key(e).str())).dump();
            out += ':';
            describe_into(j.value(e), out, max_len);
        }
        out += '}';
        break;
    case Value::Type::array:
        out += '[';
        for (std::size_t e = 0; e < j.size() && out.size() <= max_len; ++e) {
            if (e) out += ',';
            describe_into(j[e], out, max_len);
        }
        out += ']';
        break;
    case Value::Type::floating: out += json(j.number()).dump(); break;
    case Value::Type::integer: out += std::to_string(j.integer()); break;
    case Value::Type::unsigned_: out += std::to_string(j.unsigned_integer()); break;
    case Value::Type::string: out += json(std::string(j.str())).dump(); break;
    case Value::Type::boolean: out += j.boolean() ? "true" : "false"; break;
    case Value::Type::null: out += "null"; break;
    }
}

std::string describe(const Value& j) {
    std::string s;
    describe_into(j, s, 48);
    if (s.size() > 48) s = std::string(utf8_prefix(s, 45)) + "...";
    return s;
}

[[noreturn]] void fail(const JsonPath& path, const std::string& what) { throw ModelError(path.str(), what, {}); }
[[noreturn]] void fail_model(const std::string& what) { throw ModelError(what); }

/// "path: expected E, got G[ (why)]", with E and G kept apart (G empty: no
/// "got" part).
[[noreturn]] void fail_expected(const JsonPath& path, const std::string& what, const std::string& got,
                                const std::string& why = {}) {
    throw ModelError(path.str(), "expected " + what + (got.empty() ? "" : ", got " + got) + why, what, got);
}

[[noreturn]] void expected(const JsonPath& path, const std::string& what, const Value& got) {
    fail_expected(path, what, describe(got));
}

std::string join(std::initializer_list<const char*> names) {
    std::string s;
    for (const char* n : names) {
        if (!s.empty()) s += ", ";
        s += n;
    }
    return s;
}

std::string fmt_number(double v) {
    std::ostringstream s;
    s.precision(6);
    s << v;
    return s.str();
}

bool has_control_characters(std::string_view s) {
    for (std::size_t i = 0; i < s.size(); ++i) {
        const auto c = static_cast<unsigned char>(s[i]);
        if (c < 0x20 || c == 0x7f) return true;
        if (c == 0xc2 && i + 1 < s.size() && static_cast<unsigned char>(s[i + 1]) >= 0x80 &&
            static_cast<unsigned char>(s[i + 1]) <= 0x9f)
            return true;  // C1 control
    }
    return false;
}

bool finite_box(const Box& b) {
    return std::isfinite(b.lo.x) && std::isfinite(b.lo.y) && std::isfinite(b.lo.z) && std::isfinite(b.hi.x) &&
           std::isfinite(b.hi.y) && std::isfinite(b.hi.z);
}
// Bounds that are finite and within ±kMaxCoordinate (empty boxes pass).
bool bounded_box(const Box& b) {
    if (b.empty()) return true;
    if (!finite_box(b)) return false;
    const glm::dvec3 m = glm::max(glm::abs(b.lo), glm::abs(b.hi));
    return std::max({m.x, m.y, m.z}) <= kMaxCoordinate;
}


// --- Values ---------------------------------------------------------------------

Value require(const Value& obj, const JsonPath& path, const char* key, const char* what) {
    auto it = obj.find(key);
    if (!it) throw ModelError(path.str(), std::string("missing key \"") + key + "\" (expected " + what + ")", what);
    return *it;
}

double number(const Value& j, const JsonPath& path) {
    if (!j.is_number()) expected(path, "a number", j);
    const double v = j.number();
    if (!std::isfinite(v)) expected(path, "a finite number", j);
    return v;
}
double positive(const Value& j, const JsonPath& path) {
    if (!j.is_number() || !std::isfinite(j.number()) || j.number() <= 0.0)
        expected(path, "a positive number", j);
    return j.number();
}
// A positive length within [kMinLength, kMaxLength].
double length(const Value& j, const JsonPath& path) {
    const double v = positive(j, path);
    if (v < kMinLength || v > kMaxLength) expected(path, "a length between 1e-06 and 1e+06", j);
    return v;
}
glm::dvec3 vec3(const Value& j, const JsonPath& path) {
    if (!j.is_array() || j.size() != 3) expected(path, "an array of 3 numbers", j);
    glm::dvec3 v;
    for (int i = 0; i < 3; ++i) {
        if (!j[i].is_number()) expected(path, "an array of 3 numbers", j);
        v[i] = j[i].number();
        if (!std::isfinite(v[i]) || std::abs(v[i]) > kMaxLength)
            expected(path.index(static_cast<std::size_t>(i)), "a finite number within +-1e+06", j[i]);
    }
    return v;
}
glm::dvec3 nonzero_vec3(const Value& j, const JsonPath& path) {
    const glm::dvec3 v = vec3(j, path);
    if (glm::dot(v, v) <= 1e-24) expected(path, "a non-zero vector", j);
    return v;
}
std::string label(const Value& j, const JsonPath& path) {
    if (!j.is_string()) expected(path, "a string", j);
    std::string s = std::string(j.str());
    if (has_control_characters(s)) expected(path, "a string without control characters", j);
    return s;
}

// Warns about keys of `obj` not in `known`.
void check_keys(const Value& obj, const JsonPath& path, std::initializer_list<const char*> known,
                std::vector<std::string>& warnings) {
    for (std::size_t e = 0; e < obj.size(); ++e) {
        const std::string_view key = obj.key(e).str();
        bool ok = false;
        for (const char* k : known) ok = ok || key == k;
        if (!ok) warnings.push_back(printable(path.key(key).str() + ": unknown key, ignored"));
    }
}

// --- The BlobTree, with an explicit stack -----------------------------------------

class TreeReader {
public:
    TreeReader(std::size_t max_depth, std::size_t max_nodes, std::vector<std::string>& warnings)
        : max_depth_(max_depth), max_nodes_(max_nodes), warnings_(warnings) {}

    // Reads the node at `j` and its subtree; children are stored before
    // their parents. Returns the root's index.
    std::uint32_t read(const Value& j, BlobTree& tree, std::size_t expected_nodes) {
        tree.nodes.reserve(std::min(expected_nodes, max_nodes_));
        support_.reserve(std::min(expected_nodes, max_nodes_));
        std::vector<Frame> stack;
        stack.emplace_back(j, JsonPath("root"), 1);
        enter(stack.back());
        std::uint32_t last = 0;
        while (!stack.empty()) {
            Frame& f = stack.back();
            if (f.next < f.child_count) {
                const std::size_t i = f.next++;
                Frame child{f.single ? *f.children : (*f.children)[i],
                            f.single ? f.path.key("child") : f.path.key("children").index(i), f.depth + 1};
                stack.push_back(std::move(child));
                enter(stack.back());
                continue;
            }
            last = finish(f, tree);
            stack.pop_back();
            if (!stack.empty()) stack.back().node.children.push_back(last);
        }
        return last;
    }

    // Support (where f may be non-zero) of every node read, in its parent's frame.
    [[nodiscard]] const std::vector<Box>& supports() const { return support_; }

private:
    struct Frame {
        Frame(Value v, JsonPath p, std::size_t d) : j(v), path(std::move(p)), depth(d) {}
        Value j;
        JsonPath path;
        std::size_t depth;
        Node node{};
        std::optional<Value> children;  // the "children" array, or the "child" object
        bool single = false;
        std::size_t child_count = 0, next = 0;
    };

    // Everything about a node that does not need its children.
    void enter(Frame& f) {
        const Value& j = f.j;
        const JsonPath& path = f.path;
        if (f.depth > max_depth_)
            fail(path, "nesting deeper than " + std::to_string(max_depth_) + (max_depth_ == 1 ? " level" : " levels") +
                           " (the depth limit)");
        if (!j.is_object()) expected(path, "a node object with \"prim\" or \"op\"", j);
        const bool has_prim = j.contains("prim"), has_op = j.contains("op");
        if (has_prim && has_op) fail_expected(path, "either \"prim\" or \"op\", not both", {});
        if (!has_prim && !has_op) fail_expected(path, "a node with \"prim\" or \"op\"", {});

        Node& node = f.node;
        node.path = path.str();
        if (auto it = j.find("attr")) node.attr = label(*it, path.key("attr"));
        if (has_prim) {
            read_primitive(j, path, node);
            return;
        }
        const Value& op = j.at("op");
        if (!op.is_string()) expected(path.key("op"), "a string", op);
        const std::string name = std::string(op.str());
        static const std::pair<const char*, NodeKind> kOps[] = {
            {"blend", NodeKind::blend},         {"union", NodeKind::union_},
            {"intersection", NodeKind::intersection}, {"difference", NodeKind::difference},
            {"ricci", NodeKind::ricci},         {"transform", NodeKind::transform},
            {"twist", NodeKind::twist},         {"taper", NodeKind::taper},
            {"bend", NodeKind::bend}};
        bool found = false;
        for (auto& [n, k] : kOps)
            if (name == n) { node.kind = k; found = true; }
        if (!found)
            expected(path.key("op"),
                     "one of " + join({"blend", "union", "intersection", "difference", "ricci", "transform",
                                       "twist", "taper", "bend"}),
                     op);
        if (is_operator(node.kind)) enter_operator(f);
        else enter_warp(f);
    }

    void read_primitive(const Value& j, const JsonPath& path, Node& node) {
        const Value& prim = j.at("prim");
        if (!prim.is_string()) expected(path.key("prim"), "a string", prim);
        const std::string name = std::string(prim.str());
        PrimitiveParams& p = node.prim;
        if (name == "point") {
            node.kind = NodeKind::point;
            check_keys(j, path, {"prim", "attr", "radius", "weight", "center"}, warnings_);
            p.p0 = vec3(require(j, path, "center", "an array of 3 numbers"), path.key("center"));
        } else if (name == "line") {
            node.kind = NodeKind::line;
            check_keys(j, path, {"prim", "attr", "radius", "weight", "a", "b"}, warnings_);
            p.p0 = vec3(require(j, path, "a", "an array of 3 numbers"), path.key("a"));
            p.p1 = vec3(require(j, path, "b", "an array of 3 numbers"), path.key("b"));
        } else if (name == "circle" || name == "disc") {
            const bool circle = name == "circle";
            node.kind = circle ? NodeKind::circle : NodeKind::disc;
            const char* size_key = circle ? "ring" : "disc_radius";
            check_keys(j, path, {"prim", "attr", "radius", "weight", "center", "normal", size_key}, warnings_);
            p.p0 = vec3(require(j, path, "center", "an array of 3 numbers"), path.key("center"));
            p.p1 = glm::normalize(nonzero_vec3(require(j, path, "normal", "a non-zero vector"), path.key("normal")));
            p.size = length(require(j, path, size_key, "a positive number"), path.key(size_key));
        } else if (name == "rect") {
            node.kind = NodeKind::rect;
            check_keys(j, path, {"prim", "attr", "radius", "weight", "center", "u", "v"}, warnings_);
            p.p0 = vec3(require(j, path, "center", "an array of 3 numbers"), path.key("center"));
            p.p1 = nonzero_vec3(require(j, path, "u", "a non-zero vector"), path.key("u"));
            p.p2 = nonzero_vec3(require(j, path, "v", "a non-zero vector"), path.key("v"));
            const double c = glm::length(glm::cross(p.p1, p.p2));
            if (c <= 1e-9 * glm::length(p.p1) * glm::length(p.p2))
                expected(path.key("v"), "a vector not parallel to u", j.at("v"));
        } else {
            expected(path.key("prim"), "one of " + join({"point", "line", "circle", "disc", "rect"}), prim);
        }
        p.radius = length(require(j, path, "radius", "a positive number"), path.key("radius"));
        if (auto it = j.find("weight")) {
            p.weight = number(*it, path.key("weight"));
            if (p.weight == 0.0) expected(path.key("weight"), "a finite non-zero number", *it);
            if (std::abs(p.weight) < kMinWeight || std::abs(p.weight) > kMaxWeight)
                expected(path.key("weight"), "a weight of magnitude between 1e-06 and 1e+06", *it);
        }
    }

    void enter_operator(Frame& f) {
        const Value& j = f.j;
        Node& node = f.node;
        if (node.kind == NodeKind::ricci) {
            check_keys(j, f.path, {"op", "attr", "children", "n"}, warnings_);
            const Value& n = require(j, f.path, "n", "a positive number");
            node.ricci_n = positive(n, f.path.key("n"));
            if (node.ricci_n < kMinRicciN)
                expected(f.path.key("n"), "an exponent of at least 0.05 (smaller ones overflow the blend)", n);
        } else {
            check_keys(j, f.path, {"op", "attr", "children"}, warnings_);
        }
        const Value& ch = require(j, f.path, "children", "a non-empty array of nodes");
        const JsonPath cpath = f.path.key("children");
        if (!ch.is_array() || ch.empty()) expected(cpath, "a non-empty array of nodes", ch);
        if (ch.size() > max_nodes_)
            fail(cpath, "more than " + std::to_string(max_nodes_) + " nodes (the node limit)");
        node.children.reserve(ch.size());
        f.children = ch;
        f.child_count = ch.size();
    }

    static Axis axis(const Value& obj, const JsonPath& path) {
        const Value& a = require(obj, path, "axis", "\"x\", \"y\" or \"z\"");
        if (a == "x") return Axis::x;
        if (a == "y") return Axis::y;
        if (a == "z") return Axis::z;
        expected(path.key("axis"), "\"x\", \"y\" or \"z\"", a);
    }

    void enter_warp(Frame& f) {
        const Value& j = f.j;
        const JsonPath& path = f.path;
        Node& node = f.node;
        WarpParams& w = node.warp;
        if (node.kind == NodeKind::transform) {
            check_keys(j, path, {"op", "attr", "child", "translate", "rotate_deg", "scale"}, warnings_);
            if (auto it = j.find("translate")) w.translate = vec3(*it, path.key("translate"));
            if (auto it = j.find("rotate_deg")) w.rotate_deg = vec3(*it, path.key("rotate_deg"));
            if (auto it = j.find("scale")) {
                w.scale = positive(*it, path.key("scale"));
                if (w.scale < kMinScale || w.scale > kMaxScale)
                    expected(path.key("scale"), "a scale between 1e-06 and 1e+06", *it);
            }
        } else {
            check_keys(j, path, {"op", "attr", "child", "axis", "rate"}, warnings_);
            w.axis = axis(j, path);
            w.rate = number(require(j, path, "rate", "a number"), path.key("rate"));
        }
        if (j.contains("children") && !j.contains("child"))
            fail(path, std::string("a ") + to_string(node.kind) + " takes one \"child\" object, not \"children\"");
        f.children = require(j, path, "child", "a node object");
        f.single = true;
        f.child_count = 1;
    }

    // Everything that needs the children: warp domains and bounds, the node
    // limit; stores the node.
    std::uint32_t finish(Frame& f, BlobTree& tree) {
        Node& node = f.node;
        Box support;
        if (is_primitive(node.kind)) {
            support = detail::primitive_support(node.kind, node.prim);
        } else if (is_operator(node.kind)) {
            for (auto c : node.children) support.extend(support_[c]);
        } else {
            const Box& child = support_[node.children[0]];
            const detail::CompiledWarp w = detail::compile_warp(node.kind, node.warp);
            if (node.kind == NodeKind::taper || node.kind == NodeKind::bend) {
                const std::string why = detail::warp_domain_problem(w, child);
                if (!why.empty()) fail(f.path.key("rate"), why);
            }
            if (node.kind == NodeKind::twist && !child.empty()) {
                const double reach = std::max(std::abs(child.lo[static_cast<int>(node.warp.axis)]),
                                              std::abs(child.hi[static_cast<int>(node.warp.axis)]));
                const double turn = std::abs(node.warp.rate) * reach;
                if (turn > kMaxTwistRadians)
                    fail_expected(f.path.key("rate"), "a rate that turns the child's bounds by at most 1000 radians",
                                  "a turn of " + fmt_number(turn) + " radians");
            }
            if (node.kind == NodeKind::transform) {
                const std::uint32_t c = node.children[0];
                const auto below = runs_.find(c);
                const detail::TransformRun run =
                    detail::TransformRun::over(w, child, below == runs_.end() ? nullptr : &below->second);
                support = run.bounds();
                runs_.emplace(static_cast<std::uint32_t>(tree.nodes.size()), run);  // this node's index
                if (below != runs_.end()) runs_.erase(below);  // a node has one parent
            } else {
                support = detail::warp_bounds(w, child);
            }
            if (!bounded_box(support)) {
                const glm::dvec3 m = glm::max(glm::abs(support.lo), glm::abs(support.hi));
                fail_expected(f.path,
                              "a " + std::string(to_string(node.kind)) +
                                  " whose image of the child's bounds stays within +-1e+07",
                              finite_box(support) ? "bounds out to " + fmt_number(std::max({m.x, m.y, m.z}))
                                                  : std::string("bounds that overflow"));
            }
        }
        if (tree.nodes.size() >= max_nodes_)
            fail(f.path, "more than " + std::to_string(max_nodes_) + " nodes (the node limit)");
        support_.push_back(support);
        tree.nodes.push_back(std::move(node));
        return static_cast<std::uint32_t>(tree.nodes.size() - 1);
    }

    std::size_t max_depth_, max_nodes_;
    std::vector<std::string>& warnings_;
    std::vector<Box> support_;
    /// The transform runs of the stored transform nodes whose parent is not
    /// yet finished, by node index.
    std::unordered_map<std::uint32_t, detail::TransformRun> runs_;
};

// --- Checks on the whole tree ---------------------------------------------------------

// Structural hash of every node (children precede parents).
std::vector<std::uint64_t> structure_hashes(const BlobTree& tree) {
    auto mix = [](std::uint64_t h, std::uint64_t v) {
        h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
        return h;
    };
    auto bits = [](double d) {
        std::uint64_t u;
        d = d == 0.0 ? 0.0 : d;  // -0 and +0 alike
        std::memcpy(&u, &d, sizeof u);
        return u;
    };
    std::vector<std::uint64_t> h(tree.nodes.size());
    for (std::size_t i = 0; i < tree.nodes.size(); ++i) {
        const Node& n = tree.nodes[i];
        std::uint64_t v = static_cast<std::uint64_t>(n.kind) + 1;
        if (is_primitive(n.kind)) {
            const PrimitiveParams& p = n.prim;
            for (double d : {p.p0.x, p.p0.y, p.p0.z, p.p1.x, p.p1.y, p.p1.z, p.p2.x, p.p2.y, p.p2.z, p.size,
                             p.radius, p.weight})
                v = mix(v, bits(d));
        } else if (is_warp(n.kind)) {
            const WarpParams& w = n.warp;
            for (double d : {w.translate.x, w.translate.y, w.translate.z, w.rotate_deg.x, w.rotate_deg.y,
                             w.rotate_deg.z, w.scale, w.rate})
                v = mix(v, bits(d));
            v = mix(v, static_cast<std::uint64_t>(w.axis));
        } else if (n.kind == NodeKind::ricci) {
            v = mix(v, bits(n.ricci_n));
        }
        for (auto c : n.children) v = mix(v, h[c]);
        h[i] = v;
    }
    return h;
}

// Whether two subtrees describe the same field (same kinds, parameters and
// children in order), compared with an explicit stack.
bool same_structure(const BlobTree& tree, std::uint32_t a, std::uint32_t b) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> todo{{a, b}};
    while (!todo.empty()) {
        const auto [x, y] = todo.back();
        todo.pop_back();
        const Node& p = tree.nodes[x];
        const Node& q = tree.nodes[y];
        if (p.kind != q.kind || p.children.size() != q.children.size()) return false;
        if (is_primitive(p.kind)) {
            const PrimitiveParams &u = p.prim, &v = q.prim;
            if (u.p0 != v.p0 || u.p1 != v.p1 || u.p2 != v.p2 || u.size != v.size || u.radius != v.radius ||
                u.weight != v.weight)
                return false;
        } else if (is_warp(p.kind)) {
            const WarpParams &u = p.warp, &v = q.warp;
            if (u.translate != v.translate || u.rotate_deg != v.rotate_deg || u.scale != v.scale ||
                u.axis != v.axis || u.rate != v.rate)
                return false;
        } else if (p.kind == NodeKind::ricci && p.ricci_n != q.ricci_n) {
            return false;
        }
        for (std::size_t i = 0; i < p.children.size(); ++i) todo.emplace_back(p.children[i], q.children[i]);
    }
    return true;
}

// (Σ u_i^n)^(1/n) without overflow or underflow.
double ricci_sum(const std::vector<double>& u, double n) {
    double m = 0.0;
    for (double x : u) m = std::max(m, x);
    if (m <= 0.0) return 0.0;
    double s = 0.0;
    for (double x : u)
        if (x > 0.0) s += std::pow(x / m, n);
    return m * std::pow(s, 1.0 / n);
}

// Checks of the whole tree: the model's bounds, the iso value against the
// field's range, differences that remove their own base, primitives much
// smaller than the model.
void check_tree(const Model& m, std::vector<std::string>& warnings) {
    const BlobTree& tree = m.tree;
    // The JSON path of node i (as kept in the node, shortened when long).
    auto paths = [&](std::size_t i) { return JsonPath(tree.nodes[i].path); };
    const std::size_t n = tree.nodes.size();

    // Upper and lower bounds of each node's field.
    std::vector<double> hi(n), lo(n);
    double max_weight = 0.0;
    std::vector<double> pos;
    for (std::size_t i = 0; i < n; ++i) {
        const Node& node = tree.nodes[i];
        switch (node.kind) {
        case NodeKind::blend:
            hi[i] = lo[i] = 0.0;
            for (auto c : node.children) hi[i] += hi[c], lo[i] += lo[c];
            break;
        case NodeKind::union_:
            hi[i] = lo[i] = -std::numeric_limits<double>::infinity();
            for (auto c : node.children) hi[i] = std::max(hi[i], hi[c]), lo[i] = std::max(lo[i], lo[c]);
            break;
        case NodeKind::intersection:
            hi[i] = lo[i] = std::numeric_limits<double>::infinity();
            for (auto c : node.children) hi[i] = std::min(hi[i], hi[c]), lo[i] = std::min(lo[i], lo[c]);
            break;
        case NodeKind::difference:
            hi[i] = hi[node.children[0]];
            lo[i] = lo[node.children[0]];
            for (std::size_t k = 1; k < node.children.size(); ++k) {
                hi[i] = std::min(hi[i], 2.0 * m.iso - lo[node.children[k]]);
                lo[i] = std::min(lo[i], 2.0 * m.iso - hi[node.children[k]]);
            }
            break;
        case NodeKind::ricci:
            pos.clear();
            for (auto c : node.children) pos.push_back(std::max(hi[c], 0.0));
            hi[i] = ricci_sum(pos, node.ricci_n);
            lo[i] = 0.0;
            break;
        default:
            if (is_primitive(node.kind)) {
                hi[i] = std::max(node.prim.weight, 0.0);
                lo[i] = std::min(node.prim.weight, 0.0);
                max_weight = std::max(max_weight, node.prim.weight);
            } else {
                hi[i] = hi[node.children[0]];
                lo[i] = lo[node.children[0]];
            }
        }
    }
    const double top = hi[tree.root];
    if (m.iso >= top)
        fail_expected(JsonPath("iso"), "a number below " + fmt_number(top) + ", the most the field can reach",
                      fmt_number(m.iso), " (there would be no surface)");
    if (m.iso < kMinIsoFraction * max_weight)
        fail_expected(JsonPath("iso"),
                      "a number of at least " + fmt_number(kMinIsoFraction * max_weight) +
                          " (1e-07 times the largest primitive weight)",
                      fmt_number(m.iso), " (the field is too flat there to find the surface)");
    if (m.iso >= max_weight)
        warnings.push_back("iso: " + fmt_number(m.iso) + " is not below the largest primitive weight (" +
                           fmt_number(max_weight) +
                           "): the surface is only where blended fields add up past it, and may be empty");
    else if (m.iso < kLowIsoFraction * max_weight)
        warnings.push_back("iso: " + fmt_number(m.iso) + " is below 1% of the largest primitive weight (" +
                           fmt_number(max_weight) +
                           "): the surface lies where the field flattens out at the edge of the primitives' "
                           "supports, and lines there may be lost or broken up");

    // A difference that removes a copy of its own base is empty.
    const std::vector<std::uint64_t> h = structure_hashes(tree);
    for (std::size_t i = 0; i < n; ++i) {
        const Node& node = tree.nodes[i];
        if (node.kind != NodeKind::difference) continue;
        for (std::size_t k = 1; k < node.children.size(); ++k) {
            const std::uint32_t a = node.children[0], b = node.children[k];
            if (h[a] == h[b] && same_structure(tree, a, b))
                fail_expected(paths(b), "a shape other than " + paths(a).str(), {},
                              " (subtracting a copy of the base leaves nothing)");
        }
    }

    // Bounds in the model's frame, and primitives much smaller than the model.
    const std::vector<Box> bounds = node_bounds(tree);
    const Box& world = bounds[tree.root];
    if (!bounded_box(world))
        fail_expected(paths(tree.root), "a model whose bounds stay within +-1e+07", {});
    // Scale of each node's frame relative to the model's (transforms only;
    // parents follow their children, so a reverse pass goes top-down).
    std::vector<double> scale(n, 1.0);
    for (std::size_t i = n; i-- > 0;) {
        const Node& node = tree.nodes[i];
        const double s = scale[i] * (node.kind == NodeKind::transform ? node.warp.scale : 1.0);
        for (auto c : node.children) scale[c] = s;
    }
    const double extent = world.empty() ? 0.0 : std::max({world.extent().x, world.extent().y, world.extent().z});
    std::size_t smallest = n, small_count = 0;
    double smallest_size = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
        const Node& node = tree.nodes[i];
        if (!is_primitive(node.kind) || node.prim.weight <= 0.0) continue;
        const double size = 2.0 * node.prim.radius * scale[i];
        if (size < kMinLength)
            fail_expected(paths(i).key("radius"), "a radius of at least 1e-06 in the model's frame",
                          fmt_number(0.5 * size) + " after the transforms' scales");
        if (size < kSmallPrimitiveFraction * extent) {
            ++small_count;
            if (size < smallest_size) smallest_size = size, smallest = i;
        }
    }
    if (smallest < n) {
        const double res = std::ceil(extent / (0.45 * 8.0 * smallest_size));
        warnings.push_back(paths(smallest).str() + ": the model spans " + fmt_number(extent) +
                           " but this primitive's support is only " + fmt_number(smallest_size) + " across" +
                           (small_count > 1 ? " (" + std::to_string(small_count - 1) + " more are small too)" : "") +
                           ": below --res " + fmt_number(res) +
                           " its surface is narrower than an eighth of a voxel and may be drawn incompletely");
    }
}

Camera read_camera(const Value& j, const Box& bounds, std::vector<std::string>& warnings) {
    const JsonPath path("camera");
    if (!j.is_object()) expected(path, "an object", j);
    check_keys(j, path, {"eye", "target", "up", "fov_deg", "width", "height", "orthographic", "ortho_height"},
               warnings);
    Camera cam = default_camera(bounds);
    if (auto it = j.find("eye")) cam.eye = vec3(*it, path.key("eye"));
    if (auto it = j.find("target")) cam.target = vec3(*it, path.key("target"));
    if (auto it = j.find("up")) cam.up = nonzero_vec3(*it, path.key("up"));
    if (auto it = j.find("fov_deg")) {
        cam.fov_deg = number(*it, path.key("fov_deg"));
        if (cam.fov_deg <= 0.0 || cam.fov_deg >= 180.0) expected(path.key("fov_deg"), "a number in (0, 180)", *it);
    }
    for (const char* key : {"width", "height"}) {
        if (auto it = j.find(key)) {
            if (!it->is_number_integer() || it->integer() <= 0 || it->integer() > kMaxImageSide)
                expected(path.key(key), "an integer in [1, " + std::to_string(kMaxImageSide) + "]", *it);
            (std::string(key) == "width" ? cam.width : cam.height) = static_cast<int>(it->integer());
        }
    }
    if (auto it = j.find("orthographic")) {
        if (!it->is_boolean()) expected(path.key("orthographic"), "true or false", *it);
        cam.orthographic = it->boolean();
    }
    if (auto it = j.find("ortho_height")) cam.ortho_height = length(*it, path.key("ortho_height"));
    const glm::dvec3 view = cam.target - cam.eye;
    if (glm::dot(view, view) <= 1e-24) fail_expected(path, "\"eye\" and \"target\" to differ", {});
    if (glm::length(glm::cross(glm::normalize(view), glm::normalize(cam.up))) < 1e-6)
        fail_expected(path.key("up"), "a vector not parallel to the view direction", {});
    return cam;
}

}  // namespace

ModelError::ModelError(const std::string& message) : ModelError({}, message, {}) {}

ModelError::ModelError(const std::string& json_path, const std::string& message, const std::string& expected,
                       const std::string& got)
    : std::runtime_error(printable(json_path.empty() ? message : json_path + ": " + message)),
      json_path_(printable(json_path)),
      message_(printable(message)),
      expected_(printable(expected)),
      got_(printable(got)) {}

std::string printable(std::string_view s) {
    static const char* kHex = "0123456789abcdef";
    std::string out;
    out.reserve(s.size());
    for (std::size_t i = 0; i < s.size();) {
        const auto c = static_cast<unsigned char>(s[i]);
        const std::size_t n = utf8_length(s, i);
        if (n == 0 || c < 0x20 || c == 0x7f) {
            out += "\\x";
            out += kHex[c >> 4];
            out += kHex[c & 15];
            ++i;
        } else if (n == 2 && c == 0xc2 && static_cast<unsigned char>(s[i + 1]) <= 0x9f) {
            const auto d = static_cast<unsigned char>(s[i + 1]);  // C1 control U+0080..U+009F
            out += "\\u00";
            out += kHex[d >> 4];
            out += kHex[d & 15];
            i += 2;
        } else {
            out.append(s.substr(i, n));
            i += n;
        }
    }
    return out;
}

std::vector<Box> node_bounds(const BlobTree& tree, double iso) {
    // Where the field may be positive (so where its surface can be, iso > 0);
    // with iso > 0, where it may reach iso.
    std::vector<Box> b(tree.nodes.size()), support;
    if (iso > 0.0) support = node_bounds(tree);
    std::vector<detail::TransformRun> runs(tree.nodes.size());
    for (std::size_t i = 0; i < tree.nodes.size(); ++i) {
        const Node& n = tree.nodes[i];
        switch (n.kind) {
        case NodeKind::blend:
        case NodeKind::ricci:
            // A sum (or a Ricci blend, at least the largest operand) reaches
            // iso where no operand does: where any may be positive.
            if (iso > 0.0) {
                b[i] = support[i];
                break;
            }
            [[fallthrough]];
        case NodeKind::union_:
            for (auto c : n.children) b[i].extend(b[c]);
            break;
        case NodeKind::intersection:
            b[i] = b[n.children[0]];
            for (auto c : n.children) b[i] = intersect(b[i], b[c]);
            break;
        case NodeKind::difference:
            b[i] = b[n.children[0]];
            break;
        default:
            if (is_primitive(n.kind)) {
                // w (1 − d²/R²)³ reaches iso within R √(1 − ∛(iso / w)) of the skeleton.
                if (n.prim.weight > 0.0 && iso < n.prim.weight) {
                    PrimitiveParams within = n.prim;
                    if (iso > 0.0) within.radius = n.prim.radius * std::sqrt(1.0 - std::cbrt(iso / n.prim.weight));
                    b[i] = detail::primitive_support(n.kind, within);
                }
            } else {
                const detail::CompiledWarp w = detail::compile_warp(n.kind, n.warp);
                const std::uint32_t c = n.children[0];
                if (n.kind == NodeKind::transform) {
                    runs[i] = detail::TransformRun::over(w, b[c], tree.nodes[c].kind == NodeKind::transform
                                                                      ? &runs[c]
                                                                      : nullptr);
                    b[i] = runs[i].bounds();
                } else {
                    b[i] = detail::warp_bounds(w, b[c]);
                }
            }
        }
    }
    return b;
}

LoadResult parse_model(std::string_view text, const LoadLimits& limits, std::string default_name) {
    LoadResult result;
    if (text.size() > limits.max_file_bytes)
        fail_model("file larger than " + std::to_string(limits.max_file_bytes) + " bytes (the size limit)");

    // Limits beyond what can be represented are clamped: node indices are
    // 32-bit, and the JSON depth count saturates.
    const std::size_t max_nodes = std::min<std::size_t>(limits.max_nodes, std::numeric_limits<std::uint32_t>::max());
    const std::size_t max_depth = limits.max_depth;
    // JSON values (keys included), so that memory follows the node limit
    // whatever the file holds besides nodes.
    const std::size_t max_values = max_nodes * kJsonValuesPerNode + kJsonValuesSlack;
    constexpr std::size_t kHuge = std::numeric_limits<std::size_t>::max();
    const std::size_t max_json_depth =
        max_depth > (kHuge - kJsonSlack) / kJsonLevelsPerNode ? kHuge : max_depth * kJsonLevelsPerNode + kJsonSlack;

    Document document;
    {
        DocumentBuilder builder(document, max_json_depth, max_depth, max_values, max_nodes);
        bool ok = false;
        try {
            ok = json::sax_parse(text, &builder);
        } catch (const std::bad_alloc&) {
            throw;
        } catch (const json::exception& e) {
            fail_model(std::string("invalid JSON: ") + e.what());
        }
        if (!ok) fail_model(builder.message().empty() ? "invalid JSON" : builder.message());
        builder.finish();
    }
    const Value doc(document, document.root);

    if (!doc.is_object()) fail_expected(JsonPath(), "a JSON object at the top level", describe(doc));
    for (std::size_t e = 0; e < doc.size(); ++e) {
        const std::string k(doc.key(e).str());
        if (k != "name" && k != "iso" && k != "root" && k != "camera" && k != "lights")
            result.warnings.push_back(printable(k + ": unknown key, ignored"));
    }

    Model& m = result.model;
    m.name = std::move(default_name);
    if (auto it = doc.find("name")) m.name = label(*it, JsonPath("name"));
    if (auto it = doc.find("iso")) m.iso = positive(*it, JsonPath("iso"));
    auto root = doc.find("root");
    if (!root) throw ModelError({}, "missing key \"root\" (expected the BlobTree's root node)", "the BlobTree's root node");
    TreeReader reader(max_depth, max_nodes, result.warnings);
    std::size_t objects = 0;  // an upper bound of the node count, to reserve for
    for (const Document::Item& it : document.items) objects += it.type == Document::Type::object;
    m.tree.root = reader.read(*root, m.tree, objects);
    check_tree(m, result.warnings);

    const Box bounds = node_bounds(m.tree)[m.tree.root];
    if (auto it = doc.find("camera")) {
        m.camera = read_camera(*it, bounds, result.warnings);
        m.camera_given = true;
    } else {
        m.camera = default_camera(bounds);
    }
    if (auto it = doc.find("lights")) {
        if (!it->is_array() || it->size() > kMaxLights)
            expected(JsonPath("lights"), "an array of at most " + std::to_string(kMaxLights) + " lights", *it);
        for (std::size_t i = 0; i < it->size(); ++i) {
            const JsonPath path = JsonPath("lights").index(i);
            const Value& l = (*it)[i];
            if (!l.is_object()) expected(path, "an object with \"position\"", l);
            check_keys(l, path, {"position"}, result.warnings);
            m.lights.push_back(
                Light{vec3(require(l, path, "position", "an array of 3 numbers"), path.key("position"))});
        }
    }
    if (m.lights.empty()) m.lights.push_back(default_light(m.camera));
    if (result.warnings.size() > kMaxWarnings) {
        const std::size_t more = result.warnings.size() - kMaxWarnings;
        result.warnings.resize(kMaxWarnings);
        result.warnings.push_back(std::to_string(more) + " more warnings not shown");
    }
    return result;
}

LoadResult load_model_file(const std::string& path, const LoadLimits& limits) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw ModelError("cannot read file: no such regular file");
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) throw ModelError("cannot read file: " + ec.message());
    if (size > limits.max_file_bytes)
        throw ModelError("file larger than " + std::to_string(limits.max_file_bytes) + " bytes (the size limit)");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ModelError("cannot read file");
    std::string text(static_cast<std::size_t>(size), '\0');
    in.read(text.data(), static_cast<std::streamsize>(size));
    if (static_cast<std::size_t>(in.gcount()) != size) throw ModelError("cannot read file: it changed while read");
    return parse_model(text, limits, std::filesystem::path(path).stem().string());
}

}  // namespace smarticles::field
