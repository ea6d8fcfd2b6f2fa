// SPDX-License-Identifier: MIT
// FPGRayIF's command protocol (thesis 4.1, 4.7.2) on the card model.
#include <gtest/gtest.h>

#include <cstring>

#include "card_rig.hpp"
#include "fpgray/schedule.h"
#include "rng.hpp"

using namespace fpgtest;

namespace {

fpg_block blk(uint32_t a, uint32_t b = 0, uint32_t c = 0, uint32_t d = 0)
{
    fpg_block x;
    x.w[0] = a;
    x.w[1] = b;
    x.w[2] = c;
    x.w[3] = d;
    return x;
}

bool is_empty(const fpg_block &b)
{
    return b.w[0] == FPG_EMPTY_WORD && b.w[1] == FPG_EMPTY_WORD && b.w[2] == FPG_EMPTY_WORD &&
           b.w[3] == FPG_EMPTY_WORD;
}

std::vector<fpg_block> pattern(size_t n, uint32_t seed)
{
    Rng rng(seed);
    std::vector<fpg_block> v(n);
    for (auto &b : v)
        b = blk(rng.next(), rng.next(), rng.next(), rng.next() | 1u);
    return v;
}

fpg_block read_one(CardRig &rig)
{
    fpg_block b;
    EXPECT_EQ(fpg_card_read(rig.card(), &b, 1), 1u);
    return b;
}

TEST(Protocol, NopAndInvPassAndInvertAtPeriodBoundaries)
{
    CardRig rig;
    for (uint32_t n : {1u, 2u, 1023u, 1024u, 1025u, 5000u}) {
        auto in = pattern(n, n);
        auto out = rig.transfer(FPG_OP_NOP, n, 0, in, 1, 1);
        ASSERT_EQ(out.size(), n);
        EXPECT_EQ(std::memcmp(out.data(), in.data(), n * 16), 0) << n;
        auto inv = rig.transfer(FPG_OP_INV, n, 0, in, 1, 1);
        for (size_t i = 0; i < n; ++i)
            for (int k = 0; k < 4; ++k)
                ASSERT_EQ(inv[i].w[k], ~in[i].w[k]);
    }
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
    EXPECT_EQ(rig.reg(FPG_REG_FINISHED), 0u);
}

// Every opcode takes `in` blocks per unit and answers `out` blocks per unit,
// then returns to idle: the next read is the empty word.
TEST(Protocol, EveryOpcodeHasItsUnitSizesInBothDirections)
{
    struct Op {
        uint32_t op, in, out;
    } ops[] = {{FPG_OP_NOP, 1, 1},      {FPG_OP_INV, 1, 1},       {FPG_OP_LOAD, 1, 0},
               {FPG_OP_STORE, 0, 1},    {FPG_OP_CHGSCN, 4, 0},    {FPG_OP_KDINT, 2, 1},
               {FPG_OP_KDINTB, 2, 2},   {FPG_OP_KDOCC, 2, 1},     {FPG_OP_TRAV, 4, 1},
               {FPG_OP_INTERTRI, 6, 1}, {FPG_OP_INTERTRIB, 6, 2}, {FPG_OP_INTERS, 4, 1}};
    EXPECT_EQ(FPG_TRAV_IN, 4u);
    for (const auto &o : ops) {
        for (uint32_t units : {1u, 3u}) {
            CardRig rig;
            std::vector<fpg_block> in(units * o.in, blk(0x3f800000u, 0x3f800000u, 0, 0));
            for (size_t i = 0; i < in.size(); ++i)
                in[i].w[3] = uint32_t(i + 1);  // never all zero
            std::vector<fpg_block> stream{blk(FPG_CMD(o.op, units))};
            stream.insert(stream.end(), in.begin(), in.end());
            ASSERT_EQ(fpg_card_write(rig.card(), stream.data(), stream.size()), stream.size());
            if (o.in) {  // STORE produces only as the host reads
                EXPECT_EQ(rig.reg(FPG_REG_STATUS) & FPG_STATUS_ACTIVE, 0u) << std::hex << o.op;
                EXPECT_EQ(rig.reg(FPG_REG_FINISHED), units * o.out) << std::hex << o.op;
            }
            std::vector<fpg_block> out(units * o.out + 1);
            ASSERT_EQ(fpg_card_read(rig.card(), out.data(), out.size()), out.size());
            for (size_t i = 0; i + 1 < out.size(); ++i)
                EXPECT_FALSE(is_empty(out[i])) << std::hex << o.op << " block " << i;
            EXPECT_TRUE(is_empty(out.back())) << std::hex << o.op;
        }
    }
}

TEST(Protocol, CommandWordLimits)
{
    CardRig rig;
    // 0 units: refused, stays idle
    fpg_block zero_units = blk(FPG_CMD(FPG_OP_NOP, 0));
    fpg_card_write(rig.card(), &zero_units, 1);
    EXPECT_TRUE(rig.reg(FPG_REG_ERROR) & FPG_ERR_BAD_COMMAND);
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_COMMAND), 1u);
    EXPECT_EQ(rig.reg(FPG_REG_STATUS) & FPG_STATUS_ACTIVE, 0u);
    // unknown opcode: refused, stays idle, the next command works
    fpg_block unknown = blk(FPG_CMD(0x7f, 5));
    fpg_card_write(rig.card(), &unknown, 1);
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_COMMAND), 2u);
    EXPECT_EQ(rig.reg(FPG_REG_STATUS) & FPG_STATUS_ACTIVE, 0u);
    EXPECT_TRUE(is_empty(read_one(rig)));
    auto in = pattern(1, 7);
    auto out = rig.transfer(FPG_OP_NOP, 1, 0, in, 1, 1);
    EXPECT_EQ(std::memcmp(out.data(), in.data(), 16), 0);
    // the unit count is 24 bits: the opcode is never touched by it
    EXPECT_EQ(FPG_CMD_OPCODE(FPG_CMD(FPG_OP_KDINT, FPG_CMD_MAX_UNITS)), uint32_t(FPG_OP_KDINT));
    EXPECT_EQ(FPG_CMD_UNITS(FPG_CMD(FPG_OP_KDINT, FPG_CMD_MAX_UNITS)), 16777215u);
}

