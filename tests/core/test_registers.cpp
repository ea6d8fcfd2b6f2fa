// SPDX-License-Identifier: MIT
// Reserved registers (thesis 4.7.12), the resetter and its watchdog (4.7.1).
#include <gtest/gtest.h>

#include <cstring>

#include "card_rig.hpp"

using namespace fpgtest;

namespace {

constexpr uint64_t kSec = 1000000000ull;

uint32_t mmio(CardRig &rig, uint32_t off) { return fpg_card_mmio_read(rig.card(), off); }
void mmio_w(CardRig &rig, uint32_t off, uint32_t v) { fpg_card_mmio_write(rig.card(), off, v); }

TEST(Registers, ThesisAddressesAndIdentity)
{
    fpg_card_config cfg = default_config();
    cfg.functions = FPG_FN_KDINT | FPG_FN_TRAV;
    cfg.outbuf_blocks = 4096;
    CardRig rig(cfg);
    // word addresses 131072.. at byte offsets word * 4
    EXPECT_EQ(FPG_REG_OFFSET(131072), 0x80000u);
    EXPECT_EQ(mmio(rig, 0x80000), 0u);                             // finished blocks
    EXPECT_EQ(mmio(rig, 0x80004), FPG_FN_KDINT | FPG_FN_TRAV);     // functions: bit3 | bit1
    EXPECT_EQ(mmio(rig, 0x80004), 0xau);
    EXPECT_EQ(mmio(rig, 0x80008), 0u);                             // resets since power-up
    EXPECT_EQ(rig.reg(FPG_REG_ID), FPG_ID_MAGIC);
    EXPECT_EQ(rig.reg(FPG_REG_VERSION), FPG_VERSION);
    EXPECT_EQ(rig.reg(FPG_REG_RAM_LINES), uint32_t(cfg.ram_lines));
    EXPECT_EQ(rig.reg(FPG_REG_OUTBUF_SIZE), 4096u);
    EXPECT_EQ(mmio(rig, FPG_RST_WDT_TIMEOUT_MS), FPG_WDT_TIMEOUT_MS_DEFAULT);
    EXPECT_EQ(rig.reg(FPG_REG_LAST + 1), FPG_EMPTY_WORD);
}

TEST(Registers, FinishedBlocksCountsWhatWaitsInTheOutputBuffer)
{
    CardRig rig;
    std::vector<fpg_block> s(6);
    std::memset(s.data(), 0, s.size() * 16);
    s[0].w[0] = FPG_CMD(FPG_OP_NOP, 5);
    for (int i = 1; i < 6; ++i)
        s[size_t(i)].w[3] = 1;
    fpg_card_write(rig.card(), s.data(), 6);
    EXPECT_EQ(rig.reg(FPG_REG_FINISHED), 5u);
    fpg_block b[2];
    fpg_card_read(rig.card(), b, 2);
    EXPECT_EQ(rig.reg(FPG_REG_FINISHED), 3u);
}

TEST(Registers, StatusShowsTheActiveCommand)
{
    CardRig rig;
    fpg_block s[2];
    std::memset(s, 0, sizeof(s));
    s[0].w[0] = FPG_CMD(FPG_OP_KDINT, 10);
    s[1].w[0] = 5;  // half a ray
    fpg_card_write(rig.card(), s, 2);
    uint32_t st = rig.reg(FPG_REG_STATUS);
    EXPECT_TRUE(st & FPG_STATUS_ACTIVE);
    EXPECT_EQ((st & FPG_STATUS_OPCODE_MASK) >> FPG_STATUS_OPCODE_SHIFT, uint32_t(FPG_OP_KDINT));
    EXPECT_EQ(rig.reg(FPG_REG_UNITS_LEFT), 10u);
}

TEST(Registers, ResetIsAcknowledgedCountedAndClearsTheCard)
{
    CardRig rig;
    int hooked = 0, by_wdt = -1;
    struct H {
        static void fn(void *o, int w)
        {
            auto *p = static_cast<std::pair<int *, int *> *>(o);
            ++*p->first;
            *p->second = w;
        }
    };
    std::pair<int *, int *> ctx(&hooked, &by_wdt);
    fpg_card_set_reset_hook(rig.card(), H::fn, &ctx);

    std::vector<fpg_block> data(4);
    for (auto &b : data)
        b.w[0] = b.w[1] = b.w[2] = b.w[3] = 0x5a5a5a5au;
    rig.load(1, data);
    fpg_chgscn scn{};
    scn.flags = FPG_SCN_VALID;
    scn.slot = 2;
    scn.root_flags = FPG_NODE_LEAF;
    scn.world_max[0] = scn.world_max[1] = scn.world_max[2] = 1;
    rig.chgscn({scn});
    EXPECT_EQ(rig.reg(FPG_REG_SCENES), 1u << 2);
    mmio_w(rig, FPG_REG_OFFSET(FPG_REG_ERROR), 0);  // no effect
    // no acknowledge without a reset; a wrong key does nothing
    EXPECT_EQ(mmio(rig, FPG_RST_RESET), FPG_EMPTY_WORD);
    mmio_w(rig, FPG_RST_RESET, 1);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 0u);

