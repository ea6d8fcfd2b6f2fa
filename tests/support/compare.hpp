// SPDX-License-Identifier: MIT
// Judging an intersector's answers against a reference, the way the thesis
// (5.2) and shared/scenes/DUMP-FORMAT.md do: hit/miss identical, |dt|/t
// small, primitive ids identical except counted ties (same distance:
// shared edges and vertices) and grazes (the ray passes within a hair of a
// triangle's edge, where hit and miss are both right within float error),
// and hits so near the ray origin that pbrt's own error bound (delta_t)
// rejects them.
#ifndef FPGRAY_TEST_COMPARE_HPP
#define FPGRAY_TEST_COMPARE_HPP

#include <cstdint>
#include <string>
#include <vector>

#include "brute_force.hpp"
#include "fpgray/mesh.hpp"

namespace fpgtest {

struct Observed {
    bool hit = false;
    float t = 0;
    uint32_t prim = 0;
};

struct Tolerance {
    double rel_t = 1e-5;       // |t - t_ref| / t_ref for the same triangle
    double graze = 1e-4;       // barycentric distance to an edge
    double max_ambiguous = 0.01;  // ties + grazes, as a fraction of rays
};

struct CompareStats {
    size_t rays = 0, hits = 0, ties = 0, grazes = 0, guarded = 0, near_origin = 0, failures = 0;
    double max_rel_dt = 0;
    std::vector<std::string> failed;  // the first few, for the log

    // True if nothing failed and the ambiguous rays stay rare.
    bool ok(const Tolerance &tol = Tolerance()) const;
    std::string summary() const;
};

// True if the reference hit of triangle prim at distance t lies inside
// pbrt's conservative rejection bound delta_t (pbrt and the card miss it).
bool within_pbrt_guard(const fpgray::Mesh &mesh, const TestRay &ray, uint32_t prim, double t);

void compare_one(const fpgray::Mesh &mesh, const TestRay &ray, const Observed &got,
                 const RefHit &ref, CompareStats &stats, size_t index,
                 const Tolerance &tol = Tolerance());

}  // namespace fpgtest

#endif
