// SPDX-License-Identifier: MIT
// libFuzzer target: the card model's byte stream (fpg_card_write/read,
// registers and the BAR0 MMIO decode), driven as a host would drive it.
//
// The input is a card configuration followed by records. A *transaction*
// record sends one well-formed command (any opcode, invalid ones too, any
// unit count, payload from the input) in chunks the input chooses, and
// reads back after every chunk exactly what the data sheet says is owed by
// then. The checks come from docs/device.md, not from card.c:
//   - the card answers exactly units x out blocks, never fewer once their
//     input is in, and nothing after (the next read is the empty word,
//     FINISHED is 0, the state machine is idle);
//   - NOP echoes, INV inverts, an unsynthesized function answers NSYN;
//   - LOADed lines come back by STORE; lines outside RAM are dropped and
//     counted (MEM_RANGE), STORE answers the empty word for them;
//   - CHGSCN accepts exactly the units section 6.5 accepts (SCENES);
//   - results of the KdINT family (and TRAV/INTERTRI/INTERS) are the same
//     bits when the same units run again in another completion order
//     (shuffled, manual, in random steps) and, if asked, on two threads.
// Raw records (arbitrary blocks, MMIO reads and writes, PIO, watchdog
// time, stalls) stress the state machine; a reset then brings the card
// back to a known state, whose registers are checked too. Card RAM is
// allocated to its exact size, so ASan sees every access outside it.
#include <cmath>
#include <vector>

#include "fpgray_card.h"
#include "fuzz_input.hpp"

using fuzz::Input;

namespace {

struct OpSpec {
    uint8_t op, in, out;
    uint32_t fn;  // function bit; 0 = always synthesized
};

// docs/device.md, section 5
const OpSpec kOps[] = {
    {FPG_OP_NOP, 1, 1, 0},
    {FPG_OP_INV, 1, 1, 0},
    {FPG_OP_LOAD, 1, 0, 0},
    {FPG_OP_STORE, 0, 1, 0},
    {FPG_OP_CHGSCN, 4, 0, FPG_FN_KDINT | FPG_FN_KDOCC | FPG_FN_KDINT_BARY},
    {FPG_OP_KDINT, 2, 1, FPG_FN_KDINT},
    {FPG_OP_KDINTB, 2, 2, FPG_FN_KDINT_BARY},
    {FPG_OP_KDOCC, 2, 1, FPG_FN_KDOCC},
    {FPG_OP_TRAV, 4, 1, FPG_FN_TRAV},
    {FPG_OP_INTERTRI, 6, 1, FPG_FN_INTERTRI},
    {FPG_OP_INTERTRIB, 6, 2, FPG_FN_INTERTRI},
    {FPG_OP_INTERS, 4, 1, FPG_FN_INTERS},
};
const size_t kNumOps = sizeof(kOps) / sizeof(kOps[0]);

bool is_empty_block(const fpg_block &b)
{
    return b.w[0] == FPG_EMPTY_WORD && b.w[1] == FPG_EMPTY_WORD &&
           b.w[2] == FPG_EMPTY_WORD && b.w[3] == FPG_EMPTY_WORD;
}

bool same(const fpg_block &a, const fpg_block &b)
{
    return std::memcmp(&a, &b, sizeof(a)) == 0;
}

bool is_zero(const fpg_block &b)
{
    return !(b.w[0] | b.w[1] | b.w[2] | b.w[3]);
}

uint32_t reg(fpg_card *c, uint32_t word)
{
    return fpg_card_read_register(c, word);
}

struct Rig {
    fpg_card *card = nullptr;
    fpg_card_config cfg{};
    bool known = true;  // the card is idle with no results owed
    uint32_t resets = 0;

    ~Rig() { fpg_card_free(card); }

    void expect_idle()
    {
        fpg_block b;
        FUZZ_CHECK(reg(card, FPG_REG_FINISHED) == 0);
        FUZZ_CHECK((reg(card, FPG_REG_STATUS) &
                    (FPG_STATUS_ACTIVE | FPG_STATUS_PENDING)) == 0);
        FUZZ_CHECK(reg(card, FPG_REG_UNITS_LEFT) == 0);
        FUZZ_CHECK(fpg_card_read(card, &b, 1) == 1);
        FUZZ_CHECK(is_empty_block(b));
    }

