// SPDX-License-Identifier: MIT
// Batched ray queries behind one interface, so that an example can run the
// same work on the FPGRay card (any device) or on Embree for comparison.
#ifndef FPGRAY_EXAMPLES_TRACERS_HPP
#define FPGRAY_EXAMPLES_TRACERS_HPP

#include <memory>
#include <string>
#include <vector>

#include "fpgray/fpgray.hpp"

namespace fpgex {

class Tracer {
public:
    virtual ~Tracer() = default;
    virtual std::string name() const = 0;
    virtual void intersect(const std::vector<fpgray::Ray> &rays, std::vector<fpgray::Hit> &hits) = 0;
    virtual void occluded(const std::vector<fpgray::Ray> &rays, std::vector<uint8_t> &out) = 0;
};

// The mesh compiled and uploaded to the card named by device ("" default).
std::unique_ptr<Tracer> make_fpgray_tracer(const fpgray::Mesh &mesh, const std::string &device);
// Embree 3 with a high-quality BVH; rtcIntersect1/rtcOccluded1 on `threads`.
std::unique_ptr<Tracer> make_embree_tracer(const fpgray::Mesh &mesh, unsigned threads);

}  // namespace fpgex

#endif
