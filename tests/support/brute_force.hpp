// SPDX-License-Identifier: MIT
// The independent oracle: every ray against every triangle, Moeller-Trumbore
// in double precision. It shares no code with the card model.
#ifndef FPGRAY_TEST_BRUTE_FORCE_HPP
#define FPGRAY_TEST_BRUTE_FORCE_HPP

#include <cstdint>
#include <vector>

#include "fpgray/mesh.hpp"

namespace fpgtest {

struct TestRay {
    float o[3];
    float d[3];
    float tmax;
};

struct RefHit {
    bool hit = false;
    double t = 0;
    uint32_t prim = 0;
    double u = 0, v = 0;  // barycentrics of vertices 1 and 2
};

// Ray against one triangle in double; returns barycentrics even on a miss
// (for judging grazes). Returns true on a hit with t in (0, tmax].
bool ray_triangle(const TestRay &ray, const float *p0, const float *p1, const float *p2,
                  double *t, double *u, double *v);

// Nearest hit of each ray (threads: 0 = hardware concurrency).
std::vector<RefHit> brute_force_nearest(const fpgray::Mesh &mesh,
                                        const std::vector<TestRay> &rays, unsigned threads = 0);
// Any hit in (0, tmax] of each ray.
std::vector<bool> brute_force_any(const fpgray::Mesh &mesh, const std::vector<TestRay> &rays,
                                  unsigned threads = 0);

}  // namespace fpgtest

#endif
