// fpgray project, examples/pbrt-v3: Accelerator
// "fpgray", an Aggregate answering Intersect and IntersectP on an FPGRay card
// (or its in-process model) through libfpgray. See docs/pbrt.md.
//
// The class lives in fpgray.cpp only: libfpgray's C++17 headers stay out
// of pbrt's C++11 build.

#if defined(_MSC_VER)
#define NOMINMAX
#pragma once
#endif

#ifndef PBRT_ACCELERATORS_FPGRAY_H
#define PBRT_ACCELERATORS_FPGRAY_H

#include "pbrt.h"
#include "primitive.h"

namespace pbrt {

std::shared_ptr<Primitive> CreateFPGRayAccelerator(
    std::vector<std::shared_ptr<Primitive>> prims, const ParamSet &ps);

// The integrators' hook for the batched mode (Accelerator "fpgray" "string
// mode" "batched", docs/pbrt.md), called at the start of a tile: the
// tile's camera rays, generated from a clone of the tile's sampler exactly
// as the integrator will generate them, are traced in one library call, and
// this thread's Intersect calls then take their answers in order. A ray
// that is not the next one traced ahead (a bounce ray, or a camera ray a
// sampler did not repeat) goes to the card alone, so every answer is the
// one the one-ray mode gives. Does nothing unless the scene's aggregate is
// an "fpgray" accelerator in batched mode, or dumping: then it marks where
// the tile's rays begin in the dump (tiles.txt). tracedIfBlack: whether the
// integrator traces a camera ray whose weight is 0 (BDPT does, the
// SamplerIntegrator does not).
void FPGRayTraceTileCameraRays(const Scene &scene, Sampler &sampler, int seed,
                               const Camera &camera, const Bounds2i &tile,
                               const Bounds2i &pixelBounds, bool tracedIfBlack);

}  // namespace pbrt

#endif  // PBRT_ACCELERATORS_FPGRAY_H
