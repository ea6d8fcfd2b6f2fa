/* SPDX-License-Identifier: MIT */
/*
 * The DDR3 memory and its controller (timing_ddr3.h). The numbers are in
 * docs/timing.md, "The RAM", with where each comes from.
 */
#include "timing_ddr3.h"

#include <string.h>

static uint64_t max64(uint64_t a, uint64_t b)
{
	return a > b ? a : b;
}

static uint64_t ceil_div(uint64_t a, uint64_t b)
{
	return (a + b - 1) / b;
}

void fpg_ddr3_default(struct fpg_ddr3_params *p)
{
	memset(p, 0, sizeof(*p));
	p->design_ps = 10000;
	p->tck_ps = 1875;
	/* DDR3-1066F (7-7-7), JEDEC JESD79-3: 13.125 ns = 7 clocks */
	p->cl = 7;
	p->cwl = 6;
	p->trcd = 7;
	p->trp = 7;
	p->tras = 20;  /* 37.5 ns */
	p->trtp = 4;   /* max(4 clocks, 7.5 ns) */
	p->twr = 8;    /* 15 ns */
	p->twtr = 4;   /* max(4 clocks, 7.5 ns) */
	p->trrd = 6;   /* 2 KB page: max(4 clocks, 10 ns) */
	p->tfaw = 27;  /* 2 KB page: 50 ns */
	p->tccd = 4;
	p->trfc = 59;  /* 1 Gb: 110 ns */
	p->trefi = 4160; /* 7.8 us */
	/* a 128-bit line is 4 beats of the 32-bit bus: burst chop 4 */
	p->burst = 2;
	p->banks = 8;
	/* 1,024 columns of two x16 chips side by side: 4 KB a row */
	p->row_lines = 256;
	p->queue = 8;
	p->open_page = 0;
	/* the thesis' 18-cycle access (5.3.1) less the DRAM's own 30 ns for
	 * a read of a closed row: docs/timing.md */
	p->ctrl_cycles = 15;
}

int fpg_ddr3_check(const struct fpg_ddr3_params *p, const char **why)
{
	const char *w = NULL;

	if (!p->design_ps || !p->tck_ps)
		w = "ddr3 clock periods must be positive";
	else if (!p->banks || p->banks > FPG_DDR3_MAX_BANKS)
		w = "ddr3 banks must be 1..16";
	else if (!p->row_lines)
		w = "ddr3 row_lines must be positive";
	else if (!p->queue || p->queue > FPG_DDR3_MAX_QUEUE)
		w = "ddr3 queue must be 1..64";
	else if (!p->burst || !p->tccd || !p->trefi || p->trefi <= p->trfc + p->trp)
		w = "ddr3 burst, tCCD and tREFI must be positive, tREFI above tRFC + tRP";
	if (why)
		*why = w;
	return w ? -1 : 0;
}

/* log2 of d if it is a power of two, else 64 (divide) */
static uint32_t shift_of(uint64_t d)
{
	uint32_t s = 0;

	if (!d || (d & (d - 1)))
		return 64;
	while ((1ull << s) != d)
		s++;
	return s;
}

/* a / d and a % d, by a shift where d is a power of two (shift < 64):
 * the same numbers, without a division per request */
static uint64_t div_by(uint64_t a, uint64_t d, uint32_t shift)
{
	return shift < 64 ? a >> shift : a / d;
}

static uint64_t mod_by(uint64_t a, uint64_t d, uint32_t shift)
{
	return shift < 64 ? a & (d - 1) : a % d;
}

static uint64_t ceil_div_by(uint64_t a, uint64_t d, uint32_t shift)
{
	return div_by(a + d - 1, d, shift);
}

static uint64_t gcd64(uint64_t a, uint64_t b)
{
	while (b) {
		uint64_t r = a % b;

		a = b;
		b = r;
	}
	return a;
}

void fpg_ddr3_init(struct fpg_ddr3 *m, const struct fpg_ddr3_params *p)
{
	uint32_t b;
	uint64_t g;

	memset(m, 0, sizeof(*m));
	m->p = *p;
	for (b = 0; b < FPG_DDR3_MAX_BANKS; ++b)
		m->bank[b].row = -1;
	m->next_ref = p->trefi;
	m->row_shift = shift_of(p->row_lines);
	m->bank_shift = shift_of(p->banks);
	m->queue_shift = shift_of(p->queue);
	/* ceil(t x design / tck) = ceil(t x (design/g) / (tck/g)): the
	 * same value for every t, the divisor a power of two more often */
	g = gcd64(p->design_ps, p->tck_ps);
	if (!g)
		g = 1;
	m->design_num = m->design_den = p->design_ps / g;
	m->mem_num = m->mem_den = p->tck_ps / g;
	m->mem_den_shift = shift_of(m->mem_den);
	m->design_den_shift = shift_of(m->design_den);
}