    mmio_w(rig, FPG_RST_RESET, FPG_RESET_KEY);
    EXPECT_EQ(mmio(rig, FPG_RST_RESET), FPG_RESET_ACK);
    EXPECT_EQ(mmio(rig, FPG_RST_RESET), FPG_EMPTY_WORD);  // once
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 1u);
    EXPECT_EQ(hooked, 1);
    EXPECT_EQ(by_wdt, 0);
    EXPECT_EQ(rig.reg(FPG_REG_SCENES), 0u);
    auto back = rig.store(1, 4);  // RAM is cleared too
    for (const auto &b : back)
        EXPECT_EQ(b.w[0] | b.w[1] | b.w[2] | b.w[3], 0u);
    mmio_w(rig, FPG_RST_RESET, FPG_RESET_KEY);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 2u);
}

TEST(Registers, PowerCycleClearsTheResetCount)
{
    CardRig rig;
    mmio_w(rig, FPG_RST_RESET, FPG_RESET_KEY);
    mmio_w(rig, FPG_RST_WDT_CTRL, 1);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 1u);
    fpg_card_power_cycle(rig.card());
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 0u);
    EXPECT_EQ(mmio(rig, FPG_RST_RESET), FPG_EMPTY_WORD);
    EXPECT_EQ(mmio(rig, FPG_RST_WDT_CTRL), 0u);
}

TEST(Registers, ResetDuringACommandReturnsToIdle)
{
    CardRig rig;
    fpg_block s[2];
    std::memset(s, 0, sizeof(s));
    s[0].w[0] = FPG_CMD(FPG_OP_NOP, 100);
    s[1].w[0] = 1;
    fpg_card_write(rig.card(), s, 2);
    mmio_w(rig, FPG_RST_RESET, FPG_RESET_KEY);
    EXPECT_EQ(rig.reg(FPG_REG_STATUS) & FPG_STATUS_ACTIVE, 0u);
    EXPECT_EQ(rig.reg(FPG_REG_FINISHED), 0u);
    fpg_block out;
    ASSERT_EQ(fpg_card_read(rig.card(), &out, 1), 1u);
    EXPECT_EQ(out.w[0], FPG_EMPTY_WORD);
}

