// SPDX-License-Identifier: MIT
// A one-thread pbrt-fpgray dump's rays in the order several pbrt render
// threads would have asked them (fpgray-explore --render-threads).
//
// pbrt-v3 renders an image tile by tile: ParallelFor2D hands the tiles out
// one at a time, in index order, to whichever render thread is free, and
// each thread traces its tile's rays in order. A dump written by one
// thread holds the tiles one after the other (tiles.txt says where each
// begins); a dump written by T threads, which the thesis' host would have
// made with pbrt's default thread count, interleaves the rays of the T
// tiles in progress. This model of it: T threads that each ask one ray per
// turn, in turn, and take the next tile as soon as theirs is done.
#ifndef FPGRAY_EXPLORE_RENDER_THREADS_HPP
#define FPGRAY_EXPLORE_RENDER_THREADS_HPP

#include <cstddef>
#include <string>
#include <vector>

namespace fpgex {

// The first intersect ray of each tile, from a dump's tiles.txt (lines
// "first_intersect_ray first_occlusion_ray x0 y0 x1 y1", '#' comments).
// Throws std::runtime_error naming the file and the line when a line is
// malformed, the starts decrease, or a start lies past nrays.
std::vector<size_t> read_tile_starts(const std::string &path, size_t nrays);

// The order of the rays 0 .. nrays-1 under `threads` render threads: the
// result's k-th entry is the index of the k-th ray asked. Rays before the
// first start form a tile of their own, as do the rays of each start up to
// the next; empty tiles are skipped. One thread gives 0, 1, 2, ...
std::vector<size_t> render_thread_order(const std::vector<size_t> &tile_starts, size_t nrays,
                                        unsigned threads);

}  // namespace fpgex

#endif
