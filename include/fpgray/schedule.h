/* SPDX-License-Identifier: MIT */
/*
 * The DMA transfer schedule (thesis 4.5 and 4.7.11, transfer_DMA_simul):
 * how one transfer of N units with a read pattern R (blocks per unit sent to
 * the card), a write pattern W (blocks per unit returned) and a
 * write-after-read offset O splits into 1024-block DMA periods.
 *
 * Shared, as the only code in include/, by the kernel driver and the
 * library's in-process backend, so that both move exactly the same blocks
 * in exactly the same order.
 *
 * The rules:
 *  - the input stream is the command block followed by N*R blocks, padded
 *    with zero blocks to whole periods (the card ignores zero blocks when
 *    no command is active);
 *  - the output stream is N*W blocks, read in whole periods; the blocks
 *    after the last result are empty words and are cropped;
 *  - each step is one period: it reads the next input period (while there
 *    is one) and, full duplex, writes back the next output period if
 *      (a) at least O steps have passed (the thesis' offset), and
 *      (b) every input block that output period depends on has been sent
 *          in this step or before, so a write never waits for input that
 *          is only scheduled later (no deadlock, whatever O is);
 *  - the schedule is refused if at any step the card would hold more
 *    finished blocks than its output buffer, so results are never dropped.
 *    An operation without input (STORE) is exempt: the card produces its
 *    blocks only as the host drains them.
 */
#ifndef FPGRAY_SCHEDULE_H
#define FPGRAY_SCHEDULE_H

#include "hw.h"

#define FPG_SCHED_OK            0
#define FPG_SCHED_E_UNITS      -1  /* units 0 or > FPG_CMD_MAX_UNITS */
#define FPG_SCHED_E_PATTERN    -2  /* both patterns zero, or > 255 */
#define FPG_SCHED_E_OFFSET     -3  /* offset beyond the read periods */
#define FPG_SCHED_E_OVERFLOW   -4  /* output buffer would overflow */

struct fpg_sched {
	fpg_u32 units;
	fpg_u32 rd_pattern;
	fpg_u32 wr_pattern;
	fpg_u32 offset;
	fpg_u64 in_blocks;   /* command block + units * rd_pattern */
	fpg_u64 out_blocks;  /* units * wr_pattern */
	fpg_u32 rd_periods;
	fpg_u32 wr_periods;
	fpg_u32 steps;
	fpg_u64 max_occupancy; /* most finished blocks held by the card */
};

/* One period of one direction within a step. */
struct fpg_period {
	int active;          /* this direction moves a period in this step */
	fpg_u32 index;       /* period number in its direction */
	fpg_u64 first_block; /* stream position of its first block */
	fpg_u32 data_blocks; /* blocks that carry data (rest is padding) */
};

struct fpg_sched_iter {
	fpg_u32 step;
	fpg_u32 next_rd;
	fpg_u32 next_wr;
};

static inline fpg_u64 fpg_sched_div_up(fpg_u64 a, fpg_u64 b)
{
	return (a + b - 1) / b;
}

/* Output blocks the card can have finished after receiving b input blocks. */
static inline fpg_u64 fpg_sched_out_avail(const struct fpg_sched *s, fpg_u64 b)
{
	fpg_u64 done;

	if (b == 0)
		return 0;
	if (s->rd_pattern == 0)
		done = s->units;
	else
		done = (b - 1) / s->rd_pattern;
	if (done > s->units)
		done = s->units;
	return done * s->wr_pattern;
}

/* Index of the last input period that output period j depends on. */
static inline fpg_u32 fpg_sched_rd_needed(const struct fpg_sched *s, fpg_u32 j)
{
	fpg_u64 end = (fpg_u64)(j + 1) * FPG_DMA_PERIOD_BLOCKS;
	fpg_u64 units, need;

	if (end > s->out_blocks)
		end = s->out_blocks;
	units = fpg_sched_div_up(end, s->wr_pattern);
	need = 1 + units * s->rd_pattern;
	return (fpg_u32)(fpg_sched_div_up(need, FPG_DMA_PERIOD_BLOCKS) - 1);
}