TEST(Registers, WatchdogResetsAHungCardAfterTenSeconds)
{
    CardRig rig;
    mmio_w(rig, FPG_RST_WDT_CTRL, 1);
    EXPECT_EQ(mmio(rig, FPG_RST_WDT_CTRL), 1u);
    EXPECT_TRUE(rig.reg(FPG_REG_STATUS) & FPG_STATUS_WDT_ENABLED);
    fpg_card_tick(rig.card(), 1 * kSec);
    fpg_card_set_stalled(rig.card(), 1);
    fpg_block b{};
    EXPECT_EQ(fpg_card_write(rig.card(), &b, 1), 0u);  // a hung card takes nothing
    EXPECT_EQ(fpg_card_read(rig.card(), &b, 1), 0u);
    fpg_card_tick(rig.card(), 1 * kSec + 9999000000ull);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 0u);
    fpg_card_tick(rig.card(), 11 * kSec);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 1u);
    EXPECT_TRUE(rig.reg(FPG_REG_ERROR) & FPG_ERR_WATCHDOG);
    EXPECT_EQ(rig.reg(FPG_REG_STATUS) & FPG_STATUS_STALLED, 0u);  // recovered
    EXPECT_EQ(fpg_card_read(rig.card(), &b, 1), 1u);
    EXPECT_EQ(mmio(rig, FPG_RST_RESET), FPG_EMPTY_WORD);  // no ack: nobody asked
}

TEST(Registers, WatchdogDoesNotFireWhenHealthyDisabledOrFed)
{
    CardRig rig;
    mmio_w(rig, FPG_RST_WDT_CTRL, 1);
    for (uint64_t t = 1; t <= 100; ++t)  // healthy: FPGRayIF keeps it alive
        fpg_card_tick(rig.card(), t * kSec);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 0u);

    fpg_card_set_stalled(rig.card(), 1);
    for (uint64_t t = 101; t <= 200; t += 5) {  // hung, but software feeds it
        fpg_card_tick(rig.card(), t * kSec);
        mmio_w(rig, FPG_RST_WDT_ALIVE, 1);
    }
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 0u);

    mmio_w(rig, FPG_RST_WDT_CTRL, 0);  // disabled: hung forever
    fpg_card_tick(rig.card(), 1000 * kSec);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 0u);
    EXPECT_TRUE(rig.reg(FPG_REG_STATUS) & FPG_STATUS_STALLED);

    mmio_w(rig, FPG_RST_WDT_CTRL, 1);  // enabling restarts the timeout
    fpg_card_tick(rig.card(), 1005 * kSec);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 0u);
    fpg_card_tick(rig.card(), 1010 * kSec);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 1u);
    // time does not go backwards
    fpg_card_tick(rig.card(), 5 * kSec);
    EXPECT_EQ(rig.reg(FPG_REG_RESETS), 1u);
}

TEST(Registers, ErrorBitsAreWriteOneToClear)
{
    CardRig rig;
    fpg_card_raise_error(rig.card(), FPG_ERR_DMA | FPG_ERR_OVERFLOW);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), FPG_ERR_DMA | FPG_ERR_OVERFLOW);
    mmio_w(rig, FPG_REG_OFFSET(FPG_REG_ERROR), FPG_ERR_DMA);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), uint32_t(FPG_ERR_OVERFLOW));
    mmio_w(rig, FPG_REG_OFFSET(FPG_REG_ERROR), FPG_ERR_ALL);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
}

TEST(Registers, RejectsImpossibleConfigurations)
{
    fpg_card_config cfg;
    fpg_card_config_default(&cfg);
    fpg_card_config bad = cfg;
    bad.ram_lines = 1;
    EXPECT_EQ(fpg_card_new(&bad, 0), nullptr);
    bad = cfg;
    bad.outbuf_blocks = 8;
    EXPECT_EQ(fpg_card_new(&bad, 0), nullptr);
    bad = cfg;
    bad.functions = 0x100;
    EXPECT_EQ(fpg_card_new(&bad, 0), nullptr);
    bad = cfg;
    bad.threads = 0;
    EXPECT_EQ(fpg_card_new(&bad, 0), nullptr);
    fpg_card *c = fpg_card_new(&cfg, 0);  // 256 MiB default costs nothing until used
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(fpg_card_read_register(c, FPG_REG_RAM_LINES), FPG_RAM_LINES_DEFAULT);
    fpg_card_free(c);
}

}  // namespace
