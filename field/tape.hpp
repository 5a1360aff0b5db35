#pragma once
// The BlobTree compiled to a flat, immutable instruction array (libfive's
// Tape): a postfix walk with explicit warp push/pop, so that evaluators run a
// switch over opcodes instead of chasing pointers. A Tape may cover the whole
// tree or only the nodes that are active in a region (a pruned tape): a
// subtree none of whose primitives reaches the region evaluates to 0 there
// (every operator maps all-zero operands to 0 because iso > 0), so the pruned
// tape gives the same value and gradient as the whole one inside the region.

#include <cstdint>
#include <vector>

namespace smarticles::field {

enum class Opcode : std::uint8_t {
    prim,         ///< push one primitive's value
    point_blend,  ///< push the sum of `count` point primitives stored SoA from `arg`
    point_union,  ///< push the largest of `count` point primitives stored SoA from `arg`, as its own node
    blend, union_, intersection, difference, ricci,
    warp_push, warp_pop,
};

/// One instruction. `count` operands are popped from the value stack by
/// operators; `arg` indexes the primitive or warp tables (operators: the
/// Ricci exponent table); `node` is the tree node (preorder index) whose
/// value the instruction pushes, the same in every pruned tape, so that the
/// operand a union, intersection or difference selects is known by its
/// node wherever it is evaluated (Sample::part).
struct Instruction {
    Opcode op;
    std::uint8_t flags = 0;
    std::uint32_t arg = 0;
    std::uint32_t count = 0;
    std::uint32_t node = 0;
};

/// Instruction flags of pruned operators.
inline constexpr std::uint8_t kHasInactive = 1;   ///< an omitted operand (value 0) takes part
inline constexpr std::uint8_t kBaseInactive = 2;  ///< difference: the base child is omitted (value 0)

/// Point primitives of point_blend and point_union instructions, structure
/// of arrays, so that the commonest kernels (a blend or a union of spheres)
/// are one tight loop each.
struct PointBlock {
    std::vector<double> x, y, z, r2, inv_r2, weight;
    std::vector<std::uint32_t> primitive;
    std::vector<std::uint32_t> node;  ///< each point's tree node (preorder index)

    [[nodiscard]] std::size_t size() const { return x.size(); }
    void reserve(std::size_t n) {
        for (std::vector<double>* v : {&x, &y, &z, &r2, &inv_r2, &weight}) v->reserve(n);
        primitive.reserve(n);
        node.reserve(n);
    }
};

/// @brief An immutable instruction array with its stack needs.
struct Tape {
    std::vector<Instruction> code;
    PointBlock points;
    std::uint32_t max_values = 0;  ///< deepest value stack
    std::uint32_t max_points = 1;  ///< deepest point stack (1 + warp nesting)
    std::uint32_t primitives = 0;  ///< primitive instructions on the tape

    [[nodiscard]] bool empty() const { return code.empty(); }
};

}  // namespace smarticles::field