    // The reset command; what it leaves (data sheet, section 4).
    void reset()
    {
        fpg_card_set_stalled(card, 0);
        fpg_card_set_completion(card, FPG_COMPLETE_IN_ORDER, 0, 0);
        fpg_card_mmio_write(card, FPG_RST_RESET, FPG_RESET_KEY);
        resets++;
        FUZZ_CHECK(fpg_card_mmio_read(card, FPG_RST_RESET) == FPG_RESET_ACK);
        FUZZ_CHECK(fpg_card_mmio_read(card, FPG_RST_RESET) == FPG_EMPTY_WORD);
        FUZZ_CHECK(reg(card, FPG_REG_ERROR) == 0);
        FUZZ_CHECK(reg(card, FPG_REG_SCENES) == 0);
        FUZZ_CHECK(reg(card, FPG_REG_RESETS) == resets);
        FUZZ_CHECK(reg(card, FPG_REG_RAYS_LO) == 0);
        for (uint32_t k = 0; k < FPG_ERRCNT_COUNT; ++k)
            FUZZ_CHECK(reg(card, FPG_REG_ERRCNT_BASE + k) == 0);
        expect_idle();
        known = true;
    }
};

// Section 6.5: the units CHGSCN accepts.
bool chgscn_accepted(const fpg_chgscn &u, uint64_t ram_lines)
{
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(u.world_min[i]) || !std::isfinite(u.world_max[i]) ||
            u.world_min[i] > u.world_max[i])
            return false;
    }
    return u.node_base < ram_lines && u.prim_base < ram_lines &&
           u.primidx_base < ram_lines && u.root_flags <= 3 &&
           !(u.flags & ~FPG_SCN_VALID) && !u.rsvd;
}

// Run `units` through the card in manual, shuffled completion and compare
// with the first run's results, bit for bit.
void rerun_shuffled(Rig &r, const OpSpec &op, uint32_t arg,
                    const std::vector<fpg_block> &stream,
                    const std::vector<fpg_block> &first, Input &in)
{
    const size_t want = first.size();
    std::vector<fpg_block> again(want);

    if (want > r.cfg.outbuf_blocks)
        return;  // would need reads in between: not this check
    fpg_card_set_completion(r.card, FPG_COMPLETE_SHUFFLED, in.u32(), 1);
    FUZZ_CHECK(fpg_card_write(r.card, stream.data(), stream.size()) ==
               stream.size());
    while (fpg_card_in_flight(r.card)) {
        size_t step = 1 + in.u8() % 64;
        FUZZ_CHECK(fpg_card_complete(r.card, step) >= 1);
    }
    fpg_card_set_completion(r.card, FPG_COMPLETE_IN_ORDER, 0, 0);
    FUZZ_CHECK(fpg_card_read(r.card, again.data(), want) == want);
    for (size_t i = 0; i < want; ++i)
        FUZZ_CHECK(same(again[i], first[i]));
    (void)op;
    (void)arg;
    r.expect_idle();
}

