// SPDX-License-Identifier: MIT
// One edge of pbrt-v3's SAH sweep (BoundEdge: position t, primitive, start or
// end) packed into 64 bits, so the per-node sort moves 8 bytes and compares
// integers instead of moving 12 and comparing floats.
//
//   bit 62..31  t as an order-preserving unsigned integer (-0 taken as +0)
//   bit 30      type: 0 start, 1 end
//   bit 29      t was -0.0f (kept so the split plane keeps its sign bit)
//   bit 28..0   primitive number (compile_scene allows < 2^29 triangles)
//
// Bits 62..30 compare exactly as pbrt's comparator does: by t, and at equal
// t (-0 == +0) start before end; edge_less() looks at those bits only. Since
// std::sort's sequence of comparisons and moves depends only on the outcomes
// of the comparisons, sorting these keys with edge_less() leaves the edges in
// the same order as sorting pbrt's BoundEdge array, ties (equal t and type)
// included, which decide the order of primitives in the leaves.
#ifndef FPGRAY_KDTREE_EDGE_KEYS_HPP
#define FPGRAY_KDTREE_EDGE_KEYS_HPP

#include <cstdint>
#include <cstring>

namespace fpgray {
namespace detail {

using EdgeKey = uint64_t;

constexpr int kEdgeCompareShift = 30;
constexpr EdgeKey kEdgeEnd = EdgeKey(1) << 30;
constexpr EdgeKey kEdgeNegZero = EdgeKey(1) << 29;
constexpr uint32_t kEdgePrimMask = (uint32_t(1) << 29) - 1;
constexpr uint64_t kMaxEdgePrims = uint64_t(kEdgePrimMask) + 1;

inline uint32_t float_order_bits(float t)
{
    uint32_t u;
    if (t == 0)
        t = 0;  // -0 sorts as +0, as t == t' says in pbrt's comparator
    std::memcpy(&u, &t, 4);
    return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

inline EdgeKey make_edge(float t, uint32_t prim, bool end)
{
    uint32_t u;
    std::memcpy(&u, &t, 4);
    return (EdgeKey(float_order_bits(t)) << 31) | (end ? kEdgeEnd : 0) |
           (u == 0x80000000u ? kEdgeNegZero : 0) | prim;
}

// t's bits 62..31: compares as float_order_bits(t) does
inline uint32_t edge_order_bits(EdgeKey e) { return uint32_t(e >> 31); }
inline bool edge_is_end(EdgeKey e) { return (e & kEdgeEnd) != 0; }
inline int edge_end_bit(EdgeKey e) { return int(e >> 30) & 1; }  // 1 end, 0 start
inline int edge_prim(EdgeKey e) { return int(uint32_t(e) & kEdgePrimMask); }

inline float edge_t(EdgeKey e)
{
    const uint32_t o = uint32_t(e >> 31);
    uint32_t u = (o & 0x80000000u) ? (o & 0x7fffffffu) : ~o;
    if (e & kEdgeNegZero)
        u = 0x80000000u;
    float t;
    std::memcpy(&t, &u, 4);
    return t;
}

// pbrt's comparator: e0.t == e1.t ? e0.type < e1.type : e0.t < e1.t
inline bool edge_less(EdgeKey a, EdgeKey b)
{
    return (a >> kEdgeCompareShift) < (b >> kEdgeCompareShift);
}

}  // namespace detail
}  // namespace fpgray

#endif
