// SPDX-License-Identifier: MIT
// The builder's edge sort (api/src/kdtree_edge_sort.hpp) against std::sort
// itself: the same permutation, equal keys included, on inputs full of ties,
// presorted, reversed, and McIlroy's adversary against median-of-three
// quicksort (which drives introsort into its heap-sort fallback); the
// sorting network that sorts its short runs (kdtree_edge_small_sort.hpp)
// by the 0-1 principle and against std::stable_sort; the same sort on
// several threads (kdtree_edge_sort_parallel.hpp) against std::sort.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "../../api/src/kdtree_edge_small_sort.hpp"
#include "../../api/src/kdtree_edge_sort.hpp"
#include "../../api/src/kdtree_edge_sort_parallel.hpp"
#include "rng.hpp"

using fpgray::detail::EdgeKey;

namespace {

// An edge whose compared bits hold rank, and whose primitive bits say where
// it started: a permutation that differs shows in the primitive bits.
std::vector<EdgeKey> edges_of(const std::vector<uint32_t> &ranks)
{
    std::vector<EdgeKey> e(ranks.size());
    for (size_t i = 0; i < ranks.size(); ++i)
        e[i] = (EdgeKey(ranks[i]) << fpgray::detail::kEdgeCompareShift) | EdgeKey(i);
    return e;
}

void expect_same_as_std_sort(const std::vector<uint32_t> &ranks, const char *what)
{
    std::vector<EdgeKey> mine = edges_of(ranks), theirs = mine;
    fpgray::detail::sort_edges(mine.data(), mine.data() + mine.size());
    std::sort(theirs.begin(), theirs.end(),
              [](EdgeKey a, EdgeKey b) { return fpgray::detail::edge_less(a, b); });
    ASSERT_EQ(mine, theirs) << what << ", " << ranks.size() << " edges";
}

// The parallel sort on 1 + spare threads, sides from fork_min edges on
// handed to the others, against std::sort; every thread idle again after.
void expect_parallel_same_as_std_sort(const std::vector<uint32_t> &ranks, int spare,
                                      ptrdiff_t fork_min, const char *what)
{
    std::vector<EdgeKey> mine = edges_of(ranks), theirs = mine;
    fpgray::detail::BuildThreads threads(unsigned(1 + spare));
    fpgray::detail::sort_edges_parallel(mine.data(), mine.data() + mine.size(), threads, fork_min);
    std::sort(theirs.begin(), theirs.end(),
              [](EdgeKey a, EdgeKey b) { return fpgray::detail::edge_less(a, b); });
    ASSERT_EQ(mine, theirs) << what << ", " << ranks.size() << " edges, " << spare
                            << " spare threads, forks from " << fork_min;
    ASSERT_EQ(threads.spare(), spare) << what << ": threads not given back, or given twice";
}

// McIlroy, "A killer adversary for quicksort" (1999): values fixed lazily as
// the sort compares, so that every pivot is nearly the smallest.
std::vector<uint32_t> quicksort_adversary(size_t n)
{
    const uint32_t gas = uint32_t(n);
    std::vector<uint32_t> val(n, gas);
    uint32_t solid = 0;
    size_t candidate = 0;
    std::vector<size_t> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](size_t x, size_t y) {
        if (val[x] == gas && val[y] == gas)
            val[x == candidate ? x : y] = solid++;
        if (val[x] == gas)
            candidate = x;
        else if (val[y] == gas)
            candidate = y;
        return val[x] < val[y];
    });
    return val;
}

}  // namespace

