// SPDX-License-Identifier: MIT
// Reference dumps (shared/scenes/DUMP-FORMAT.md): ray files with reference
// hits. The mesh part is fpgray::load_mesh / save_mesh_bin.
#ifndef FPGRAY_EXAMPLES_DUMP_IO_HPP
#define FPGRAY_EXAMPLES_DUMP_IO_HPP

#include <cstdint>
#include <string>
#include <vector>

#include <fpgray/fpgray.hpp>

namespace fpgex {

struct DumpRecord {
    float org[3], tnear, dir[3], tfar;
    float t;         // reference distance, +inf on a miss
    uint32_t prim;   // 0xffffffff on a miss
    float u, v;
};

struct RayFile {
    uint32_t flags = 1;  // bit0: reference results present
    uint32_t kind = 0;   // 0 primary, 1 secondary
    uint32_t width = 0, height = 0;
    std::vector<DumpRecord> records;
};

// Throw std::runtime_error with the file name and the reason.
RayFile read_rays(const std::string &path);
void write_rays(const std::string &path, const RayFile &f);
// The file's rays as the library takes them, followed by its first `extra`
// rays again, so that a batch of up to `extra` rays starting at any ray is
// contiguous (the thesis' method: each batch starts one ray further on).
std::vector<fpgray::Ray> wrapped_rays(const RayFile &f, size_t extra);

}  // namespace fpgex

#endif
