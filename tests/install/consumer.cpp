// A renderer's first use of an installed libfpgray: both APIs.
#include <fpgray/FPGRay.h>
#include <fpgray/fpgray.hpp>

#include <cmath>
#include <cstdio>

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
    std::printf("hit %d t %g functions 0x%x\n", hits[0].hit(), hits[0].t, functions);
    return (hits[0].hit() && hits[0].t == 2.0f && hw.connected()) ? 0 : 1;
}