// 16,777,215 units, streamed through the schedule without holding the
// whole transfer in memory: every block comes back, inverted, in order.
TEST(Protocol, MaximumUnitCountStreams)
{
    CardRig rig;
    const uint32_t n = FPG_CMD_MAX_UNITS;
    fpg_block cmd = blk(FPG_CMD(FPG_OP_INV, n));
    ASSERT_EQ(fpg_card_write(rig.card(), &cmd, 1), 1u);
    std::vector<fpg_block> buf(FPG_DMA_PERIOD_BLOCKS);
    uint64_t sent = 0, checked = 0, bad = 0;
    while (checked < n) {
        size_t chunk = size_t(std::min<uint64_t>(FPG_DMA_PERIOD_BLOCKS, n - sent));
        for (size_t i = 0; i < chunk; ++i)
            buf[i] = blk(uint32_t(sent + i), 0, 0, 0xabcdef00u);
        ASSERT_EQ(fpg_card_write(rig.card(), buf.data(), chunk), chunk);
        sent += chunk;
        size_t got = fpg_card_read(rig.card(), buf.data(), chunk);
        ASSERT_EQ(got, chunk);
        for (size_t i = 0; i < got; ++i)
            bad += buf[i].w[0] != ~uint32_t(checked + i) || buf[i].w[3] != ~0xabcdef00u;
        checked += got;
    }
    EXPECT_EQ(bad, 0u);
    EXPECT_EQ(rig.reg(FPG_REG_STATUS) & FPG_STATUS_ACTIVE, 0u);
    EXPECT_TRUE(is_empty(read_one(rig)));
}

TEST(Protocol, NotSynthesizedAnswersTheSameAmountOfData)
{
    fpg_card_config cfg = default_config();
    cfg.functions = 0;  // only NOP, INV, LOAD, STORE
    CardRig rig(cfg);
    EXPECT_EQ(rig.reg(FPG_REG_FUNCTIONS), 0u);
    struct Op {
        uint32_t op, in, out;
    } ops[] = {{FPG_OP_KDINT, 2, 1},     {FPG_OP_KDINTB, 2, 2},    {FPG_OP_KDOCC, 2, 1},
               {FPG_OP_TRAV, 4, 1},      {FPG_OP_INTERTRI, 6, 1},  {FPG_OP_INTERTRIB, 6, 2},
               {FPG_OP_INTERS, 4, 1},    {FPG_OP_CHGSCN, 4, 0}};
    for (const auto &o : ops) {
        const uint32_t units = 1500;  // crosses period boundaries
        std::vector<fpg_block> in(size_t(units) * o.in, blk(1, 2, 3, 4));
        auto out = rig.transfer(o.op, units, 0, in, o.in, o.out);
        ASSERT_EQ(out.size(), size_t(units) * o.out);
        for (const auto &b : out)
            for (int k = 0; k < 4; ++k)
                ASSERT_EQ(b.w[k], FPG_NOT_SYNTH_WORD) << std::hex << o.op;
        EXPECT_TRUE(is_empty(read_one(rig)));
    }
    EXPECT_TRUE(rig.reg(FPG_REG_ERROR) & FPG_ERR_NOT_SYNTH);
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_NOTSYNTH), 8u * 1500u);
    // NOP still works
    auto in = pattern(3, 1);
    auto out = rig.transfer(FPG_OP_NOP, 3, 0, in, 1, 1);
    EXPECT_EQ(std::memcmp(out.data(), in.data(), 48), 0);
}

