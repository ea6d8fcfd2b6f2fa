// SPDX-License-Identifier: MIT
// The builder's edge sort (api/src/kdtree_edge_sort.hpp) against std::sort
// itself: the same permutation, equal keys included, on inputs full of ties,
// presorted, reversed, and McIlroy's adversary against median-of-three
// quicksort (which drives introsort into its heap-sort fallback).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "../../api/src/kdtree_edge_sort.hpp"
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
