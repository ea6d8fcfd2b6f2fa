// SPDX-License-Identifier: MIT
// sort_edges (kdtree_edge_sort.hpp) on the build's spare threads: the same
// permutation, so the same tree.
//
// Introsort partitions [first, last) at a cut and then sorts the two sides,
// each within its own places: what is done to one side cannot change the
// other. So the right side may be sorted on another thread while this one
// sorts the left, and every comparison and swap is still the one libstdc++'s
// std::sort makes, in each side's own order. The first partition of a range
// stays on one thread (one pass over it); from there on both cores sort.
#ifndef FPGRAY_KDTREE_EDGE_SORT_PARALLEL_HPP
#define FPGRAY_KDTREE_EDGE_SORT_PARALLEL_HPP

#include <cstddef>

#include "kdtree_build_threads.hpp"
#include "kdtree_edge_sort.hpp"

namespace fpgray {
namespace detail {

// Sides shorter than this are sorted where they are (sorting 16k edges takes
// about a millisecond, a task's hand-over a few microseconds).
constexpr ptrdiff_t kParallelSortMin = ptrdiff_t(1) << 14;

// partition_edges, handing right sides of fork_min or more edges to idle
// threads.
inline void partition_edges_parallel(EdgeKey *first, EdgeKey *last, int depth_limit,
                                     BuildThreads &threads, ptrdiff_t fork_min)
{
    constexpr int kMaxForks = 8;
    struct Side {
        EdgeKey *first, *last;
        int depth_limit;
        BuildThreads *threads;
        ptrdiff_t fork_min;
        void operator()(int)
        {
            partition_edges_parallel(first, last, depth_limit, *threads, fork_min);
        }
    };
    Side sides[kMaxForks];
    BuildTask forks[kMaxForks];
    int n_forks = 0;
    for (;;) {
        if (last - first < fork_min || last - first <= kSortRun || depth_limit == 0) {
            // one thread from here (at depth_limit 0: libstdc++'s heap sort)
            partition_edges(first, last, depth_limit);
            break;
        }
        --depth_limit;
        move_median_to_first(first, first + 1, first + (last - first) / 2, last - 1);
        EdgeKey *lo = hoare_partition(first, last);
        if (last - lo >= fork_min && n_forks < kMaxForks && threads.take()) {
            sides[n_forks] = Side{lo, last, depth_limit, &threads, fork_min};
            forks[n_forks].set(sides[n_forks]);
            threads.post(forks[n_forks]);
            ++n_forks;
        } else {
            partition_edges_parallel(lo, last, depth_limit, threads, fork_min);
        }
        last = lo;
    }
    for (int i = 0; i < n_forks; ++i)
        threads.wait(forks[i]);
}

// The permutation std::sort(first, last, edge_less) of libstdc++ makes.
inline void sort_edges_parallel(EdgeKey *first, EdgeKey *last, BuildThreads &threads,
                                ptrdiff_t fork_min = kParallelSortMin)
{
    if (last - first < 2)
        return;
    const int lg = 63 - __builtin_clzll(uint64_t(last - first));
    partition_edges_parallel(first, last, 2 * lg, threads, fork_min);
}

}  // namespace detail
}  // namespace fpgray

#endif