TEST(Protocol, IdleCardIgnoresZeroBlocksAndReadsEmpty)
{
    CardRig rig;
    std::vector<fpg_block> zeros(3000, blk(0));
    EXPECT_EQ(fpg_card_write(rig.card(), zeros.data(), zeros.size()), zeros.size());
    EXPECT_EQ(rig.reg(FPG_REG_STATUS) & FPG_STATUS_ACTIVE, 0u);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
    std::vector<fpg_block> out(2048);
    ASSERT_EQ(fpg_card_read(rig.card(), out.data(), out.size()), out.size());
    for (const auto &b : out)
        ASSERT_TRUE(is_empty(b));
}

TEST(Protocol, ZeroBlocksAreDataInsideACommand)
{
    CardRig rig;
    std::vector<fpg_block> in(4, blk(0));
    auto out = rig.transfer(FPG_OP_NOP, 4, 0, in, 1, 1);
    for (const auto &b : out)
        EXPECT_EQ(b.w[0] | b.w[1] | b.w[2] | b.w[3], 0u);
}

TEST(Protocol, ReadAheadOfInputDoesNotBlockAndLosesNothing)
{
    CardRig rig;
    std::vector<fpg_block> s{blk(FPG_CMD(FPG_OP_NOP, 3)), blk(11, 1, 1, 1)};
    fpg_card_write(rig.card(), s.data(), s.size());
    fpg_block out[3];
    // one result is there; the other two depend on input not yet written
    EXPECT_EQ(fpg_card_read(rig.card(), out, 3), 1u);
    EXPECT_EQ(out[0].w[0], 11u);
    EXPECT_EQ(fpg_card_read(rig.card(), out, 3), 0u);
    EXPECT_EQ(rig.reg(FPG_REG_UNITS_LEFT), 2u);
    std::vector<fpg_block> rest{blk(12, 1, 1, 1), blk(13, 1, 1, 1)};
    fpg_card_write(rig.card(), rest.data(), rest.size());
    ASSERT_EQ(fpg_card_read(rig.card(), out, 3), 3u);
    EXPECT_EQ(out[0].w[0], 12u);
    EXPECT_EQ(out[1].w[0], 13u);
    EXPECT_TRUE(is_empty(out[2]));
}

TEST(Protocol, SameOperationMayBeIssuedAgainBackToBack)
{
    CardRig rig;
    std::vector<fpg_block> s{blk(FPG_CMD(FPG_OP_NOP, 1)), blk(1, 0, 0, 9),
                             blk(FPG_CMD(FPG_OP_NOP, 2)), blk(2, 0, 0, 9), blk(3, 0, 0, 9)};
    fpg_card_write(rig.card(), s.data(), s.size());
    fpg_block out[4];
    ASSERT_EQ(fpg_card_read(rig.card(), out, 4), 4u);
    EXPECT_EQ(out[0].w[0], 1u);
    EXPECT_EQ(out[1].w[0], 2u);
    EXPECT_EQ(out[2].w[0], 3u);
    EXPECT_TRUE(is_empty(out[3]));
}

TEST(Protocol, LoadStoreRoundTripWithTheLineMinusOneConvention)
{
    CardRig rig;
    auto data = pattern(3000, 42);
    rig.load(100, data);  // header holds 99
    auto back = rig.store(100, 3000);
    EXPECT_EQ(std::memcmp(back.data(), data.data(), data.size() * 16), 0);
    // STORE reads from the line as given: line 99 is still empty
    auto before = rig.store(99, 2);
    EXPECT_EQ(before[0].w[0] | before[0].w[1] | before[0].w[2] | before[0].w[3], 0u);
    EXPECT_EQ(std::memcmp(&before[1], &data[0], 16), 0);
    // a LOAD whose header is 0 writes line 1, never the null line 0
    rig.load(1, pattern(1, 5));
    auto line0 = rig.store(0, 2);
    EXPECT_EQ(line0[0].w[0] | line0[0].w[3], 0u);
    EXPECT_EQ(std::memcmp(&line0[1], pattern(1, 5).data(), 16), 0);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
}

