// SPDX-License-Identifier: MIT
// The axis-aligned box of the k-d tree build, with pbrt-v3's Bounds3f
// arithmetic (SurfaceArea, MaximumExtent) in pbrt's operation order: the
// builder's float results must be pbrt's bit for bit (the library is
// compiled with -ffp-contract=off).
#ifndef FPGRAY_KDTREE_BOX_HPP
#define FPGRAY_KDTREE_BOX_HPP

#include <algorithm>
#include <limits>

namespace fpgray {
namespace detail {

struct Box {
    float lo[3], hi[3];
    static Box empty()
    {
        Box b;
        for (int k = 0; k < 3; ++k) {
            b.lo[k] = std::numeric_limits<float>::max();
            b.hi[k] = std::numeric_limits<float>::lowest();
        }
        return b;
    }
    void add(const float *p)
    {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], p[k]);
            hi[k] = std::max(hi[k], p[k]);
        }
    }
    void add(const Box &b)
    {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], b.lo[k]);
            hi[k] = std::max(hi[k], b.hi[k]);
        }
    }
    float surface_area() const
    {
        const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
        return 2 * (dx * dy + dx * dz + dy * dz);
    }
    int maximum_extent() const
    {
        const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
        if (dx > dy && dx > dz)
            return 0;
        return dy > dz ? 1 : 2;
    }
};

}  // namespace detail
}  // namespace fpgray

#endif
