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

}  // namespace pbrt

#endif  // PBRT_ACCELERATORS_FPGRAY_H