void transaction(Rig &r, Input &in)
{
    const uint8_t pick = in.u8();
    const uint64_t ram = r.cfg.ram_lines;

    if (!r.known)
        r.reset();
    if (pick % (kNumOps + 1) == kNumOps) {
        // an opcode the card does not know, or a zero unit count: dropped,
        // the card stays idle
        uint32_t opcode = in.u8();
        bool known_op = false;
        for (const OpSpec &o : kOps)
            known_op |= o.op == opcode;
        fpg_block cmd{};
        cmd.w[0] = FPG_CMD(opcode, known_op ? 0 : 1 + in.u8());
        cmd.w[1] = in.u32();
        if (is_zero(cmd))
            return;
        const uint32_t before = reg(r.card, FPG_REG_ERRCNT_BASE + FPG_ERRCNT_COMMAND);
        FUZZ_CHECK(fpg_card_write(r.card, &cmd, 1) == 1);
        FUZZ_CHECK(reg(r.card, FPG_REG_ERROR) & FPG_ERR_BAD_COMMAND);
        FUZZ_CHECK(reg(r.card, FPG_REG_ERRCNT_BASE + FPG_ERRCNT_COMMAND) ==
                   before + 1);
        r.expect_idle();
        return;
    }
    const OpSpec &op = kOps[pick % kNumOps];
    const bool synth = !op.fn || (r.cfg.functions & op.fn);
    const uint32_t units = 1 + in.u16() % 512;
    uint32_t arg = 0;
    if (op.op == FPG_OP_STORE)
        arg = in.u32() % uint32_t(ram + 8 > UINT32_MAX ? UINT32_MAX : ram + 8);
    else if (op.op == FPG_OP_KDINT || op.op == FPG_OP_KDINTB || op.op == FPG_OP_KDOCC)
        arg = in.u8() & FPG_ARG_DEDICATED_SLOT;

    std::vector<fpg_block> stream(1 + size_t(units) * op.in);
    stream[0] = fpg_block{};
    stream[0].w[0] = FPG_CMD(op.op, units);
    stream[0].w[1] = arg;
    for (size_t i = 1; i < stream.size(); ++i)
        in.bytes(&stream[i], 16);
    const uint32_t scenes_before = reg(r.card, FPG_REG_SCENES);
    const uint32_t err_before = reg(r.card, FPG_REG_ERROR);

    // feed in chunks; after each, read exactly what is owed by then
    const size_t owed_total = size_t(units) * op.out;
    std::vector<fpg_block> results(owed_total);
    size_t written = 0, got = 0;
    bool overflowed = false;
    const size_t chunk = 1 + in.u8() * 8;
    if (op.in == 0) {
        FUZZ_CHECK(fpg_card_write(r.card, stream.data(), 1) == 1);
        written = 1;
    }
    while (written < stream.size()) {
        size_t k = std::min(chunk, stream.size() - written);
        FUZZ_CHECK(fpg_card_write(r.card, stream.data() + written, k) == k);
        written += k;
        size_t done_units = (written - 1) / op.in;
        size_t owed = done_units * op.out - got;
        if (owed + 0 > r.cfg.outbuf_blocks && op.out) {
            overflowed = true;  // the host did not read in time
            break;
        }
        if (owed) {
            FUZZ_CHECK(fpg_card_read(r.card, results.data() + got, owed) == owed);
            got += owed;
        }
    }
    if (overflowed) {
        FUZZ_CHECK(reg(r.card, FPG_REG_ERROR) & FPG_ERR_OVERFLOW);
        r.known = false;
        return;
    }
    if (op.in == 0 && owed_total) {
        // STORE: produced as the host drains, never overflows
        FUZZ_CHECK(fpg_card_read(r.card, results.data(), owed_total) == owed_total);
        got = owed_total;
    }
    FUZZ_CHECK(got == owed_total);
    r.expect_idle();

    if (!synth) {
        for (const fpg_block &b : results)
            for (int w = 0; w < 4; ++w)
                FUZZ_CHECK(b.w[w] == FPG_NOT_SYNTH_WORD);
        FUZZ_CHECK(reg(r.card, FPG_REG_ERROR) & FPG_ERR_NOT_SYNTH);
        if (op.op == FPG_OP_CHGSCN)
            FUZZ_CHECK(reg(r.card, FPG_REG_SCENES) == scenes_before);
        return;
    }
    switch (op.op) {
    case FPG_OP_NOP:
        for (uint32_t i = 0; i < units; ++i)
            FUZZ_CHECK(same(results[i], stream[1 + i]));
        break;
    case FPG_OP_INV:
        for (uint32_t i = 0; i < units; ++i)
            for (int w = 0; w < 4; ++w)
                FUZZ_CHECK(results[i].w[w] == ~stream[1 + i].w[w]);
        break;
    case FPG_OP_STORE:
        for (uint32_t i = 0; i < units; ++i)
            if (uint64_t(arg) + i >= ram)
                FUZZ_CHECK(is_empty_block(results[i]));
        if (uint64_t(arg) + units > ram)
            FUZZ_CHECK(reg(r.card, FPG_REG_ERROR) & FPG_ERR_MEM_RANGE);
        break;
    case FPG_OP_LOAD: {
        // section 6.1: unit 0 names the line minus one; STORE reads back
        const uint64_t first = uint64_t(stream[1].w[0]) + 1;
        const uint32_t lines = units - 1;
        if (first + lines > ram && lines)
            FUZZ_CHECK(reg(r.card, FPG_REG_ERROR) & FPG_ERR_MEM_RANGE);
        if (lines && first < ram && first <= UINT32_MAX) {
            const uint32_t n = uint32_t(std::min<uint64_t>(lines, ram - first));
            std::vector<fpg_block> back(n);
            fpg_block cmd{};
            cmd.w[0] = FPG_CMD(FPG_OP_STORE, n);
            cmd.w[1] = uint32_t(first);
            FUZZ_CHECK(fpg_card_write(r.card, &cmd, 1) == 1);
            FUZZ_CHECK(fpg_card_read(r.card, back.data(), n) == n);
            for (uint32_t i = 0; i < n; ++i)
                FUZZ_CHECK(same(back[i], stream[2 + i]));
            r.expect_idle();
        }
        break;
    }
    case FPG_OP_CHGSCN: {
        uint32_t mask = scenes_before;
        bool rejected = false;
        for (uint32_t i = 0; i < units; ++i) {
            fpg_chgscn u;
            std::memcpy(&u, &stream[1 + 4 * i], sizeof(u));
            if (u.slot >= FPG_SCENE_SLOTS) {
                rejected = true;
            } else if (!(u.flags & FPG_SCN_VALID)) {
                mask &= ~(1u << u.slot);
            } else if (chgscn_accepted(u, ram)) {
                mask |= 1u << u.slot;
            } else {
                mask &= ~(1u << u.slot);
                rejected = true;
            }
        }
        FUZZ_CHECK(reg(r.card, FPG_REG_SCENES) == mask);
        if (rejected)
            FUZZ_CHECK(reg(r.card, FPG_REG_ERROR) & FPG_ERR_BAD_SCENE);
        else
            FUZZ_CHECK(!((reg(r.card, FPG_REG_ERROR) & ~err_before) &
                         FPG_ERR_BAD_SCENE));
        break;
    }
    case FPG_OP_KDINT:
    case FPG_OP_KDINTB:
    case FPG_OP_KDOCC:
        for (uint32_t i = 0; i < units; ++i) {
            outIntersectRay h;
            inIntersectRay ray;
            std::memcpy(&h, &results[size_t(i) * op.out], sizeof(h));
            std::memcpy(&ray, &stream[1 + 2 * i], sizeof(ray));
            FUZZ_CHECK(h.rayid == ray.rayid);
            FUZZ_CHECK(h.intersected <= 1);
            if (h.primitiveid >= FPG_PRIM_ERROR) {
                FUZZ_CHECK(!h.intersected);  // a failed ray is a miss
                FUZZ_CHECK(reg(r.card, FPG_REG_ERROR) & FPG_ERR_RAY);
            }
            if (std::isnan(ray.ox) || std::isnan(ray.dx) || std::isnan(ray.rtmax))
                FUZZ_CHECK(h.primitiveid == (FPG_PRIM_ERROR | FPG_RAYERR_BAD_RAY) ||
                           h.primitiveid == (FPG_PRIM_ERROR | FPG_RAYERR_NO_SCENE));
            if (h.intersected && op.op != FPG_OP_KDOCC) {
                // a hit lies on the ray within its extent (section 6.4)
                // (pbrt bounds t in scaled form: allow the last bit)
                FUZZ_CHECK(h.rtmax >= 0 && h.rtmax <= ray.rtmax * (1 + 1e-6f));
            }
            if (op.op == FPG_OP_KDOCC || !h.intersected) {
                uint32_t a, b;
                std::memcpy(&a, &h.rtmax, 4);
                std::memcpy(&b, &ray.rtmax, 4);
                FUZZ_CHECK(a == b);  // rtmax kept
            }
        }
        [[fallthrough]];
    case FPG_OP_TRAV:
    case FPG_OP_INTERTRI:
    case FPG_OP_INTERTRIB:
    case FPG_OP_INTERS:
        if (in.u8() & 1)
            rerun_shuffled(r, op, arg, stream, results, in);
        break;
    default:
        break;
    }
}