TEST(EdgeSort, SamePermutationAsStdSort)
{
    fpgtest::Rng rng(7);
    for (size_t n = 0; n <= 70; ++n)
        for (uint32_t distinct : {1u, 2u, 5u, 1000u}) {
            std::vector<uint32_t> r(n);
            for (auto &x : r)
                x = rng.below(distinct);
            expect_same_as_std_sort(r, "random, few distinct");
        }
    for (size_t n : {1000, 65536, 300001})
        for (uint32_t distinct : {1u, 3u, 100u, 1u << 30}) {
            std::vector<uint32_t> r(n);
            for (auto &x : r)
                x = rng.below(distinct);
            expect_same_as_std_sort(r, "random");
            std::sort(r.begin(), r.end());
            expect_same_as_std_sort(r, "sorted");
            std::reverse(r.begin(), r.end());
            expect_same_as_std_sort(r, "reversed");
            for (size_t i = 0; i < n / 2; ++i)
                r[i] = r[n - 1 - i];
            expect_same_as_std_sort(r, "organ pipe");
        }
    for (size_t n : {100, 5000, 40000})
        expect_same_as_std_sort(quicksort_adversary(n), "quicksort adversary");
}

TEST(EdgeSort, ParallelSortSamePermutationAsStdSort)
{
    fpgtest::Rng rng(5);
    for (int spare : {1, 3})
        for (ptrdiff_t fork_min : {ptrdiff_t(2), ptrdiff_t(300), ptrdiff_t(5000)}) {
            for (size_t n : {0, 1, 16, 17, 100, 5000, 70001})
                for (uint32_t distinct : {1u, 4u, 1u << 30}) {
                    std::vector<uint32_t> r(n);
                    for (auto &x : r)
                        x = rng.below(distinct);
                    expect_parallel_same_as_std_sort(r, spare, fork_min, "random");
                    std::sort(r.begin(), r.end());
                    expect_parallel_same_as_std_sort(r, spare, fork_min, "sorted");
                }
            // the depth limit carried into the forked sides: the adversary
            // reaches the heap sort on one of them
            for (size_t n : {5000, 40000}) {
                std::vector<uint32_t> r = quicksort_adversary(n);
                expect_parallel_same_as_std_sort(r, spare, fork_min, "quicksort adversary");
                for (auto &x : r)
                    x /= 2;  // ties, whose order the heap sort decides
                expect_parallel_same_as_std_sort(r, spare, fork_min, "adversary, halved");
            }
        }
    // the builder's own threshold, on an input long enough to fork at it
    std::vector<uint32_t> r(300001);
    for (auto &x : r)
        x = rng.below(1000);
    expect_parallel_same_as_std_sort(r, 1, fpgray::detail::kParallelSortMin, "random");
}

// A comparator network sorts every input if it sorts every input of 0s and
// 1s (Knuth, TAOCP 5.3.4): all 2^16 of them, and for the prefixes that sort
// 4 and 8 places, all of theirs.
template <int Places, int Comparators>
void expect_network_sorts_all_zero_one_inputs()
{
    for (uint32_t bits = 0; bits < (1u << Places); ++bits) {
        uint64_t keys[Places];
        for (int i = 0; i < Places; ++i)
            keys[i] = (bits >> i) & 1;
        fpgray::detail::run_network<Places, Comparators>(keys);
        ASSERT_TRUE(std::is_sorted(keys, keys + Places)) << Places << " places, input " << bits;
    }
}

TEST(EdgeSort, RunNetworkSortsEveryZeroOneInput)
{
    expect_network_sorts_all_zero_one_inputs<4, 5>();
    expect_network_sorts_all_zero_one_inputs<8, 19>();
    expect_network_sorts_all_zero_one_inputs<16, 63>();
}

TEST(EdgeSort, ShortRunsSortedStably)
{
    fpgtest::Rng rng(11);
    for (size_t n = 0; n <= 16; ++n)
        for (uint32_t distinct : {1u, 2u, 3u, 7u, 1000u})
            for (int rep = 0; rep < 200; ++rep) {
                std::vector<uint32_t> r(n);
                for (auto &x : r)
                    x = rng.below(distinct);
                std::vector<EdgeKey> mine = edges_of(r), theirs = mine;
                fpgray::detail::small_sort_edges(mine.data(), mine.data() + n);
                std::stable_sort(theirs.begin(), theirs.end(), [](EdgeKey a, EdgeKey b) {
                    return fpgray::detail::edge_less(a, b);
                });
                ASSERT_EQ(mine, theirs) << n << " edges, " << distinct << " distinct";
            }
}
