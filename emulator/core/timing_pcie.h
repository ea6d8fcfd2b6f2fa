/* SPDX-License-Identifier: MIT */
/*
 * The PCIe side of a timed transfer (thesis 4.5, 4.7.11, 5.1): the driver's
 * schedule of 1024-block DMA periods (include/fpgray/schedule.h) over a
 * Gen2 x4 link (2 GB/s) into FPGRayIF, which takes one 128-bit block a
 * cycle; each period costs the driver's setup, each transfer its call.
 * All times are card cycles from the start of the call.
 */
#ifndef FPGRAY_TIMING_PCIE_H
#define FPGRAY_TIMING_PCIE_H

#include <stddef.h>
#include <stdint.h>

#include "timing_design.h"
#include "timing_model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* When ray i's last input block reaches the card, for n rays of
 * in_blocks blocks each (read periods back to back). 0, or -1 for a
 * transfer the schedule refuses. */
int fpg_pcie_arrivals(const struct fpg_design *d, size_t n,
		      unsigned in_blocks, uint64_t *arrive);

/* The cycles of the whole transfer: the reads, and the writes that wait
 * for each result's theoretical output time (times[i].out, on the same
 * clock as the arrivals), padding read as empty words at link rate.
 * 0 if the schedule refuses the transfer. */
uint64_t fpg_pcie_transfer_cycles(const struct fpg_design *d, size_t n,
				  unsigned in_blocks, unsigned out_blocks,
				  const struct fpg_tm_ray_time *times);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_TIMING_PCIE_H */