void raw(Rig &r, Input &in)
{
    const uint8_t kind = in.u8() % 6;

    r.known = false;
    switch (kind) {
    case 0: {  // arbitrary blocks into the stream
        std::vector<fpg_block> b(1 + in.u8());
        for (fpg_block &x : b)
            in.bytes(&x, 16);
        size_t took = fpg_card_write(r.card, b.data(), b.size());
        FUZZ_CHECK(took == b.size() || took == 0);
        break;
    }
    case 1: {  // arbitrary reads
        std::vector<fpg_block> b(1 + in.u8());
        FUZZ_CHECK(fpg_card_read(r.card, b.data(), b.size()) <= b.size());
        break;
    }
    case 2: {  // an MMIO write anywhere in BAR0 (PIO in the window)
        uint32_t off = in.u32() % FPG_BAR_SIZE;
        if (!(in.u8() & 1))
            off &= ~3u;
        fpg_card_mmio_write(r.card, off, in.u32());
        break;
    }
    case 3: {  // an MMIO read anywhere in BAR0
        uint32_t off = in.u32() % FPG_BAR_SIZE;
        uint32_t v = fpg_card_mmio_read(r.card, off);
        if (off & 3)
            FUZZ_CHECK(v == FPG_EMPTY_WORD);
        if (off == FPG_REG_OFFSET(FPG_REG_ID))
            FUZZ_CHECK(v == FPG_ID_MAGIC);
        break;
    }
    case 4: {  // time passes: only a stalled card with the watchdog resets
        const uint32_t before = reg(r.card, FPG_REG_RESETS);
        const bool stalled = reg(r.card, FPG_REG_STATUS) & FPG_STATUS_STALLED;
        const bool wdt = fpg_card_mmio_read(r.card, FPG_RST_WDT_CTRL) & 1;
        static uint64_t now;  // card time never goes backwards
        now += uint64_t(in.u16()) * 1000000ull;
        fpg_card_tick(r.card, now);
        const uint32_t after = reg(r.card, FPG_REG_RESETS);
        if (!stalled || !wdt)
            FUZZ_CHECK(after == before);
        if (after != before) {
            FUZZ_CHECK(after == before + 1);
            FUZZ_CHECK(reg(r.card, FPG_REG_ERROR) == FPG_ERR_WATCHDOG);
            r.resets++;
        }
        break;
    }
    default: {  // stall: the card takes and gives nothing
        fpg_block b{};
        fpg_card_set_stalled(r.card, 1);
        FUZZ_CHECK(fpg_card_write(r.card, &b, 1) == 0);
        FUZZ_CHECK(fpg_card_read(r.card, &b, 1) == 0);
        if (in.u8() & 1)
            fpg_card_set_stalled(r.card, 0);
        break;
    }
    }
    r.resets = reg(r.card, FPG_REG_RESETS);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    Input in(data, size);
    Rig r;

    fpg_card_config_default(&r.cfg);
    r.cfg.functions = in.u8() & FPG_FN_ALL;
    if (in.u8() & 1)
        r.cfg.functions = FPG_FN_ALL;
    // small enough that every allocation comes from ASan's primary
    // allocator (no mmap per input), large enough for real scenes' seeds
    r.cfg.outbuf_blocks = 16 + in.u16() % 2000;
    r.cfg.ram_lines = 2 + in.u32() % 8000;
    r.cfg.threads = 1 + (in.u8() & 1);
    r.card = fpg_card_new(&r.cfg, 0);
    FUZZ_CHECK(r.card);
    r.expect_idle();
    for (int records = 0; records < 64 && !in.empty(); ++records) {
        if (in.u8() & 1)
            transaction(r, in);
        else
            raw(r, in);
    }
    return 0;
}
