// SPDX-License-Identifier: MIT
// Checking results against a dump's reference (DUMP-FORMAT.md, thesis
// 5.2): hit/miss identical, |dt|/t <= 1e-5, the same primitive or a
// counted tie (same distance: shared edges and vertices) or graze (the ray
// passes within a hair of a triangle's edge, judged in double precision).
#ifndef FPGRAY_EXAMPLES_VERIFY_HPP
#define FPGRAY_EXAMPLES_VERIFY_HPP

#include <cstdint>
#include <string>
#include <vector>

#include "dump_io.hpp"
#include "fpgray/fpgray.hpp"

namespace fpgex {

struct Verdict {
    uint64_t checked = 0, ties = 0, failed = 0;
    std::vector<std::string> failures;  // the first few, named by ray index
    void merge(const Verdict &o);
};

// Judge hit against the reference record of ray `index`.
void verify(const fpgray::Mesh &mesh, const DumpRecord &ref, const fpgray::Hit &hit, size_t index,
            Verdict &v);

}  // namespace fpgex

#endif
