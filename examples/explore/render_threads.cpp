// SPDX-License-Identifier: MIT
#include "render_threads.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace fpgex {

std::vector<size_t> read_tile_starts(const std::string &path, size_t nrays)
{
    std::ifstream in(path);
    if (!in)
        throw std::runtime_error(path + ": cannot open (a pbrt-fpgray dump's tiles.txt)");
    std::vector<size_t> starts;
    std::string line;
    for (size_t lineno = 1; std::getline(in, line); ++lineno) {
        if (line.empty() || line[0] == '#')
            continue;
        std::istringstream ls(line);
        long long first = -1, occl = -1, x0, y0, x1, y1;
        std::string rest;
        if (!(ls >> first >> occl >> x0 >> y0 >> x1 >> y1) || (ls >> rest) || first < 0 ||
            occl < 0)
            throw std::runtime_error(path + ":" + std::to_string(lineno) +
                                     ": expected six numbers: first_intersect_ray "
                                     "first_occlusion_ray x0 y0 x1 y1");
        if (size_t(first) > nrays)
            throw std::runtime_error(path + ":" + std::to_string(lineno) + ": ray " +
                                     std::to_string(first) + " is past the dump's " +
                                     std::to_string(nrays) + " rays");
        if (!starts.empty() && size_t(first) < starts.back())
            throw std::runtime_error(path + ":" + std::to_string(lineno) +
                                     ": the tiles' first rays decrease (not a one-thread dump)");
        starts.push_back(size_t(first));
    }
    return starts;
}

std::vector<size_t> render_thread_order(const std::vector<size_t> &tile_starts, size_t nrays,
                                        unsigned threads)
{
    struct Span {
        size_t next, end;
    };
    // the tiles in the order ParallelFor2D hands them out
    std::vector<Span> tiles;
    size_t begin = 0;
    for (size_t s : tile_starts) {
        if (s > begin)
            tiles.push_back({begin, s});
        begin = s;
    }
    if (nrays > begin)
        tiles.push_back({begin, nrays});

    std::vector<size_t> order;
    order.reserve(nrays);
    std::vector<Span> busy;  // the tiles in progress, one a thread
    size_t handed = 0;
    for (unsigned t = 0; t < threads && handed < tiles.size(); ++t)
        busy.push_back(tiles[handed++]);
    while (!busy.empty()) {
        // one turn: each thread asks its next ray; a thread whose tile is
        // done takes the next one for its next turn, or has no more work
        for (size_t t = 0; t < busy.size();) {
            order.push_back(busy[t].next++);
            if (busy[t].next < busy[t].end) {
                ++t;
            } else if (handed < tiles.size()) {
                busy[t++] = tiles[handed++];
            } else {
                busy.erase(busy.begin() + std::ptrdiff_t(t));
            }
        }
    }
    return order;
}

}  // namespace fpgex
