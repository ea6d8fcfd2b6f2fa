// SPDX-License-Identifier: MIT
// fpgray-explore --render-threads: the order of a one-thread dump's rays
// under T pbrt render threads, against orders worked out by hand from
// pbrt-v3's ParallelFor2D (tiles handed out in index order to the first
// free thread) with threads asking one ray each per turn; and tiles.txt's
// reader on good and broken files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "render_threads.hpp"

using fpgex::read_tile_starts;
using fpgex::render_thread_order;
using V = std::vector<size_t>;

TEST(RenderThreads, OneThreadKeepsTheDumpsOrder)
{
    V id(10);
    std::iota(id.begin(), id.end(), size_t(0));
    EXPECT_EQ(render_thread_order({0, 3, 7}, 10, 1), id);
    EXPECT_EQ(render_thread_order({}, 10, 1), id);
}

TEST(RenderThreads, TwoThreadsTakeTurnsAndTheFreeOneTakesTheNextTile)
{
    // tiles A = 0,1  B = 2,3,4  C = 5. Turn 1: A0 B2; turn 2: A1 (A done,
    // this thread takes C) B3; turn 3: C5 (done, no tile left) B4.
    EXPECT_EQ(render_thread_order({0, 2, 5}, 6, 2), (V{0, 2, 1, 3, 5, 4}));
}

TEST(RenderThreads, ThreeThreadsOverFourTiles)
{
    // A = 0,1,2  B = 3  C = 4,5  D = 6,7,8,9
    // turn 1: A0 B3 (B done -> D) C4; turn 2: A1 D6 C5 (C done, none left);
    // turn 3: A2 (done) D7; turn 4: D8; turn 5: D9
    EXPECT_EQ(render_thread_order({0, 3, 4, 6}, 10, 3), (V{0, 3, 4, 1, 6, 5, 2, 7, 8, 9}));
}

TEST(RenderThreads, RaysBeforeTheFirstTileAndEmptyTilesAreTilesOrNothing)
{
    // rays 0,1 before the first mark are a tile; the mark at 2 twice is an
    // empty tile; tiles: P = 0,1  A = 2,3  B = 4
    EXPECT_EQ(render_thread_order({2, 2, 4}, 5, 2), (V{0, 2, 1, 3, 4}));
    EXPECT_TRUE(render_thread_order({0}, 0, 4).empty());
}

TEST(RenderThreads, MoreThreadsThanTilesIsEveryTileAtOnce)
{
    // A = 0,1,2  B = 3,4: with 16 threads both run from the start
    EXPECT_EQ(render_thread_order({0, 3}, 5, 16), (V{0, 3, 1, 4, 2}));
}

TEST(RenderThreads, EveryRayOnceAndEachTileInItsOwnOrder)
{
    // a large irregular case: a permutation that keeps each tile's order
    V starts;
    size_t n = 0;
    for (size_t k = 0; k < 300; ++k) {
        starts.push_back(n);
        n += (k * 37) % 101;  // some tiles empty
    }
    const V order = render_thread_order(starts, n, 16);
    ASSERT_EQ(order.size(), n);
    V sorted = order;
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 0; i < n; ++i)
        ASSERT_EQ(sorted[i], i);
    std::vector<long> last(starts.size(), -1);
    for (size_t r : order) {
        const size_t tile = size_t(std::upper_bound(starts.begin(), starts.end(), r) -
                                   starts.begin()) - 1;
        ASSERT_GT(long(r), last[tile]);
        last[tile] = long(r);
    }
}

namespace {

std::string write_file(const std::string &text)
{
    char name[] = "/tmp/fpgray-tiles-XXXXXX";
    const int fd = mkstemp(name);
    close(fd);
    std::ofstream(name) << text;
    return name;
}

}  // namespace

TEST(RenderThreads, ReadsTheDumpsTileMarks)
{
    const std::string f = write_file(
        "# fpgray tiles: first_intersect_ray first_occlusion_ray x0 y0 x1 y1\n"
        "0 0 0 0 16 16\n7 3 16 0 32 16\n\n7 9 32 0 40 16\n12 20 0 16 16 32\n");
    EXPECT_EQ(read_tile_starts(f, 12), (V{0, 7, 7, 12}));
    std::remove(f.c_str());
}

TEST(RenderThreads, RefusesBrokenTileMarksWithTheLine)
{
    const auto message = [](const std::string &text, size_t nrays) {
        const std::string f = write_file(text);
        std::string what;
        try {
            read_tile_starts(f, nrays);
        } catch (const std::runtime_error &e) {
            what = e.what();
        }
        std::remove(f.c_str());
        return what;
    };
    EXPECT_NE(message("0 0 0 0 16\n", 10).find(":1: expected six numbers"), std::string::npos);
    EXPECT_NE(message("0 0 0 0 16 16 5\n", 10).find(":1: expected six"), std::string::npos);
    EXPECT_NE(message("-1 0 0 0 16 16\n", 10).find(":1: expected six"), std::string::npos);
    EXPECT_NE(message("0 0 0 0 16 16\n11 0 0 0 1 1\n", 10).find(":2: ray 11 is past"),
              std::string::npos);
    EXPECT_NE(message("5 0 0 0 1 1\n4 0 0 0 1 1\n", 10).find(":2: the tiles' first rays decrease"),
              std::string::npos);
    EXPECT_THROW(read_tile_starts("/nonexistent/tiles.txt", 1), std::runtime_error);
}