TEST(Protocol, LoadAndStoreStayInsideCardRam)
{
    fpg_card_config cfg = default_config();
    cfg.ram_lines = 64;
    CardRig rig(cfg);
    auto data = pattern(10, 3);
    rig.load(60, data);  // lines 60..63 fit, 6 lines do not
    EXPECT_TRUE(rig.reg(FPG_REG_ERROR) & FPG_ERR_MEM_RANGE);
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_MEMORY), 6u);
    auto back = rig.store(58, 10);
    EXPECT_EQ(std::memcmp(&back[2], &data[0], 4 * 16), 0);
    for (size_t i = 6; i < 10; ++i)  // lines 64.. do not exist
        EXPECT_TRUE(is_empty(back[i]));
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_MEMORY), 10u);
    // a header of 0xffffffff would mean line 2^32: refused, nothing written
    std::vector<fpg_block> s{blk(FPG_CMD(FPG_OP_LOAD, 2)), blk(0xffffffffu), blk(7, 7, 7, 7)};
    fpg_card_write(rig.card(), s.data(), s.size());
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_MEMORY), 11u);
    auto line0 = rig.store(0, 1);
    EXPECT_EQ(line0[0].w[0], 0u);
}

TEST(Protocol, StoreFinishesBeforeTheNextCommand)
{
    CardRig rig;
    auto data = pattern(5, 9);
    rig.load(10, data);
    // STORE 5 lines, then a NOP, before the host reads anything
    std::vector<fpg_block> s{blk(FPG_CMD(FPG_OP_STORE, 5), 10), blk(0), blk(FPG_CMD(FPG_OP_NOP, 1)),
                             blk(77, 0, 0, 1)};
    fpg_card_write(rig.card(), s.data(), s.size());
    fpg_block out[7];
    ASSERT_EQ(fpg_card_read(rig.card(), out, 7), 7u);
    EXPECT_EQ(std::memcmp(out, data.data(), 5 * 16), 0);
    EXPECT_EQ(out[5].w[0], 77u);
    EXPECT_TRUE(is_empty(out[6]));
}

// A simple scene for the ordering tests: one big triangle facing -z.
CardImage one_triangle_image()
{
    fpgray::Mesh m;
    m.positions = {-10, -10, 5, 10, -10, 5, 0, 10, 5};
    m.indices = {0, 1, 2};
    return build_median_image(m);
}

std::vector<fpg_block> rays_blocks(uint32_t n)
{
    std::vector<inIntersectRay> rays(n);
    for (uint32_t i = 0; i < n; ++i) {
        rays[i].rayid = 1000 + i;
        rays[i].ox = 0.001f * float(i % 100);
        rays[i].oy = 0;
        rays[i].oz = 0;
        rays[i].dx = 0;
        rays[i].dy = 0;
        rays[i].dz = 1;
        rays[i].rtmax = (i % 3 == 0) ? 2.0f : 1e30f;  // every third misses (too short)
    }
    std::vector<fpg_block> b(2 * n);
    std::memcpy(b.data(), rays.data(), n * 32);
    return b;
}

void check_in_order(const std::vector<fpg_block> &out, uint32_t n)
{
    for (uint32_t i = 0; i < n; ++i) {
        outIntersectRay r;
        std::memcpy(&r, &out[i], 16);
        ASSERT_EQ(r.rayid, 1000 + i);
        EXPECT_EQ(r.intersected, (i % 3 == 0) ? 0u : 1u);
    }
}

TEST(Protocol, ResultsComeBackInRequestOrderWhateverOrderTheyFinish)
{
    for (auto order : {FPG_COMPLETE_REVERSE, FPG_COMPLETE_SHUFFLED}) {
        CardRig rig;
        rig.load_image(one_triangle_image());
        fpg_card_set_completion(rig.card(), order, 1234, 1);
        const uint32_t n = 300;
        auto in = rays_blocks(n);
        std::vector<fpg_block> s{blk(FPG_CMD(FPG_OP_KDINT, n))};
        s.insert(s.end(), in.begin(), in.end());
        fpg_card_write(rig.card(), s.data(), s.size());
        EXPECT_EQ(fpg_card_in_flight(rig.card()), n);
        EXPECT_TRUE(rig.reg(FPG_REG_STATUS) & FPG_STATUS_PENDING);
        std::vector<fpg_block> out(n + 1);
        EXPECT_EQ(fpg_card_read(rig.card(), out.data(), 1), 0u);  // nothing finished yet
        // finish some, out of order: they are counted but held back
        EXPECT_EQ(fpg_card_complete(rig.card(), 100), 100u);
        EXPECT_EQ(rig.reg(FPG_REG_FINISHED), 100u);
        size_t early = fpg_card_read(rig.card(), out.data(), n);
        // only a finished run at the head may leave; for REVERSE none can
        if (order == FPG_COMPLETE_REVERSE) {
            EXPECT_EQ(early, 0u);
        }
        fpg_card_complete(rig.card(), n);
        size_t rest = fpg_card_read(rig.card(), out.data() + early, n + 1 - early);
        ASSERT_EQ(early + rest, n + 1);
        check_in_order(out, n);
        EXPECT_TRUE(is_empty(out[n]));
    }
}

