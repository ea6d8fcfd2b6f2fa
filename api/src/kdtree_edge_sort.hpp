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
// is the one libstdc++ makes, so the result is the same permutation; the
// time goes elsewhere: the partitions find their swaps without a branch on
// the data (hoare_partition below), and each run is sorted by a sorting
// network (kdtree_edge_small_sort.hpp), which for a stable sort's result is
// the same as the insertion sort. tests/api/test_edge_sort.cpp checks the
// result against std::sort's on inputs full of ties,
// tests/api/test_builder_identity.cpp whole trees on every mesh.
#ifndef FPGRAY_KDTREE_EDGE_SORT_HPP
#define FPGRAY_KDTREE_EDGE_SORT_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>

#include "kdtree_edge_keys.hpp"
#include "kdtree_edge_small_sort.hpp"

namespace fpgray {
namespace detail {

inline uint64_t edge_rank(EdgeKey e) { return e >> kEdgeCompareShift; }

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

// libstdc++'s __unguarded_partition around *first (its median of three):
//   for (;;) { while (*lo < pivot) ++lo; --hi; while (pivot < *hi) --hi;
//              if (!(lo < hi)) return lo; swap(*lo, *hi); ++lo; }
// made without a branch on the data. Its k-th swap exchanges L[k], the k-th
// place from the left whose edge is >= pivot, with R[k], the k-th from the
// right whose edge is <= pivot, both as the input has them, while
// L[k] < R[k]: neither scan has yet reached a place a swap changed. Once
// L[k+1] >= R[k+1] the loop returns min(L[k+1], R[k]) (the left scan stops
// at the next stop, or at R[k], which now holds an edge >= pivot). So the
// stops can be listed first, by a loop without branches, and the swaps made
// after: the same swaps in the same order, the same cut. Long ranges go in
// blocks of kPartBlock places from each side (Edelkamp and Weiss,
// BlockQuicksort, 2016), pairing the blocks' stops in order; the last
// (fewer than 4 * kPartBlock places) is listed whole.
constexpr ptrdiff_t kPartBlock = 64;

// The loop above from the state lo, hi: every place in [lo, hi) as the input
// has it; lo[-1] and *hi (unless hi is the end of the whole range) hold
// edges that stop the scans. hi - lo < 256. Both lists of stops are made in
// one pass from the left (each edge loaded once, the two counts two
// independent chains): the k-th stop from the right is the k-th from the
// end of the right stops listed from the left.
inline EdgeKey *hoare_partition_tail(EdgeKey *lo, EdgeKey *hi, uint64_t pivot)
{
    const int m = int(hi - lo);
    uint8_t stop_l[256], stop_r[256];
    int n_l = 0, n_r = 0;
    for (int i = 0; i < m; ++i) {
        const uint64_t rank = edge_rank(lo[i]);
        stop_l[n_l] = uint8_t(i);
        n_l += !(rank < pivot);
        stop_r[n_r] = uint8_t(i);
        n_r += !(pivot < rank);
    }
    const int n = std::min(n_l, n_r);
    int k = 0;
    for (; k < n && stop_l[k] < stop_r[n_r - 1 - k]; ++k)
        std::swap(lo[stop_l[k]], lo[stop_r[n_r - 1 - k]]);
    const int next_l = k < n_l ? stop_l[k] : m;
    const int last_r = k > 0 ? stop_r[n_r - k] : m;
    return lo + std::min(next_l, last_r);
}

inline EdgeKey *hoare_partition(EdgeKey *first, EdgeKey *last)
{
    const uint64_t pivot = edge_rank(*first);
    EdgeKey *l = first + 1, *r = last;  // [l, r): not yet scanned
    uint8_t off_l[kPartBlock], off_r[kPartBlock];
    int n_l = 0, n_r = 0, s_l = 0, s_r = 0;
    EdgeKey *base_l = l, *base_r = r;
    while (r - l >= 2 * kPartBlock) {
        if (n_l == 0) {
            base_l = l;
            s_l = 0;
            for (int i = 0; i < kPartBlock; ++i) {
                off_l[n_l] = uint8_t(i);
                n_l += !(edge_rank(l[i]) < pivot);
            }
            l += kPartBlock;
        }
        if (n_r == 0) {
            base_r = r - 1;
            s_r = 0;
            for (int i = 0; i < kPartBlock; ++i) {
                off_r[n_r] = uint8_t(i);
                n_r += !(pivot < edge_rank(r[-1 - i]));
            }
            r -= kPartBlock;
        }
        const int n = std::min(n_l, n_r);
        for (int k = 0; k < n; ++k)
            std::swap(base_l[off_l[s_l + k]], base_r[-ptrdiff_t(off_r[s_r + k])]);
        n_l -= n;
        n_r -= n;
        s_l += n;
        s_r += n;
    }
    // The loop's state as if it had made these swaps: its left scan would
    // pass every place up to the first stop not yet swapped (or l), its
    // right scan down to the first such stop (or r - 1).
    EdgeKey *lo = n_l > 0 ? base_l + off_l[s_l] : l;
    EdgeKey *hi = n_r > 0 ? base_r - off_r[s_r] + 1 : r;
    return hoare_partition_tail(lo, hi, pivot);
}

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
        EdgeKey *lo = hoare_partition(first, last);
        partition_edges(lo, last, depth_limit);
        last = lo;
    }
    // libstdc++ insertion-sorts the whole array once partitioning is done;
    // no edge crosses the boundary of a run (the runs left of a cut hold
    // nothing greater than those right of it, and insertion sort moves an
    // edge only past greater ones), so sorting each run stably as it is
    // left, while it is in the cache, puts every edge where that does
    small_sort_edges(first, last);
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