/*
 * Advance the iterator by one step. Returns 1 and fills rd/wr (either may be
 * inactive) while steps remain, 0 when the transfer is complete.
 */
static inline int fpg_sched_next(const struct fpg_sched *s,
				 struct fpg_sched_iter *it,
				 struct fpg_period *rd, struct fpg_period *wr)
{
	fpg_u64 left;

	rd->active = 0;
	wr->active = 0;
	if (it->next_rd >= s->rd_periods && it->next_wr >= s->wr_periods)
		return 0;

	if (it->next_rd < s->rd_periods) {
		rd->active = 1;
		rd->index = it->next_rd;
		rd->first_block = (fpg_u64)it->next_rd * FPG_DMA_PERIOD_BLOCKS;
		left = s->in_blocks - rd->first_block;
		rd->data_blocks = left < FPG_DMA_PERIOD_BLOCKS ?
				  (fpg_u32)left : FPG_DMA_PERIOD_BLOCKS;
		it->next_rd++;
	}

	if (it->next_wr < s->wr_periods && it->step >= s->offset &&
	    fpg_sched_rd_needed(s, it->next_wr) < it->next_rd) {
		wr->active = 1;
		wr->index = it->next_wr;
		wr->first_block = (fpg_u64)it->next_wr * FPG_DMA_PERIOD_BLOCKS;
		left = s->out_blocks - wr->first_block;
		wr->data_blocks = left < FPG_DMA_PERIOD_BLOCKS ?
				  (fpg_u32)left : FPG_DMA_PERIOD_BLOCKS;
		it->next_wr++;
	}

	it->step++;
	return 1;
}

/*
 * Plan a transfer. command is the command word (only its unit count is
 * used: the schedule does not depend on the opcode, so new operations need
 * no driver change). outbuf_blocks is the card's FPG_REG_OUTBUF_SIZE.
 */
static inline int fpg_sched_init(struct fpg_sched *s, fpg_u32 command,
				 fpg_u32 rd_pattern, fpg_u32 wr_pattern,
				 fpg_u32 offset, fpg_u32 outbuf_blocks)
{
	struct fpg_sched_iter it = { 0, 0, 0 };
	struct fpg_period rd, wr;
	fpg_u64 sent = 0, written = 0, held;

	s->units = FPG_CMD_UNITS(command);
	s->rd_pattern = rd_pattern;
	s->wr_pattern = wr_pattern;
	s->offset = offset;
	s->max_occupancy = 0;
	s->steps = 0;
	if (s->units == 0)
		return FPG_SCHED_E_UNITS;
	if ((rd_pattern == 0 && wr_pattern == 0) || rd_pattern > 255 ||
	    wr_pattern > 255)
		return FPG_SCHED_E_PATTERN;

	s->in_blocks = 1 + (fpg_u64)s->units * rd_pattern;
	s->out_blocks = (fpg_u64)s->units * wr_pattern;
	s->rd_periods = (fpg_u32)fpg_sched_div_up(s->in_blocks,
						  FPG_DMA_PERIOD_BLOCKS);
	s->wr_periods = (fpg_u32)fpg_sched_div_up(s->out_blocks,
						  FPG_DMA_PERIOD_BLOCKS);
	if (offset > s->rd_periods)
		return FPG_SCHED_E_OFFSET;

	/* Walk the steps once: count them and find the peak occupancy. The
	 * card's read of a period and its write of one run concurrently, so
	 * the peak is taken after the read and before the write.
	 */
	while (fpg_sched_next(s, &it, &rd, &wr)) {
		if (rd.active)
			sent = rd.first_block + rd.data_blocks;
		held = rd_pattern ? fpg_sched_out_avail(s, sent) - written : 0;
		if (held > s->max_occupancy)
			s->max_occupancy = held;
		if (wr.active)
			written += wr.data_blocks;
	}
	s->steps = it.step;
	if (s->max_occupancy > outbuf_blocks)
		return FPG_SCHED_E_OVERFLOW;
	return FPG_SCHED_OK;
}

#endif /* FPGRAY_SCHEDULE_H */
