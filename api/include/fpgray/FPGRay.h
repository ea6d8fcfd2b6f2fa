// SPDX-License-Identifier: MIT
// The thesis' API (section 4.6), kept so that pbrt-fpgray and the thesis'
// example compile: class FPGRay over int* memory blocks of plain C structs
// (inIntersectRay, outIntersectRay from hw.h; rtmix is rtmax).
//
// Return values as in the thesis: 0 on success, 1 on failure; lastError()
// says why. Nothing throws.
//
// Every FPGRay (and every fpgray::Device) of a process that names the same
// card shares it: a scene loaded through one FPGRay is there for the next.
// The RAM lines loadScene() writes and slot 0, which kdIntersectChgScn()
// configures, stay the thesis API's until the card is reset; they are
// refused while a Device's scene holds them, and Devices do not take them.
#ifndef FPGRAY_THESIS_FPGRAY_H
#define FPGRAY_THESIS_FPGRAY_H

#include <cstdint>
#include <memory>
#include <string>

#include "fpgray/api.hpp"
#include "fpgray/hw.h"

namespace fpgray {
class Device;
}

class FPGRAY_API FPGRay {
public:
    // Opens the card: $FPGRAY_DEVICE, else /dev/fpgray0. Without either,
    // connected() is false (the thesis detects a missing card so); "emu"
    // names the in-process card.
    FPGRay();
    explicit FPGRay(const char *device);
    ~FPGRay();
    FPGRay(const FPGRay &) = delete;
    FPGRay &operator=(const FPGRay &) = delete;

    bool connected();
    const char *lastError() const { return error_.c_str(); }

    // Resets the card, RAM included. Returns 0 on success, 1 if not; with
    // output == true prints the resetter's answer as read (0x19E5E7 when it
    // acknowledges; through the driver, which checks it, that it did).
    int resetFPGA(bool output);
    // Reserved register at word address addr (131072, 131073, 131074, ...),
    // or kRegisterReadFailed (INT_MIN) if it could not be read: not -1,
    // which is the card's empty word 0xFFFFFFFF, a value registers answer.
    // The second form is unambiguous: 0 and *value, or 1.
    static constexpr int kRegisterReadFailed = -2147483647 - 1;
    int readRegister(int addr);
    int readRegister(int addr, uint32_t *value);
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
    int claim_lines(uint64_t first, uint64_t n);
    int claim_slot0();
    std::unique_ptr<fpgray::Device> dev_;
    std::string error_;
};

#endif
