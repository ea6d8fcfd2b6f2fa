// SPDX-License-Identifier: MIT
// The shared DMA period schedule (include/fpgray/schedule.h), checked
// against its specification by walking every step.
#include <gtest/gtest.h>

#include "fpgray/schedule.h"

namespace {

struct Walk {
    uint64_t read_blocks = 0, written_blocks = 0;
    uint32_t first_write_step = UINT32_MAX, steps = 0;
    bool in_order = true, causal = true;
};

// Independent restatement: the output block k of unit u needs the command
// block and all blocks of units 0..u.
Walk walk(const fpg_sched &s)
{
    Walk w;
    fpg_sched_iter it{};
    fpg_period rd, wr;
    uint32_t next_rd = 0, next_wr = 0;
    while (fpg_sched_next(&s, &it, &rd, &wr)) {
        if (rd.active) {
            w.in_order &= rd.index == next_rd++;
            w.in_order &= rd.first_block == w.read_blocks;
            w.read_blocks += rd.data_blocks;
            w.in_order &= rd.data_blocks == FPG_DMA_PERIOD_BLOCKS || w.read_blocks == s.in_blocks;
        }
        if (wr.active) {
            if (w.first_write_step == UINT32_MAX)
                w.first_write_step = w.steps;
            w.in_order &= wr.index == next_wr++;
            w.in_order &= wr.first_block == w.written_blocks;
            w.written_blocks += wr.data_blocks;
            const uint64_t last_unit = (w.written_blocks - 1) / s.wr_pattern;
            const uint64_t needed = 1 + (last_unit + 1) * s.rd_pattern;
            w.causal &= w.read_blocks >= needed;
        }
        w.steps++;
    }
    return w;
}

TEST(Schedule, CoversEveryBlockOnceInOrderAndNeverWaitsForLaterInput)
{
    const uint32_t units[] = {1, 2, 511, 512, 1023, 1024, 1025, 4096, 100000};
    const uint32_t patterns[][2] = {{1, 1}, {2, 1}, {2, 2}, {4, 1}, {6, 2}, {1, 0}, {0, 1}, {4, 0}};
    for (uint32_t n : units)
        for (auto p : patterns)
            for (uint32_t off : {0u, 1u, 2u, 3u}) {
                fpg_sched s;
                int rc = fpg_sched_init(&s, FPG_CMD(FPG_OP_NOP, n), p[0], p[1], off, 1u << 24);
                if (off > s.rd_periods) {
                    EXPECT_EQ(rc, FPG_SCHED_E_OFFSET);
                    continue;
                }
                ASSERT_EQ(rc, FPG_SCHED_OK) << n << " " << p[0] << "/" << p[1] << " off " << off;
                EXPECT_EQ(s.in_blocks, 1 + uint64_t(n) * p[0]);
                EXPECT_EQ(s.out_blocks, uint64_t(n) * p[1]);
                Walk w = walk(s);
                EXPECT_TRUE(w.in_order);
                EXPECT_TRUE(w.causal) << n << " " << p[0] << "/" << p[1] << " off " << off;
                EXPECT_EQ(w.read_blocks, s.in_blocks);
                EXPECT_EQ(w.written_blocks, s.out_blocks);
                EXPECT_EQ(w.steps, s.steps);
                if (s.out_blocks) {
                    EXPECT_GE(w.first_write_step, off);
                }
            }
}

TEST(Schedule, KdIntIsFullDuplexWithOneWriteEverySecondPeriod)
{
    // thesis 4.5: 2 blocks in, 1 out: continuous read, write every second
    fpg_sched s;
    ASSERT_EQ(fpg_sched_init(&s, FPG_CMD(FPG_OP_KDINT, 512 * 100), 2, 1, 1, 8192), FPG_SCHED_OK);
    fpg_sched_iter it{};
    fpg_period rd, wr;
    int both = 0, writes = 0;
    while (fpg_sched_next(&s, &it, &rd, &wr)) {
        both += rd.active && wr.active;
        writes += wr.active;
    }
    EXPECT_EQ(s.rd_periods, 101u);  // command block spills into one more period
    EXPECT_EQ(writes, 50);
    EXPECT_GE(both, 48);
    EXPECT_LE(s.max_occupancy, 2048u);
}

TEST(Schedule, RefusesBadArgumentsAndOverflow)
{
    fpg_sched s;
    EXPECT_EQ(fpg_sched_init(&s, FPG_CMD(FPG_OP_NOP, 0), 1, 1, 0, 8192), FPG_SCHED_E_UNITS);
    EXPECT_EQ(fpg_sched_init(&s, FPG_CMD(FPG_OP_NOP, 5), 0, 0, 0, 8192), FPG_SCHED_E_PATTERN);
    EXPECT_EQ(fpg_sched_init(&s, FPG_CMD(FPG_OP_NOP, 5), 256, 1, 0, 8192), FPG_SCHED_E_PATTERN);
    EXPECT_EQ(fpg_sched_init(&s, FPG_CMD(FPG_OP_NOP, 5), 1, 1, 2, 8192), FPG_SCHED_E_OFFSET);
    // all of 20000 NOP results held before the first write: more than 8192
    EXPECT_EQ(fpg_sched_init(&s, FPG_CMD(FPG_OP_NOP, 20000), 1, 1, 20, 8192), FPG_SCHED_E_OVERFLOW);
    EXPECT_EQ(fpg_sched_init(&s, FPG_CMD(FPG_OP_NOP, 20000), 1, 1, 1, 8192), FPG_SCHED_OK);
    // the largest command
    EXPECT_EQ(fpg_sched_init(&s, FPG_CMD(FPG_OP_KDINT, FPG_CMD_MAX_UNITS), 2, 1, 1, 8192),
              FPG_SCHED_OK);
    EXPECT_EQ(s.units, FPG_CMD_MAX_UNITS);
}

}  // namespace
