// SPDX-License-Identifier: MIT
// The thesis' API (section 4.6), kept so that pbrt-fpgray and the thesis'
// example compile: class FPGRay over int* memory blocks of plain C structs
// (inIntersectRay, outIntersectRay from hw.h; rtmix is rtmax).
//
// Return values as in the thesis: 0 on success, 1 (or -1 for readRegister)
// on failure; lastError() says why. Nothing throws.
#ifndef FPGRAY_THESIS_FPGRAY_H
#define FPGRAY_THESIS_FPGRAY_H

#include <cstdint>
#include <memory>
#include <string>

#include "fpgray/hw.h"

namespace fpgray {
class Device;
}

class FPGRay {
public:
    // Opens the default card: $FPGRAY_DEVICE, else /dev/fpgray0 if present,
    // else the in-process card ("emu").
    FPGRay();
    explicit FPGRay(const char *device);
    ~FPGRay();
    FPGRay(const FPGRay &) = delete;
    FPGRay &operator=(const FPGRay &) = delete;

    bool connected();
    const char *lastError() const { return error_.c_str(); }

    // Resets the card, RAM included. Returns 0 on success, 1 if not; with
    // output == true prints the resetter's answer (0x19E5E7).
    int resetFPGA(bool output);
    // Reserved register at word address addr (131072, 131073, 131074, ...).
    int readRegister(int addr);
    // Writes numunits blocks from src + 1 block to card RAM, starting at the
    // line held in src's first word plus one.
    int loadScene(int *src, int numunits);
    // Reads numunits blocks from RAM line address (not incremented).
    int storeRAM(int *dest, int address, int numunits);
    // src holds a command block (command word first), then the units; the
    // patterns come from the opcode's unit sizes.
    int processRaw(int *dest, int *src);
    // writeafterreadoffset beyond the transfer's read periods is clamped to
    // them (write after all reads), as the thesis' fixed offsets need.
    int processFunc(int *dest, int *src, int numunits, uint8_t func, uint8_t read_pattern,
                    uint8_t write_pattern, uint8_t writeafterreadoffset);
    int traverseNode(int *dest, int *src, int numunits);        // TRAV
    int intersectPrimitive(int *dest, int *src, int numunits);  // INTERS (sphere)
    int intersectTriangle(int *dest, int *src, int numunits);   // INTERTRI
    // Scene parameters for kdintersect (slot 0): bounds, the node array's
    // RAM line and root (above child, split position and axis), the
    // triangles' and the primitive indices' RAM lines.
    int kdIntersectChgScn(float worldspminx, float worldspminy, float worldspminz,
                          float worldspmaxx, float worldspmaxy, float worldspmaxz,
                          int rootnodeIndex, int rootnodeAboveChild, int primbaseaddr,
                          float SplitPos, int primindicesbase, int SplitAxis);
    int kdIntersect(int *dest, int *src, int numunits, int readafter);

    fpgray::Device *device() { return dev_.get(); }

private:
    int fail(const std::string &why);
    std::unique_ptr<fpgray::Device> dev_;
    std::string error_;
};

#endif
