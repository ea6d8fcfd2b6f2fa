/* SPDX-License-Identifier: MIT */
/*
 * The card's DDR3 memory behind its controller, for the cycle model: the
 * Arria V GX Starter Kit's two x16 1 Gb DDR3-1066 chips as one 32-bit
 * interface at 533 MHz (thesis 5.0), reached through the FPGA's hard memory
 * controller from the 100 MHz design (thesis 4.7.2 "DDR3 Controller").
 *
 * What it models (docs/timing.md, "The RAM"): eight banks with one open row
 * each (row hit: READ; row closed: ACTIVATE + READ; another row open:
 * PRECHARGE + ACTIVATE + READ) with the JEDEC timings tRCD, CL, tRP, tRAS,
 * tRTP, tRRD, tFAW, tCCD and, for writes, CWL, tWR, tWTR; periodic refresh
 * (tREFI, tRFC, all banks precharged first); closed-page bank management
 * (a row stays open only for the accesses queued to it); a command queue of a fixed
 * depth whose look-ahead opens a request's row while older requests are
 * still reading (bank management ahead of the column command); column
 * commands and data in the order the requests came in; and the
 * controller's fixed pipeline (clock crossing, PHY, read FIFO).
 *
 * Every request is scheduled when it is accepted: a later request never
 * moves an earlier one, so the answer is known at once and the model is
 * deterministic. Times are absolute design cycles (the caller's clock);
 * inside, memory clocks.
 */
#ifndef FPGRAY_TIMING_DDR3_H
#define FPGRAY_TIMING_DDR3_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FPG_DDR3_MAX_BANKS 16u
#define FPG_DDR3_MAX_QUEUE 64u

struct fpg_ddr3_params {
	uint32_t design_ps;   /* the design's clock period: 10,000 (100 MHz) */
	uint32_t tck_ps;      /* the memory clock period: 1,875 (533 MHz) */
	/* JEDEC timings in memory clocks */
	uint32_t cl, cwl, trcd, trp, tras, trtp, twr, twtr, trrd, tfaw, tccd;
	uint32_t trfc, trefi;
	uint32_t burst;       /* clocks a line's data takes on the bus */
	/* geometry and the controller */
	uint32_t banks;       /* 8 */
	uint32_t row_lines;   /* 128-bit lines in one row of the interface */
	uint32_t queue;       /* the controller's command queue */
	uint32_t open_page;   /* 1: rows stay open until another row needs the
			       * bank; 0 (the controller's default): a row is
			       * closed after its last queued access */
	uint32_t ctrl_cycles; /* fixed pipeline, design cycles */
};

/* What one access met (for the statistics and the tests). */
enum fpg_ddr3_kind {
	FPG_DDR3_ROW_HIT = 0,
	FPG_DDR3_ROW_MISS = 1,     /* the bank had no open row */
	FPG_DDR3_ROW_CONFLICT = 2, /* another row was open */
};

struct fpg_ddr3_info {
	enum fpg_ddr3_kind kind;
	uint32_t refreshes;   /* refreshes done before this access's commands */
	uint64_t act, col;    /* its ACTIVATE (if any) and READ/WRITE, memory clocks */
};

struct fpg_ddr3_bank {
	int64_t row;          /* open row, -1: precharged */
	uint64_t act;         /* its last ACTIVATE */
	uint64_t ready;       /* earliest ACTIVATE (precharge or refresh done) */
	uint64_t pre_ok;      /* earliest PRECHARGE after its last column command */
	uint64_t last_col;    /* its last READ/WRITE */
};

struct fpg_ddr3 {
	struct fpg_ddr3_params p;
	struct fpg_ddr3_bank bank[FPG_DDR3_MAX_BANKS];
	uint64_t act_hist[4]; /* earliest ACTIVATE by tFAW after each of the
			       * last four, ring (the oldest at act_pos) */
	uint32_t act_pos;
	uint64_t act_ok;      /* earliest ACTIVATE by tRRD */
	uint64_t col_ok;      /* earliest READ/WRITE by tCCD */
	uint64_t rd_ok, wr_ok;/* earliest READ after a write (tWTR), WRITE after a read */
	uint64_t last_act_cmd, last_col_cmd; /* the last commands issued */
	uint64_t next_ref;    /* the next refresh is due */
	uint64_t floor;       /* nothing before: the last refresh's end */
	uint64_t last_ret;    /* in-order return: the last answer, design cycles */
	uint64_t slot[FPG_DDR3_MAX_QUEUE]; /* queue slots: free at this design cycle */
	uint64_t accepted;    /* requests accepted */
	/* derived by fpg_ddr3_init from p, so that a request needs no
	 * division where a divisor is a power of two (the defaults): each
	 * is the divisor's log2, or 64 where it is not a power of two */
	uint32_t row_shift, bank_shift, queue_shift;
	/* the clock ratio in lowest terms: design cycles x design_num /
	 * mem_den are memory clocks, memory clocks x mem_num / design_den
	 * design cycles (10,000:1,875 = 16:3) */
	uint64_t design_num, mem_den, mem_num, design_den;
	uint32_t mem_den_shift, design_den_shift;
	/* statistics */
	uint64_t hits, misses, conflicts, refreshes;
};

/* The Starter Kit's DDR3-1066F (7-7-7) behind the hard controller. */
void fpg_ddr3_default(struct fpg_ddr3_params *p);

/* 0, or -1 with a reason if a parameter is out of range. */
int fpg_ddr3_check(const struct fpg_ddr3_params *p, const char **why);

/* All banks precharged, the first refresh due after tREFI. */
void fpg_ddr3_init(struct fpg_ddr3 *m, const struct fpg_ddr3_params *p);

/* The earliest design cycle >= t at which the queue takes a request. */
uint64_t fpg_ddr3_ready(const struct fpg_ddr3 *m, uint64_t t);

/*
 * Accept a read (write = 0) or write of 128-bit line `line` at design
 * cycle t, which must be >= fpg_ddr3_ready(m, t) and >= the previous
 * request's t. Returns the design cycle its data is at the port (reads
 * return in order). info may be NULL.
 */
uint64_t fpg_ddr3_access(struct fpg_ddr3 *m, uint64_t t, uint64_t line,
			 int write, struct fpg_ddr3_info *info);

/* An upper bound on fpg_ddr3_access() - t, in design cycles. */
uint64_t fpg_ddr3_max_latency(const struct fpg_ddr3_params *p);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_TIMING_DDR3_H */
