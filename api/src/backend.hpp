// SPDX-License-Identifier: MIT
// What the library needs from a card, whatever carries it: the in-process
// card model or the kernel driver. Both run the driver's contract: one
// transfer (command, arg, read/write patterns, offset, source, destination)
// in 1024-block periods per include/fpgray/schedule.h.
#ifndef FPGRAY_BACKEND_HPP
#define FPGRAY_BACKEND_HPP

#include <memory>
#include <string>

#include "fpgray/fpgray.hpp"
#include "fpgray/hw.h"

namespace fpgray {

class Backend {
public:
    virtual ~Backend() = default;
    // Throws Error: InvalidArgument for a transfer the schedule refuses,
    // DeviceError with the card's new error bits, Timeout, System.
    virtual void transfer(const Transfer &t) = 0;
    virtual uint32_t read_register(uint32_t word) = 0;
    // The card's reset counter (FPG_REG_RESETS) right after a transfer
    // that returned normally. A backend that reads it as part of the
    // transfer answers without asking the card again.
    virtual uint32_t resets_after_transfer() { return read_register(FPG_REG_RESETS); }
    // The timing registers' one writable word (FPG_REG_TM_RAY_SELECT);
    // cards without it refuse.
    virtual void write_register(uint32_t, uint32_t)
    {
        throw Error(ErrorCode::NotSupported, "this card has no writable timing registers");
    }
    // Returns the resetter's answer (FPG_RESET_ACK), or 0 where the driver
    // checks it and does not pass it on.
    virtual uint32_t reset() = 0;
    virtual DeviceInfo info() = 0;

    // Scene slots and RAM handed out by the card's owner across processes
    // (fpgray.ko since FPGRAY_IOC_ALLOC). Where there is none (the
    // in-process card, an older driver) the library's own table is the
    // card's: shares_card_resources() is false and alloc_scene is not called.
    virtual bool shares_card_resources() const { return false; }
    // A slot from slot_from up and `lines` lines from line_from up (what
    // this process' thesis API addresses itself lies below). Throws
    // InvalidArgument when every slot is taken, SceneTooLarge when no free
    // range of `lines` lines is left.
    virtual void alloc_scene(uint64_t /*lines*/, uint32_t /*slot_from*/, uint64_t /*line_from*/,
                             uint32_t * /*slot*/, uint32_t * /*first*/)
    {
        throw Error(ErrorCode::NotSupported, "this card's resources are the library's own");
    }
    virtual void free_scene(uint32_t /*slot*/, uint32_t /*first*/, uint64_t /*lines*/) noexcept {}

    // What a caller that addresses the card itself (the thesis API) claims
    // at an exact place: the slot (kNoSlot: none) and lines [first,
    // first + lines) (lines 0: none), for this process until unclaimed or
    // closed. Returns false where the card's owner cannot take such claims
    // (the in-process card, a driver before FPGRAY_ALLOC_AT): then only
    // this process' table knows them. Throws Error(InvalidArgument) with
    // sys_errno EBUSY when another user of the card holds any of them.
    static constexpr uint32_t kNoSlot = 0xffffffffu;
    virtual bool claim_at(uint32_t /*slot*/, uint64_t /*first*/, uint64_t /*lines*/)
    {
        return false;
    }
    virtual void unclaim(uint32_t /*slot*/, uint64_t /*first*/, uint64_t /*lines*/) noexcept {}
};

// "emu" or "emu:key=value,...": threads, functions, ram_mib, outbuf, and
// design=SPEC last (the card's clock, docs/timing.md)
std::unique_ptr<Backend> make_emu_backend(const std::string &spec);
// a character device of fpgray.ko
std::unique_ptr<Backend> make_kernel_backend(const std::string &path);

// Error bits that fail a transfer (the others are per ray or informational).
constexpr uint32_t kFatalCardErrors = FPG_ERR_BAD_COMMAND | FPG_ERR_MEM_RANGE | FPG_ERR_BAD_SCENE |
                                      FPG_ERR_OVERFLOW | FPG_ERR_WATCHDOG | FPG_ERR_DMA;

std::string describe_card_errors(uint32_t bits);
const char *schedule_error(int rc);

}  // namespace fpgray

#endif
