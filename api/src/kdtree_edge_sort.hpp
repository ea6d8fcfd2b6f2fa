// SPDX-License-Identifier: MIT
// Sorting a node's edges into the order pbrt-v3 gets from std::sort.
//
// pbrt sorts with std::sort, which does not say in what order it leaves
// equal edges (same t, same type); that order is the order of the
// primitives in the leaves, so the card's image depends on it. This is the
// sort of GCC's libstdc++ (the C++ library of Debian, and of the builder
// before issue 12) done step by step as it does it: introsort's partition
// phase (median of three moved to the front, Hoare partition, the right
// part first, heap sort below the depth limit) down to runs of 16 or fewer,
// then insertion sort, with the same result. Every comparison and every swap
// is the one libstdc++ makes, so the result is the same permutation. It is
// faster only where libstdc++ spends its time on our 8-byte keys: its
// insertion sort moves a run with a call to memmove per element, here the
// loop shifts in place. tests/api/test_builder_identity.cpp checks the
// result against std::sort's on every mesh and on inputs full of ties.
#ifndef FPGRAY_KDTREE_EDGE_SORT_HPP
#define FPGRAY_KDTREE_EDGE_SORT_HPP

#include <algorithm>
#include <cstddef>
#include <utility>

#include "kdtree_edge_keys.hpp"

namespace fpgray {
namespace detail {

inline uint64_t edge_rank(EdgeKey e) { return e >> kEdgeCompareShift; }

// Stable: an edge moves left only past edges that compare greater.
inline void insertion_sort_edges(EdgeKey *first, EdgeKey *last)
{
    for (EdgeKey *i = first + 1; i < last; ++i) {
        const EdgeKey v = *i;
        const uint64_t r = edge_rank(v);
        EdgeKey *j = i;
        while (j > first && r < edge_rank(j[-1])) {
            *j = j[-1];
            --j;
        }
        *j = v;
    }
}

// libstdc++'s median of *a, *b, *c swapped to *result, same comparisons
inline void move_median_to_first(EdgeKey *result, EdgeKey *a, EdgeKey *b, EdgeKey *c)
{
    if (edge_less(*a, *b)) {
        if (edge_less(*b, *c))
            std::swap(*result, *b);
        else if (edge_less(*a, *c))
            std::swap(*result, *c);
        else
            std::swap(*result, *a);
    } else if (edge_less(*a, *c)) {
        std::swap(*result, *a);
    } else if (edge_less(*b, *c)) {
        std::swap(*result, *c);
    } else {
        std::swap(*result, *b);
    }
}

constexpr ptrdiff_t kSortRun = 16;  // libstdc++'s _S_threshold

inline void partition_edges(EdgeKey *first, EdgeKey *last, int depth_limit)
{
    while (last - first > kSortRun) {
        if (depth_limit == 0) {
            // libstdc++ falls back to heap sort here; this is its heap sort
            std::partial_sort(first, last, last,
                              [](EdgeKey a, EdgeKey b) { return edge_less(a, b); });
            return;
        }
        --depth_limit;
        move_median_to_first(first, first + 1, first + (last - first) / 2, last - 1);
        // Hoare partition around *first; the median guards both scans
        const uint64_t pivot = edge_rank(*first);
        EdgeKey *lo = first + 1, *hi = last;
        for (;;) {
            while (edge_rank(*lo) < pivot)
                ++lo;
            --hi;
            while (pivot < edge_rank(*hi))
                --hi;
            if (!(lo < hi))
                break;
            std::swap(*lo, *hi);
            ++lo;
        }
        partition_edges(lo, last, depth_limit);
        last = lo;
    }
    // libstdc++ insertion-sorts the whole array once partitioning is done;
    // no edge crosses the boundary of a run (the runs left of a cut hold
    // nothing greater than those right of it), so sorting each run as it
    // is left, while it is in the cache, puts every edge where that does
    insertion_sort_edges(first, last);
}

// The permutation std::sort(first, last, edge_less) of libstdc++ makes.
inline void sort_edges(EdgeKey *first, EdgeKey *last)
{
    if (last - first < 2)
        return;
    const int lg = 63 - __builtin_clzll(uint64_t(last - first));
    partition_edges(first, last, 2 * lg);
}

}  // namespace detail
}  // namespace fpgray

#endif