TEST(Protocol, InOrderAndAutomaticCompletionAgree)
{
    CardRig a, b;
    a.load_image(one_triangle_image());
    b.load_image(one_triangle_image());
    fpg_card_set_completion(b.card(), FPG_COMPLETE_SHUFFLED, 99, 1);
    const uint32_t n = 777;
    auto in = rays_blocks(n);
    auto out_a = a.transfer(FPG_OP_KDINT, n, 0, in, 2, 1);
    std::vector<fpg_block> s{blk(FPG_CMD(FPG_OP_KDINT, n))};
    s.insert(s.end(), in.begin(), in.end());
    fpg_card_write(b.card(), s.data(), s.size());
    fpg_card_complete(b.card(), n);
    std::vector<fpg_block> out_b(n);
    ASSERT_EQ(fpg_card_read(b.card(), out_b.data(), n), n);
    EXPECT_EQ(std::memcmp(out_a.data(), out_b.data(), n * 16), 0);
}

TEST(Protocol, OverflowIsCountedAndSticky)
{
    fpg_card_config cfg = default_config();
    cfg.outbuf_blocks = 16;
    CardRig rig(cfg);
    auto in = pattern(20, 4);
    std::vector<fpg_block> s{blk(FPG_CMD(FPG_OP_NOP, 20))};
    s.insert(s.end(), in.begin(), in.end());
    fpg_card_write(rig.card(), s.data(), s.size());  // host does not read
    EXPECT_TRUE(rig.reg(FPG_REG_ERROR) & FPG_ERR_OVERFLOW);
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_OVERFLOW), 4u);
    EXPECT_EQ(rig.reg(FPG_REG_FINISHED), 16u);
    std::vector<fpg_block> out(17);
    ASSERT_EQ(fpg_card_read(rig.card(), out.data(), 17), 17u);
    EXPECT_EQ(std::memcmp(out.data(), in.data(), 16 * 16), 0);  // the first 16, in order
    EXPECT_TRUE(is_empty(out[16]));
    // sticky until cleared with a 1
    EXPECT_TRUE(rig.reg(FPG_REG_ERROR) & FPG_ERR_OVERFLOW);
    fpg_card_mmio_write(rig.card(), FPG_REG_OFFSET(FPG_REG_ERROR), FPG_ERR_OVERFLOW);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
    // the schedule refuses what would overflow this buffer
    fpg_sched sched;
    EXPECT_EQ(fpg_sched_init(&sched, FPG_CMD(FPG_OP_NOP, 20), 1, 1, 1, 16), FPG_SCHED_E_OVERFLOW);
}

TEST(Protocol, PioThroughTheDataWindow)
{
    CardRig rig;
    fpg_card *c = rig.card();
    auto put = [&](uint32_t off, const fpg_block &b) {
        for (int k = 0; k < 4; ++k)
            fpg_card_mmio_write(c, off + 4u * unsigned(k), b.w[k]);
    };
    put(0x100, blk(FPG_CMD(FPG_OP_INV, 1)));
    put(0x110, blk(1, 2, 3, 4));
    uint32_t w[4];
    for (int k = 0; k < 4; ++k)
        w[k] = fpg_card_mmio_read(c, 0x200 + 4u * unsigned(k));
    EXPECT_EQ(w[0], ~1u);
    EXPECT_EQ(w[3], ~4u);
    EXPECT_EQ(fpg_card_mmio_read(c, 0x200), FPG_EMPTY_WORD);
    // unaligned and undecoded offsets
    EXPECT_EQ(fpg_card_mmio_read(c, 0x2), FPG_EMPTY_WORD);
    EXPECT_EQ(fpg_card_mmio_read(c, 0xfff00), FPG_EMPTY_WORD);
}

}  // namespace
