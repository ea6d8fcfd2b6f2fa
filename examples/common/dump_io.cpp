// SPDX-License-Identifier: MIT
#include "dump_io.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace fpgex {

static_assert(sizeof(DumpRecord) == 48, "record is 48 bytes");
static const char kMagic[8] = {'R', 'T', 'R', 'A', 'Y', 'S', '1', '\0'};

RayFile read_rays(const std::string &path)
{
    std::ifstream f(path, std::ios::binary);
    if (!f)
        throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
    char magic[8];
    uint32_t hdr[6];
    f.read(magic, 8);
    f.read(reinterpret_cast<char *>(hdr), sizeof(hdr));
    if (!f || std::memcmp(magic, kMagic, 8) != 0)
        throw std::runtime_error(path + ": not an RTRAYS1 file");
    if (hdr[1] != 48)
        throw std::runtime_error(path + ": record size " + std::to_string(hdr[1]) + ", expected 48");
    RayFile r;
    r.flags = hdr[2];
    r.kind = hdr[3];
    r.width = hdr[4];
    r.height = hdr[5];
    f.seekg(0, std::ios::end);
    if (uint64_t(f.tellg()) != 32 + 48ull * hdr[0])
        throw std::runtime_error(path + ": size does not match its header (" +
                                 std::to_string(hdr[0]) + " records)");
    f.seekg(32);
    r.records.resize(hdr[0]);
    f.read(reinterpret_cast<char *>(r.records.data()), std::streamsize(48ull * hdr[0]));
    if (!f)
        throw std::runtime_error(path + ": truncated");
    return r;
}

void write_rays(const std::string &path, const RayFile &r)
{
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f)
        throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
    const uint32_t hdr[6] = {uint32_t(r.records.size()), 48, r.flags, r.kind, r.width, r.height};
    f.write(kMagic, 8);
    f.write(reinterpret_cast<const char *>(hdr), sizeof(hdr));
    f.write(reinterpret_cast<const char *>(r.records.data()), std::streamsize(48 * r.records.size()));
    if (!f)
        throw std::runtime_error(path + ": write failed");
}

std::vector<fpgray::Ray> wrapped_rays(const RayFile &f, size_t extra)
{
    const size_t n = f.records.size();
    std::vector<fpgray::Ray> rays(n ? n + extra : 0);
    for (size_t i = 0; i < rays.size(); ++i) {
        const DumpRecord &r = f.records[i % n];
        for (int k = 0; k < 3; ++k) {
            rays[i].org[k] = r.org[k];
            rays[i].dir[k] = r.dir[k];
        }
        rays[i].tmax = r.tfar;
    }
    return rays;
}

}  // namespace fpgex
