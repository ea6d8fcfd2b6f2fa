/* SPDX-License-Identifier: MIT */
/*
 * Card time of a transfer over PCIe. Reads stream at the slower of the
 * link (16 bytes at pcie_mb_per_s) and FPGRayIF (one block a cycle); a
 * write period reads result blocks in order, each as soon as it is in the
 * output buffer, and its padding at link rate. Steps follow the driver's
 * schedule: a step ends when its read and its write are both done.
 *
 * Simplification (docs/timing.md): the arrivals assume read periods back
 * to back; that a step's read also waits for the previous step's write is
 * counted in the total only. Exact for batches whose input fits one
 * period (up to 511 rays).
 */
#include "timing_pcie.h"

#include "fpgray/schedule.h"

static double link_cycles_per_block(const struct fpg_design *d)
{
	return 16.0 * d->clock_mhz / d->pcie_mb_per_s;
}

static double read_cycles_per_block(const struct fpg_design *d)
{
	double link = link_cycles_per_block(d);

	return link > 1.0 ? link : 1.0;
}

static double ns_to_cycles(const struct fpg_design *d, uint32_t ns)
{
	return (double)ns * d->clock_mhz / 1000.0;
}

static int plan(const struct fpg_design *d, size_t n, unsigned in_blocks,
		unsigned out_blocks, struct fpg_sched *s)
{
	if (n == 0 || n > FPG_CMD_MAX_UNITS)
		return -1;
	/* the period size is the card's and the driver's NUM_BLOCKS */
	if (d->dma_period_blocks != FPG_DMA_PERIOD_BLOCKS)
		return -1;
	return fpg_sched_init(s, FPG_CMD(FPG_OP_KDINT, (uint32_t)n), in_blocks,
			      out_blocks, 1, 0xffffffffu) ? -1 : 0;
}

int fpg_pcie_arrivals(const struct fpg_design *d, size_t n,
		      unsigned in_blocks, uint64_t *arrive)
{
	struct fpg_sched s;
	double t0 = ns_to_cycles(d, d->call_overhead_ns);
	double per = ns_to_cycles(d, d->dma_period_overhead_ns);
	double rate = read_cycles_per_block(d);
	size_t i;

	if (plan(d, n, in_blocks, 1, &s))
		return -1;
	for (i = 0; i < n; ++i) {
		uint64_t b = (uint64_t)in_blocks * (i + 1); /* its last block */
		uint64_t p = b / FPG_DMA_PERIOD_BLOCKS;
		double when = t0 + (double)(p + 1) * per + (double)(b + 1) * rate;

		arrive[i] = (uint64_t)when + 1;
	}
	return 0;
}

uint64_t fpg_pcie_transfer_cycles(const struct fpg_design *d, size_t n,
				  unsigned in_blocks, unsigned out_blocks,
				  const struct fpg_tm_ray_time *times)
{
	struct fpg_sched s;
	struct fpg_sched_iter it = { 0, 0, 0 };
	struct fpg_period rd, wr;
	double t = ns_to_cycles(d, d->call_overhead_ns);
	double per = ns_to_cycles(d, d->dma_period_overhead_ns);
	double rate = read_cycles_per_block(d), link = link_cycles_per_block(d);

	if (plan(d, n, in_blocks, out_blocks, &s))
		return 0;
	while (fpg_sched_next(&s, &it, &rd, &wr)) {
		double start = t + per, rend = start, wend = start;
		uint32_t j;

		if (rd.active)
			rend = start + FPG_DMA_PERIOD_BLOCKS * rate;
		if (wr.active) {
			for (j = 0; j < wr.data_blocks; ++j) {
				uint64_t ray = (wr.first_block + j) / out_blocks;
				double ready = (double)times[ray].out;

				wend = (wend > ready ? wend : ready) + link;
			}
			wend += (FPG_DMA_PERIOD_BLOCKS - wr.data_blocks) * link;
		}
		t = rend > wend ? rend : wend;
	}
	return (uint64_t)t + 1;
}