/* design cycles to the first memory clock at or after them, and back */
static uint64_t to_mem(const struct fpg_ddr3 *m, uint64_t t)
{
	return ceil_div_by(t * m->design_num, m->mem_den, m->mem_den_shift);
}

static uint64_t to_design(const struct fpg_ddr3 *m, uint64_t clk)
{
	return ceil_div_by(clk * m->mem_num, m->design_den, m->design_den_shift);
}

static uint64_t queue_slot(const struct fpg_ddr3 *m)
{
	return mod_by(m->accepted, m->p.queue, m->queue_shift);
}

uint64_t fpg_ddr3_ready(const struct fpg_ddr3 *m, uint64_t t)
{
	/* the oldest of the last `queue` requests leaves the queue when its
	 * column command issues; column commands go in order */
	if (m->accepted < m->p.queue)
		return t;
	return max64(t, m->slot[queue_slot(m)]);
}

/* Closed-page bank management: a row with no access queued behind its last
 * one is precharged at once (auto-precharge, after tRAS and tRTP/tWR). A
 * request taken at clock a finds the row closed if the bank's last column
 * command was issued before a: nothing to that row was waiting then. */
static void settle(struct fpg_ddr3 *m, uint32_t b, uint64_t a)
{
	struct fpg_ddr3_bank *bk = &m->bank[b];

	if (m->p.open_page || bk->row < 0 || bk->last_col >= a)
		return;
	bk->row = -1;
	bk->ready = max64(bk->ready, bk->pre_ok + m->p.trp);
}

/* A refresh due at `due`: every bank precharged once it may (tRAS, tRTP,
 * tWR of what was issued), then REFRESH, tRFC with nothing else. */
static void refresh(struct fpg_ddr3 *m, uint64_t due)
{
	const struct fpg_ddr3_params *p = &m->p;
	uint64_t start = max64(due, m->floor), pre, ref, end;
	int open = 0;
	uint32_t b;

	start = max64(start, m->last_act_cmd);
	start = max64(start, m->last_col_cmd + 1);
	pre = start;
	for (b = 0; b < p->banks; ++b) {
		settle(m, b, start);
		if (m->bank[b].row >= 0) {
			open = 1;
			pre = max64(pre, m->bank[b].pre_ok);
		}
	}
	ref = open ? pre + p->trp : start;
	for (b = 0; b < p->banks; ++b)
		if (m->bank[b].row < 0)
			ref = max64(ref, m->bank[b].ready); /* auto-precharges done */
	end = ref + p->trfc;
	for (b = 0; b < p->banks; ++b) {
		m->bank[b].row = -1;
		m->bank[b].ready = end;
	}
	m->floor = end;
	m->next_ref += p->trefi;
	m->refreshes++;
}

struct plan {
	enum fpg_ddr3_kind kind;
	uint64_t act, col;
};

/* The commands of one request on the current state, committing nothing
 * but the closing of rows that closed before it came. */
static void plan(struct fpg_ddr3 *m, uint64_t a, uint64_t line,
		 int write, struct plan *pl)
{
	const struct fpg_ddr3_params *p = &m->p;
	uint64_t page = div_by(line, p->row_lines, m->row_shift);
	uint32_t b = (uint32_t)mod_by(page, p->banks, m->bank_shift);
	int64_t row = (int64_t)div_by(page, p->banks, m->bank_shift);
	const struct fpg_ddr3_bank *bk = &m->bank[b];
	uint64_t base = max64(a, m->floor), col;

	settle(m, b, a);

	if (bk->row == row) {
		pl->kind = FPG_DDR3_ROW_HIT;
		pl->act = 0;
		col = max64(base, bk->act + p->trcd);
	} else {
		uint64_t act;

		if (bk->row >= 0) {
			/* PRECHARGE the open row: after tRAS and the last
			 * column command's tRTP/tWR (pre_ok), then tRP */
			pl->kind = FPG_DDR3_ROW_CONFLICT;
			act = max64(base, bk->pre_ok) + p->trp;
		} else {
			pl->kind = FPG_DDR3_ROW_MISS;
			act = max64(base, bk->ready);
		}
		act = max64(act, m->act_ok);                 /* tRRD */
		act = max64(act, m->act_hist[m->act_pos]);   /* tFAW */
		pl->act = act;
		col = act + p->trcd;
	}
	col = max64(col, m->col_ok);                         /* tCCD */
	col = max64(col, write ? m->wr_ok : m->rd_ok);       /* turnarounds */
	pl->col = col;
}

