// A renderer's first use of an installed libfpgray: both APIs.
#include <fpgray/FPGRay.h>
#include <fpgray/fpgray.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>

#if !defined(FPGRAY_VERSION) || FPGRAY_VERSION < 10000
#error "fpgray/fpgray.hpp must give the version macros"
#endif

int main()
{
    fpgray::Device dev("emu");
    fpgray::Mesh m;
    m.positions = {-1, -1, 2, 1, -1, 2, 0, 1, 2};
    m.indices = {0, 1, 2};
    fpgray::Scene scene = dev.upload(m);
    auto hits = dev.intersect(scene, {fpgray::Ray{{0, 0, 0}, {0, 0, 1}, INFINITY}});
    FPGRay hw("emu");
    const int functions = hw.readRegister(131073);
    const fpgray::Version v = fpgray::version();
    std::printf("libfpgray %s (built against %s): hit %d t %g functions 0x%x\n", v.string,
                FPGRAY_VERSION_STRING, hits[0].hit(), hits[0].t, functions);
    const bool same_version = v.major == FPGRAY_VERSION_MAJOR && v.minor == FPGRAY_VERSION_MINOR &&
                              v.patch == FPGRAY_VERSION_PATCH &&
                              std::strcmp(v.string, FPGRAY_VERSION_STRING) == 0;
    return (hits[0].hit() && hits[0].t == 2.0f && hw.connected() && same_version) ? 0 : 1;
}