uint64_t fpg_ddr3_access(struct fpg_ddr3 *m, uint64_t t, uint64_t line,
			 int write, struct fpg_ddr3_info *info)
{
	const struct fpg_ddr3_params *p = &m->p;
	uint64_t a = to_mem(m, t), page, done, ret;
	struct fpg_ddr3_bank *bk;
	struct plan pl;
	uint32_t refs = 0;

	/* refreshes that fell due while the memory idled */
	while (m->next_ref <= a) {
		refresh(m, m->next_ref);
		refs++;
	}
	/* a refresh due before this request's column command goes first */
	for (;;) {
		plan(m, a, line, write, &pl);
		if (pl.col < m->next_ref)
			break;
		refresh(m, m->next_ref);
		refs++;
	}
	page = div_by(line, p->row_lines, m->row_shift);
	bk = &m->bank[mod_by(page, p->banks, m->bank_shift)];
	if (pl.kind != FPG_DDR3_ROW_HIT) {
		bk->row = (int64_t)div_by(page, p->banks, m->bank_shift);
		bk->act = pl.act;
		bk->pre_ok = pl.act + p->tras;
		m->act_ok = pl.act + p->trrd;
		m->act_hist[m->act_pos] = pl.act + p->tfaw;
		m->act_pos = (m->act_pos + 1) % 4;
		m->last_act_cmd = max64(m->last_act_cmd, pl.act);
	}
	if (write) {
		done = pl.col + p->cwl + p->burst;
		bk->pre_ok = max64(bk->pre_ok, done + p->twr);
		m->rd_ok = max64(m->rd_ok, done + p->twtr);
	} else {
		done = pl.col + p->cl + p->burst;
		bk->pre_ok = max64(bk->pre_ok, pl.col + p->trtp);
		/* READ to WRITE: RL + tCCD + 2 - WL (JESD79-3) */
		m->wr_ok = max64(m->wr_ok, pl.col + p->cl + p->tccd + 2 > p->cwl ?
				 pl.col + p->cl + p->tccd + 2 - p->cwl : 0);
	}
	bk->last_col = pl.col;
	m->col_ok = pl.col + p->tccd;
	m->last_col_cmd = pl.col;
	/* the data at the port: the next design clock edge after the burst,
	 * then the controller's fixed pipeline; answers in order */
	ret = to_design(m, done) + p->ctrl_cycles;
	ret = max64(ret, m->last_ret);
	m->last_ret = ret;
	m->slot[queue_slot(m)] = to_design(m, pl.col);
	m->accepted++;
	if (pl.kind == FPG_DDR3_ROW_HIT)
		m->hits++;
	else if (pl.kind == FPG_DDR3_ROW_MISS)
		m->misses++;
	else
		m->conflicts++;
	if (info) {
		info->kind = pl.kind;
		info->refreshes = refs;
		info->act = pl.act;
		info->col = pl.col;
	}
	return ret;
}

uint64_t fpg_ddr3_max_latency(const struct fpg_ddr3_params *p)
{
	/* each request ahead in the queue adds at most every constraint
	 * once; refreshes at most every tREFI, each at most its own span */
	uint64_t per = (uint64_t)p->tras + p->trp + p->trcd + p->trtp + p->twr +
		       p->twtr + p->trrd + p->tfaw + p->tccd + 2ull * p->cl +
		       2ull * p->cwl + 2ull * p->burst + 2;
	uint64_t ref = (uint64_t)p->trp + p->trfc + p->tras + p->twr + p->cwl +
		       p->burst + p->trtp + p->tccd + 1;
	uint64_t span = (p->queue + 1ull) * per, nref = 2 + span / p->trefi;
	uint64_t mclk = span + nref * ref + (uint64_t)p->design_ps / p->tck_ps + 1;

	return ceil_div(mclk * p->tck_ps, p->design_ps) + p->ctrl_cycles + 2;
}
