/* SPDX-License-Identifier: MIT */
/*
 * FPGRayIF (thesis 4.1, 4.7.2), the resetter and watchdog (4.7.1) and card
 * RAM. The functions themselves live in kdintersect.c and functions.c.
 */
#include "fpgray_card.h"

#include <stdlib.h>
#include <string.h>

#include "functions.h"
#include "kdintersect.h"
#include "kd_fast.h"
#include "kd_host_scene.h"
#include "workers.h"
#include "card_timing.h"

/* Rays per chunk handed to a worker thread. */
#define RAY_CHUNK 64

struct op_info {
	uint8_t op;
	uint8_t in, out;      /* blocks per unit */
	uint32_t fn;          /* FPG_FN_* needed, 0 = always present */
	uint8_t errcnt;       /* error counter class */
};

static const struct op_info ops[] = {
	{ FPG_OP_NOP, FPG_NOP_IN, FPG_NOP_OUT, 0, FPG_ERRCNT_COMMAND },
	{ FPG_OP_INV, FPG_INV_IN, FPG_INV_OUT, 0, FPG_ERRCNT_COMMAND },
	{ FPG_OP_LOAD, FPG_LOAD_IN, FPG_LOAD_OUT, 0, FPG_ERRCNT_MEMORY },
	{ FPG_OP_STORE, FPG_STORE_IN, FPG_STORE_OUT, 0, FPG_ERRCNT_MEMORY },
	{ FPG_OP_CHGSCN, FPG_CHGSCN_IN, FPG_CHGSCN_OUT,
	  FPG_FN_KDINT | FPG_FN_KDOCC | FPG_FN_KDINT_BARY, FPG_ERRCNT_CHGSCN },
	{ FPG_OP_KDINT, FPG_KDINT_IN, FPG_KDINT_OUT, FPG_FN_KDINT,
	  FPG_ERRCNT_KDINT },
	{ FPG_OP_KDINTB, FPG_KDINTB_IN, FPG_KDINTB_OUT, FPG_FN_KDINT_BARY,
	  FPG_ERRCNT_KDINT },
	{ FPG_OP_KDOCC, FPG_KDOCC_IN, FPG_KDOCC_OUT, FPG_FN_KDOCC,
	  FPG_ERRCNT_KDINT },
	{ FPG_OP_TRAV, FPG_TRAV_IN, FPG_TRAV_OUT, FPG_FN_TRAV, FPG_ERRCNT_TRAV },
	{ FPG_OP_INTERTRI, FPG_INTERTRI_IN, FPG_INTERTRI_OUT, FPG_FN_INTERTRI,
	  FPG_ERRCNT_INTERTRI },
	{ FPG_OP_INTERTRIB, FPG_INTERTRIB_IN, FPG_INTERTRIB_OUT,
	  FPG_FN_INTERTRI, FPG_ERRCNT_INTERTRI },
	{ FPG_OP_INTERS, FPG_INTERS_IN, FPG_INTERS_OUT, FPG_FN_INTERS,
	  FPG_ERRCNT_INTERS },
};

#define MAX_UNIT_BLOCKS 6

/* A ray of the KdINT family waiting in the pipeline. */
struct in_flight {
	struct inIntersectRay ray;
	uint64_t seq;   /* its place in the output buffer */
	uint8_t op;
	uint8_t slot;
};

/* Per-worker statistics, merged after a batch so that counts do not depend
 * on the number of threads. */
struct batch_stats {
	uint64_t rays;
	uint64_t ray_errors;
	/* a cache line each: workers count every ray, and two counters in
	 * one line would bounce it between the cores on every ray */
	char pad[48];
};

struct fpg_card {
	struct fpg_card_config cfg;

	/* card RAM; lines below ram_dirty may be non-zero */
	struct fpg_block *ram;
	uint64_t ram_dirty;

	/* input state machine */
	const struct op_info *op;  /* NULL when idle */
	int op_synth;              /* 0: answer "not synthesized" */
	uint32_t units_left;
	uint32_t arg;
	struct fpg_block stage[MAX_UNIT_BLOCKS];
	unsigned stage_n;
	int load_header;           /* LOAD: next unit is the address header */
	uint64_t mem_line;         /* LOAD/STORE: next RAM line */

	/* scene slots */
	struct fpg_scene scenes[FPG_SCENE_SLOTS];
	uint32_t cur_slot;
	struct fpg_hs_cache hs;    /* their host-side copies (kd_fast.h) */

	/* output buffer: a ring of result blocks written at their place in
	 * request order (resorting), read from head in order */
	struct fpg_block *ob;
	uint8_t *ob_valid;
	uint64_t ob_head, ob_tail;
	uint32_t ob_finished;

	/* rays in flight */
	struct in_flight *fl;
	size_t nfl;

	/* registers */
	uint32_t error;
	uint32_t resets;
	uint32_t errcnt[FPG_ERRCNT_COUNT];
	uint64_t rays;
	uint32_t rays_hi_latch;
	int reset_ack;

	/* resetter */
	int wdt_enabled;
	uint64_t now_ns, last_alive_ns;
	int stalled;

	/* PIO staging through the data window */
	struct fpg_block pio_in, pio_out;
	int pio_out_valid;

	/* test hooks */
	int manual;
	enum fpg_completion_order order;
	uint32_t seed;

	fpg_reset_hook reset_hook;
	void *reset_opaque;

	struct fpg_pool *pool;
	struct batch_stats *wstats;

	/* the card's clock (NULL: untimed); tm_base: trace index of fl[0] */
	struct fpg_card_timing *timing;
	long tm_base;
};

static const struct op_info *find_op(uint32_t op)
{
	size_t i;

	for (i = 0; i < sizeof(ops) / sizeof(ops[0]); ++i)
		if (ops[i].op == op)
			return &ops[i];
	return NULL;
}

static void count_error(struct fpg_card *c, uint32_t bit, unsigned cls,
			uint32_t n)
{
	c->error |= bit;
	if (c->errcnt[cls] > UINT32_MAX - n)
		c->errcnt[cls] = UINT32_MAX;
	else
		c->errcnt[cls] += n;
}

void fpg_card_config_default(struct fpg_card_config *cfg)
{
	cfg->functions = FPG_FN_ALL;
	cfg->ram_lines = FPG_RAM_LINES_DEFAULT;
	cfg->outbuf_blocks = FPG_OUTBUF_BLOCKS_DEFAULT;
	cfg->wdt_timeout_ms = FPG_WDT_TIMEOUT_MS_DEFAULT;
	cfg->threads = 1;
	cfg->design[0] = 0;
	cfg->kd_path = FPG_KD_PATH_FAST;
}

struct fpg_card *fpg_card_new(const struct fpg_card_config *cfg,
			      uint64_t now_ns)
{
	struct fpg_card *c;

	if (cfg->ram_lines < 2 || cfg->ram_lines > (1ull << 32) ||
	    cfg->outbuf_blocks < 16 || cfg->outbuf_blocks > (1u << 24) ||
	    (cfg->functions & ~FPG_FN_ALL) || cfg->wdt_timeout_ms == 0 ||
	    cfg->threads < 1 || cfg->threads > 256 ||
	    cfg->kd_path > FPG_KD_PATH_REFERENCE)
		return NULL;
	c = calloc(1, sizeof(*c));
	if (!c)
		return NULL;
	c->cfg = *cfg;
	fpg_hsc_init(&c->hs);
	/* calloc of a large block maps zero pages lazily: an untouched card
	 * RAM costs nothing */
	c->ram = calloc(cfg->ram_lines, sizeof(*c->ram));
	c->ob = calloc(cfg->outbuf_blocks, sizeof(*c->ob));
	c->ob_valid = calloc(cfg->outbuf_blocks, 1);
	c->fl = calloc(cfg->outbuf_blocks, sizeof(*c->fl));
	c->wstats = calloc(cfg->threads, sizeof(*c->wstats));
	c->pool = fpg_pool_new(cfg->threads);
	if (!c->ram || !c->ob || !c->ob_valid || !c->fl || !c->wstats ||
	    !c->pool) {
		fpg_card_free(c);
		return NULL;
	}
	c->tm_base = -1;
	c->cfg.design[sizeof(c->cfg.design) - 1] = 0;
	if (c->cfg.design[0]) {
		c->timing = fpg_ct_new(c->cfg.design, NULL, 0);
		if (!c->timing) {
			fpg_card_free(c);
			return NULL;
		}
	}
	c->now_ns = now_ns;
	c->last_alive_ns = now_ns;
	return c;
}

void fpg_card_free(struct fpg_card *c)
{
	if (!c)
		return;
	fpg_ct_free(c->timing);
	fpg_hsc_clear(&c->hs);
	fpg_pool_free(c->pool);
	free(c->wstats);
	free(c->fl);
	free(c->ob_valid);
	free(c->ob);
	free(c->ram);
	free(c);
}

const struct fpg_card_config *fpg_card_get_config(const struct fpg_card *c)
{
	return &c->cfg;
}

void fpg_card_set_reset_hook(struct fpg_card *c, fpg_reset_hook hook,
			     void *opaque)
{
	c->reset_hook = hook;
	c->reset_opaque = opaque;
}

void fpg_card_raise_error(struct fpg_card *c, uint32_t bits)
{
	c->error |= bits & FPG_ERR_ALL;
}

/* ------------------------------------------------------------------ */
/* output buffer                                                       */
/* ------------------------------------------------------------------ */

/* Reserve n consecutive result blocks; returns 0 (and counts the loss) if
 * the buffer is full: the host did not read in time. */
static int ob_reserve(struct fpg_card *c, uint32_t n, uint64_t *seq)
{
	if (c->ob_tail - c->ob_head + n > c->cfg.outbuf_blocks) {
		count_error(c, FPG_ERR_OVERFLOW, FPG_ERRCNT_OVERFLOW, 1);
		return 0;
	}
	*seq = c->ob_tail;
	c->ob_tail += n;
	return 1;
}

static void ob_fill(struct fpg_card *c, uint64_t seq,
		    const struct fpg_block *b, uint32_t n)
{
	uint32_t i;

	for (i = 0; i < n; ++i) {
		size_t at = (size_t)((seq + i) % c->cfg.outbuf_blocks);

		c->ob[at] = b[i];
		c->ob_valid[at] = 1;
	}
}

static void emit(struct fpg_card *c, const struct fpg_block *b, uint32_t n)
{
	uint64_t seq;

	if (!ob_reserve(c, n, &seq))
		return;
	ob_fill(c, seq, b, n);
	c->ob_finished += n;
}

/* ------------------------------------------------------------------ */
/* the KdINT family: rays in flight                                    */
/* ------------------------------------------------------------------ */

static void ray_result_blocks(const struct in_flight *f,
			      const struct fpg_kd_result *r,
			      struct fpg_block out[2])
{
	struct outIntersectRay hit;

	memset(out, 0, 2 * sizeof(*out));
	hit.rayid = f->ray.rayid;
	hit.intersected = r->hit ? 1u : 0u;
	if (r->error)
		hit.primitiveid = FPG_PRIM_ERROR | r->error;
	else
		hit.primitiveid = r->hit ? r->prim : 0u;
	/* a miss keeps rtmax; KdOCC never changes it */
	hit.rtmax = (r->hit && f->op != FPG_OP_KDOCC) ? r->t : f->ray.rtmax;
	if (f->op == FPG_OP_KDINTB) {
		struct fpg_hit_bary hb;

		memset(&hb, 0, sizeof(hb));
		hb.hit = hit;
		hb.b1 = r->b1;
		hb.b2 = r->b2;
		hb.error = r->error;
		memcpy(out, &hb, sizeof(hb));
	} else {
		memcpy(out, &hit, sizeof(hit));
	}
}

static unsigned out_blocks_of(uint8_t op)
{
	return op == FPG_OP_KDINTB ? FPG_KDINTB_OUT : FPG_KDINT_OUT;
}

static enum fpg_kd_mode mode_of(const struct in_flight *f)
{
	return f->op == FPG_OP_KDOCC ? FPG_KD_ANY : FPG_KD_NEAREST;
}

/* Write a ray's result to its place. Runs on worker threads: touches only
 * its own output slots and worker stats. */
static void put_result(struct fpg_card *c, const struct in_flight *f,
		       const struct fpg_kd_result *r, struct batch_stats *st)
{
	struct fpg_block out[2];

	ray_result_blocks(f, r, out);
	ob_fill(c, f->seq, out, out_blocks_of(f->op));
	st->rays++;
	if (r->error)
		st->ray_errors++;
}

/* Intersect one ray in flight on the reference path (traced if the card
 * is timed) and write its result to its place. */
static void finish_ray(struct fpg_card *c, const struct in_flight *f,
		       struct batch_stats *st)
{
	struct fpg_ram ram = { c->ram, c->cfg.ram_lines };
	struct fpg_kd_result r;
	enum fpg_kd_mode mode = mode_of(f);

	if (c->timing && c->tm_base >= 0)
		fpg_kd_intersect_traced(&ram, &c->scenes[f->slot], &f->ray,
					mode, &r,
					fpg_ct_trace(c->timing,
						     (size_t)c->tm_base +
						     (size_t)(f - c->fl),
						     f->slot,
						     &c->scenes[f->slot]));
	else
		fpg_kd_intersect(&ram, &c->scenes[f->slot], &f->ray, mode,
				 &r);
	put_result(c, f, &r, st);
}

/* The scene copy the fast path may answer f from, or NULL. */
static const struct fpg_host_scene *fast_scene(const struct fpg_card *c,
					       const struct in_flight *f)
{
	if (c->timing || c->cfg.kd_path != FPG_KD_PATH_FAST)
		return NULL;
	return c->hs.slot[f->slot];
}

/* Make the scene copies the rays fl[0..n) need, before workers use them. */
static void prepare_fast(struct fpg_card *c, const struct in_flight *fl,
			 size_t n)
{
	struct fpg_ram ram = { c->ram, c->cfg.ram_lines };
	uint32_t mask = 0;
	size_t i;

	if (c->timing || c->cfg.kd_path != FPG_KD_PATH_FAST)
		return;
	for (i = 0; i < n; ++i)
		mask |= 1u << fl[i].slot;
	fpg_hsc_prepare(&c->hs, &ram, c->scenes, mask);
}

static void finish_range(void *ctx, size_t begin, size_t end,
			 unsigned worker)
{
	struct fpg_card *c = ctx;
	struct fpg_kd_job jobs[RAY_CHUNK];
	struct fpg_kd_result res[RAY_CHUNK];
	size_t at, i;

	for (at = begin; at < end; at += RAY_CHUNK) {
		const size_t m = end - at < RAY_CHUNK ? end - at : RAY_CHUNK;
		size_t nj = 0;

		for (i = 0; i < m; ++i) {
			const struct in_flight *f = &c->fl[at + i];

			jobs[nj].hs = fast_scene(c, f);
			if (!jobs[nj].hs) {
				finish_ray(c, f, &c->wstats[worker]);
				continue;
			}
			jobs[nj].in = &f->ray;
			jobs[nj].res = &res[i];
			jobs[nj].mode = mode_of(f);
			nj++;
		}
		fpg_kd_fast_run(jobs, nj);
		for (i = 0; i < m; ++i)
			if (fast_scene(c, &c->fl[at + i]))
				put_result(c, &c->fl[at + i], &res[i],
					   &c->wstats[worker]);
	}
}

static void merge_stats(struct fpg_card *c, size_t finished_blocks)
{
	unsigned i;

	for (i = 0; i < c->cfg.threads; ++i) {
		struct batch_stats *s = &c->wstats[i];

		c->rays += s->rays;
		if (s->ray_errors)
			count_error(c, FPG_ERR_RAY, FPG_ERRCNT_KDINT,
				    (uint32_t)(s->ray_errors > UINT32_MAX ?
					       UINT32_MAX : s->ray_errors));
		memset(s, 0, sizeof(*s));
	}
	c->ob_finished += (uint32_t)finished_blocks;
}

/* Finish every ray in flight (the automatic mode). */
static void flush_in_flight(struct fpg_card *c)
{
	size_t i, blocks = 0;

	if (!c->nfl)
		return;
	if (c->timing)
		c->tm_base = fpg_ct_reserve(c->timing, c->nfl);
	prepare_fast(c, c->fl, c->nfl);
	fpg_pool_run(c->pool, c->nfl, RAY_CHUNK, finish_range, c);
	for (i = 0; i < c->nfl; ++i)
		blocks += out_blocks_of(c->fl[i].op);
	if (c->timing && c->tm_base >= 0)
		fpg_ct_commit(c->timing, c->nfl, c->fl[0].op == FPG_OP_KDINTB ?
			      FPG_KDINTB_IN : FPG_KDINT_IN,
			      out_blocks_of(c->fl[0].op));
	c->tm_base = -1;
	c->nfl = 0;
	merge_stats(c, blocks);
}

static uint32_t next_random(uint32_t *s)
{
	/* xorshift32: a fixed, portable sequence for the shuffled order */
	uint32_t x = *s ? *s : 0x9e3779b9u;

	x ^= x << 13;
	x ^= x >> 17;
	x ^= x << 5;
	*s = x;
	return x;
}

/* fpg_card_complete's one ray: the same path as a batch takes. */
static void finish_range_one(struct fpg_card *c, size_t i)
{
	prepare_fast(c, &c->fl[i], 1);
	finish_range(c, i, i + 1, 0);
}

size_t fpg_card_complete(struct fpg_card *c, size_t max)
{
	size_t done = 0, blocks = 0;

	while (done < max && c->nfl) {
		size_t pick;

		switch (c->order) {
		case FPG_COMPLETE_REVERSE:
			pick = c->nfl - 1;
			break;
		case FPG_COMPLETE_SHUFFLED:
			pick = next_random(&c->seed) % c->nfl;
			break;
		default:
			pick = 0;
			break;
		}
		finish_range_one(c, pick);
		blocks += out_blocks_of(c->fl[pick].op);
		memmove(&c->fl[pick], &c->fl[pick + 1],
			(c->nfl - pick - 1) * sizeof(*c->fl));
		c->nfl--;
		done++;
	}
	merge_stats(c, blocks);
	return done;
}

size_t fpg_card_in_flight(const struct fpg_card *c)
{
	return c->nfl;
}

void fpg_card_set_completion(struct fpg_card *c,
			     enum fpg_completion_order order, uint32_t seed,
			     int manual)
{
	c->order = order;
	c->seed = seed;
	c->manual = manual;
	if (!manual)
		flush_in_flight(c);
}

static void take_ray(struct fpg_card *c, const struct fpg_block *unit)
{
	struct in_flight *f;
	uint64_t seq;

	if (!ob_reserve(c, out_blocks_of(c->op->op), &seq))
		return;
	f = &c->fl[c->nfl++];
	memcpy(&f->ray, unit, sizeof(f->ray));
	f->seq = seq;
	f->op = c->op->op;
	if (c->arg & FPG_ARG_DEDICATED_SLOT)
		f->slot = (uint8_t)(f->ray.rayid >> FPG_RAYID_SLOT_SHIFT);
	else
		f->slot = (uint8_t)c->cur_slot;
}

/* ------------------------------------------------------------------ */
/* the other functions                                                 */
/* ------------------------------------------------------------------ */

static void do_chgscn(struct fpg_card *c, const struct fpg_block *unit)
{
	struct fpg_chgscn u;
	struct fpg_scene *sc;
	int i, ok = 1;

	memcpy(&u, unit, sizeof(u));
	if (u.slot >= FPG_SCENE_SLOTS) {
		count_error(c, FPG_ERR_BAD_SCENE, FPG_ERRCNT_CHGSCN, 1);
		return;
	}
	sc = &c->scenes[u.slot];
	c->cur_slot = u.slot;
	memset(sc, 0, sizeof(*sc));
	if (c->timing)
		fpg_ct_chgscn(c->timing);
	if (!(u.flags & FPG_SCN_VALID))
		return; /* unload */

	for (i = 0; i < 3; ++i)
		if (!(u.world_min[i] <= u.world_max[i]) ||
		    !(u.world_min[i] > -FPG_COORD_LIMIT) ||
		    !(u.world_max[i] < FPG_COORD_LIMIT))
			ok = 0;
	if (u.node_base >= c->cfg.ram_lines || u.prim_base >= c->cfg.ram_lines ||
	    u.primidx_base >= c->cfg.ram_lines || u.root_flags > 3 ||
	    (u.flags & ~FPG_SCN_VALID) || u.rsvd)
		ok = 0;
	if (!ok) {
		/* a rejected slot stays unloaded: its rays report NO_SCENE */
		count_error(c, FPG_ERR_BAD_SCENE, FPG_ERRCNT_CHGSCN, 1);
		return;
	}
	fpg_scene_from_chgscn(sc, &u);
}

static void do_load(struct fpg_card *c, const struct fpg_block *unit)
{
	if (c->load_header) {
		/* thesis: the address is the target line minus one, because
		 * line 0 is the null pointer */
		c->mem_line = (uint64_t)unit->w[0] + 1;
		c->load_header = 0;
		return;
	}
	if (c->mem_line >= c->cfg.ram_lines) {
		count_error(c, FPG_ERR_MEM_RANGE, FPG_ERRCNT_MEMORY, 1);
	} else {
		c->ram[c->mem_line] = *unit;
		fpg_hsc_ram_written(&c->hs, c->mem_line);
		if (c->mem_line + 1 > c->ram_dirty)
			c->ram_dirty = c->mem_line + 1;
	}
	c->mem_line++;
}

static void store_one(struct fpg_card *c, struct fpg_block *out)
{
	if (c->mem_line < c->cfg.ram_lines) {
		*out = c->ram[c->mem_line];
	} else {
		memset(out, 0xff, sizeof(*out));
		count_error(c, FPG_ERR_MEM_RANGE, FPG_ERRCNT_MEMORY, 1);
	}
	c->mem_line++;
}

static void not_synthesized(struct fpg_card *c)
{
	struct fpg_block b[MAX_UNIT_BLOCKS];
	unsigned i;

	for (i = 0; i < c->op->out; ++i) {
		b[i].w[0] = b[i].w[1] = b[i].w[2] = b[i].w[3] =
			FPG_NOT_SYNTH_WORD;
	}
	count_error(c, FPG_ERR_NOT_SYNTH, FPG_ERRCNT_NOTSYNTH, 1);
	if (c->op->out)
		emit(c, b, c->op->out);
}

static void process_unit(struct fpg_card *c, const struct fpg_block *unit)
{
	struct fpg_block out[MAX_UNIT_BLOCKS];
	unsigned i;
	int errs = 0;

	if (!c->op_synth) {
		not_synthesized(c);
		return;
	}
	switch (c->op->op) {
	case FPG_OP_NOP:
		emit(c, unit, 1);
		return;
	case FPG_OP_INV:
		for (i = 0; i < 4; ++i)
			out[0].w[i] = ~unit->w[i];
		emit(c, out, 1);
		return;
	case FPG_OP_LOAD:
		do_load(c, unit);
		return;
	case FPG_OP_CHGSCN:
		do_chgscn(c, unit);
		return;
	case FPG_OP_KDINT:
	case FPG_OP_KDINTB:
	case FPG_OP_KDOCC:
		take_ray(c, unit);
		return;
	case FPG_OP_TRAV:
		errs = fpg_fn_trav(unit, out);
		break;
	case FPG_OP_INTERTRI:
	case FPG_OP_INTERTRIB:
		errs = fpg_fn_intertri(unit, out,
				       c->op->op == FPG_OP_INTERTRIB);
		break;
	case FPG_OP_INTERS:
		errs = fpg_fn_inters(unit, out);
		break;
	default:
		return;
	}
	if (errs)
		count_error(c, FPG_ERR_RAY, c->op->errcnt, 1);
	emit(c, out, c->op->out);
}

/* ------------------------------------------------------------------ */
/* input state machine                                                 */
/* ------------------------------------------------------------------ */

static int is_zero(const struct fpg_block *b)
{
	return !(b->w[0] | b->w[1] | b->w[2] | b->w[3]);
}

static void end_command(struct fpg_card *c)
{
	c->op = NULL;
	c->stage_n = 0;
	if (!c->manual)
		flush_in_flight(c);
	if (c->timing)
		fpg_ct_end_command(c->timing);
}

/* A new command arrived while STORE still owed lines: the previous
 * operation must finish first (thesis 4.7.2), so its remaining lines go to
 * the output buffer now (counted as overflow if they do not fit). */
static void finish_store(struct fpg_card *c)
{
	while (c->units_left) {
		struct fpg_block b;

		store_one(c, &b);
		emit(c, &b, 1);
		c->units_left--;
	}
	end_command(c);
}

static void start_command(struct fpg_card *c, const struct fpg_block *b)
{
	uint32_t opcode = FPG_CMD_OPCODE(b->w[0]);
	uint32_t units = FPG_CMD_UNITS(b->w[0]);
	const struct op_info *op = find_op(opcode);

	if (!op || units == 0) {
		/* unknown opcode or nothing to do: the block is dropped and
		 * the machine stays idle */
		count_error(c, FPG_ERR_BAD_COMMAND, FPG_ERRCNT_COMMAND, 1);
		return;
	}
	if (b->w[2] || b->w[3])
		count_error(c, FPG_ERR_BAD_COMMAND, FPG_ERRCNT_COMMAND, 1);
	/* before any state the rays depend on can change */
	if (c->nfl && op->op != FPG_OP_KDINT && op->op != FPG_OP_KDINTB &&
	    op->op != FPG_OP_KDOCC)
		fpg_card_complete(c, c->nfl);

	c->op = op;
	c->op_synth = !op->fn || (c->cfg.functions & op->fn);
	c->units_left = units;
	c->arg = b->w[1];
	c->stage_n = 0;
	c->load_header = 1;
	c->mem_line = b->w[1]; /* STORE: the first line, as given */
	if (op->in == 0 && !c->op_synth)
		end_command(c);
}

static void take_block(struct fpg_card *c, const struct fpg_block *b)
{
	if (!c->op) {
		if (!is_zero(b))
			start_command(c, b);
		return;
	}
	if (c->op->in == 0) {
		/* STORE takes no input: zero blocks are padding, anything
		 * else begins the next command */
		if (is_zero(b))
			return;
		finish_store(c);
		start_command(c, b);
		return;
	}
	c->stage[c->stage_n++] = *b;
	if (c->stage_n < c->op->in)
		return;
	c->stage_n = 0;
	process_unit(c, c->stage);
	if (--c->units_left == 0)
		end_command(c);
}

/* ------------------------------------------------------------------ */
/* runs: whole units taken straight from the host's blocks              */
/* ------------------------------------------------------------------ */

/*
 * take_block() moves one block at a time through the state machine; while
 * a command is active with no unit half staged, every unit that follows is
 * known to be a whole unit of that command, so it is handed on from the
 * caller's array instead. The result is the same as take_block() block by
 * block: the same units in the same order, the same errors and counts.
 * NOP and INV go to the output buffer in large copies, LOAD's data lines to
 * card RAM; the rest go unit by unit to process_unit().
 */

/* The result ring's free room in blocks. */
static size_t ob_room(const struct fpg_card *c)
{
	return c->cfg.outbuf_blocks - (size_t)(c->ob_tail - c->ob_head);
}

/* NOP and INV: k units of one block in, one block out, each emitted as
 * emit() would (what does not fit is dropped and counted, one each). */
static void run_pass(struct fpg_card *c, const struct fpg_block *src,
		     size_t k, int invert)
{
	const size_t size = c->cfg.outbuf_blocks;
	size_t fit = ob_room(c), done = 0;

	if (fit > k)
		fit = k;
	while (done < fit) {
		size_t at = (size_t)(c->ob_tail % size);
		size_t m = size - at < fit - done ? size - at : fit - done;
		size_t i;

		if (invert) {
			for (i = 0; i < m; ++i) {
				const struct fpg_block *in = &src[done + i];
				struct fpg_block *out = &c->ob[at + i];

				out->w[0] = ~in->w[0];
				out->w[1] = ~in->w[1];
				out->w[2] = ~in->w[2];
				out->w[3] = ~in->w[3];
			}
		} else {
			memcpy(&c->ob[at], &src[done], m * sizeof(*src));
		}
		memset(&c->ob_valid[at], 1, m);
		c->ob_tail += m;
		done += m;
	}
	c->ob_finished += (uint32_t)fit;
	if (k > fit)
		count_error(c, FPG_ERR_OVERFLOW, FPG_ERRCNT_OVERFLOW,
			    (uint32_t)(k - fit > UINT32_MAX ? UINT32_MAX :
				       k - fit));
}

/* LOAD's data lines: k units (the header already taken). */
static void run_load(struct fpg_card *c, const struct fpg_block *src,
		     size_t k)
{
	uint64_t lines = c->cfg.ram_lines, first = c->mem_line;
	size_t in = 0;

	if (first < lines) {
		in = lines - first < k ? (size_t)(lines - first) : k;
		memcpy(&c->ram[first], src, in * sizeof(*src));
		fpg_hsc_ram_written(&c->hs, first);
		fpg_hsc_ram_written(&c->hs, first + in - 1);
		if (first + in > c->ram_dirty)
			c->ram_dirty = first + in;
	}
	if (k > in)
		count_error(c, FPG_ERR_MEM_RANGE, FPG_ERRCNT_MEMORY,
			    (uint32_t)(k - in > UINT32_MAX ? UINT32_MAX :
				       k - in));
	c->mem_line += k;
}

/* Take as many whole units of the active command from src[0..n) as there
 * are; returns the blocks taken (0: the block-by-block path must go on). */
static size_t take_units(struct fpg_card *c, const struct fpg_block *src,
			 size_t n)
{
	const struct op_info *op = c->op;
	size_t k, i;

	if (!op || op->in == 0 || c->stage_n || !c->op_synth ||
	    (op->op == FPG_OP_LOAD && c->load_header))
		return 0;
	k = n / op->in;
	if (k > c->units_left)
		k = c->units_left;
	if (!k)
		return 0;
	switch (op->op) {
	case FPG_OP_NOP:
	case FPG_OP_INV:
		run_pass(c, src, k, op->op == FPG_OP_INV);
		c->units_left -= (uint32_t)k;
		break;
	case FPG_OP_LOAD:
		run_load(c, src, k);
		c->units_left -= (uint32_t)k;
		break;
	default:
		for (i = 0; i < k; ++i) {
			process_unit(c, &src[i * op->in]);
			c->units_left--;
		}
		break;
	}
	if (c->units_left == 0)
		end_command(c);
	return k * op->in;
}

size_t fpg_card_write(struct fpg_card *c, const struct fpg_block *src,
		      size_t n)
{
	size_t i = 0;

	if (c->stalled)
		return 0;
	while (i < n) {
		size_t k = take_units(c, &src[i], n - i);

		if (k)
			i += k;
		else
			take_block(c, &src[i++]);
	}
	return n;
}

/* Copy out the run of finished results at the head, up to n blocks and
 * the ring's end; returns its length (0: the head is still computed). */
static size_t read_finished(struct fpg_card *c, struct fpg_block *dst,
			    size_t n)
{
	size_t at = (size_t)(c->ob_head % c->cfg.outbuf_blocks);
	size_t k = (size_t)(c->ob_tail - c->ob_head);
	const uint8_t *gap;

	if (k > n)
		k = n;
	if (k > c->cfg.outbuf_blocks - at)
		k = c->cfg.outbuf_blocks - at;
	gap = memchr(&c->ob_valid[at], 0, k);
	if (gap)
		k = (size_t)(gap - &c->ob_valid[at]);
	memcpy(dst, &c->ob[at], k * sizeof(*dst));
	memset(&c->ob_valid[at], 0, k);
	c->ob_head += k;
	c->ob_finished -= (uint32_t)k;
	return k;
}

size_t fpg_card_read(struct fpg_card *c, struct fpg_block *dst, size_t n)
{
	size_t done = 0;

	if (c->stalled)
		return 0;
	if (!c->manual)
		flush_in_flight(c);
	while (done < n) {
		if (c->ob_head < c->ob_tail) {
			size_t k = read_finished(c, &dst[done], n - done);

			if (!k)
				break; /* still being computed */
			done += k;
			continue;
		}
		if (c->op && c->op->in == 0 && c->op_synth) {
			/* STORE produces as the host drains */
			store_one(c, &dst[done++]);
			if (--c->units_left == 0)
				end_command(c);
			continue;
		}
		if (c->op && c->op->out)
			break; /* results depend on input not yet written */
		memset(&dst[done++], 0xff, sizeof(*dst));
	}
	return done;
}

/* ------------------------------------------------------------------ */
/* registers, resetter, watchdog                                       */
/* ------------------------------------------------------------------ */

static void card_reset(struct fpg_card *c, int by_watchdog)
{
	memset(c->ram, 0, c->ram_dirty * sizeof(*c->ram));
	c->ram_dirty = 0;
	c->op = NULL;
	c->stage_n = 0;
	c->units_left = 0;
	c->nfl = 0;
	memset(c->scenes, 0, sizeof(c->scenes));
	fpg_hsc_clear(&c->hs);
	c->cur_slot = 0;
	memset(c->ob_valid, 0, c->cfg.outbuf_blocks);
	c->ob_head = c->ob_tail = 0;
	c->ob_finished = 0;
	c->error = by_watchdog ? FPG_ERR_WATCHDOG : 0;
	memset(c->errcnt, 0, sizeof(c->errcnt));
	c->rays = 0;
	c->resets++;
	c->stalled = 0;
	c->last_alive_ns = c->now_ns;
	c->pio_out_valid = 0;
	memset(&c->pio_in, 0, sizeof(c->pio_in));
	if (!by_watchdog)
		c->reset_ack = 1;
	if (c->timing)
		fpg_ct_reset(c->timing);
	if (c->reset_hook)
		c->reset_hook(c->reset_opaque, by_watchdog);
}

void fpg_card_power_cycle(struct fpg_card *c)
{
	card_reset(c, 0);
	c->resets = 0;
	c->reset_ack = 0;
	c->wdt_enabled = 0;
}

void fpg_card_tick(struct fpg_card *c, uint64_t now_ns)
{
	if (now_ns > c->now_ns)
		c->now_ns = now_ns;
	/* FPGRayIF raises the alive signal while it is not hung */
	if (!c->stalled)
		c->last_alive_ns = c->now_ns;
	if (c->wdt_enabled &&
	    c->now_ns - c->last_alive_ns >=
		    (uint64_t)c->cfg.wdt_timeout_ms * 1000000ull)
		card_reset(c, 1);
}

void fpg_card_set_stalled(struct fpg_card *c, int stalled)
{
	c->stalled = stalled;
}

static uint32_t status_word(const struct fpg_card *c)
{
	uint32_t s = 0;

	if (c->op)
		s |= FPG_STATUS_ACTIVE |
		     ((uint32_t)c->op->op << FPG_STATUS_OPCODE_SHIFT);
	if (c->nfl)
		s |= FPG_STATUS_PENDING;
	if (c->stalled)
		s |= FPG_STATUS_STALLED;
	if (c->wdt_enabled)
		s |= FPG_STATUS_WDT_ENABLED;
	s |= c->cur_slot << FPG_STATUS_SLOT_SHIFT;
	return s;
}

uint32_t fpg_card_read_register(struct fpg_card *c, uint32_t word)
{
	uint32_t scenes = 0, i;

	switch (word) {
	case FPG_REG_FINISHED:
		if (!c->manual && !c->stalled)
			flush_in_flight(c);
		return c->ob_finished;
	case FPG_REG_FUNCTIONS:
		return c->cfg.functions;
	case FPG_REG_RESETS:
		return c->resets;
	case FPG_REG_ID:
		return FPG_ID_MAGIC;
	case FPG_REG_VERSION:
		return FPG_VERSION;
	case FPG_REG_STATUS:
		return status_word(c);
	case FPG_REG_ERROR:
		return c->error;
	case FPG_REG_RAM_LINES:
		/* 2^32 lines (64 GiB) does not fit: saturate */
		return c->cfg.ram_lines > UINT32_MAX ? UINT32_MAX :
						       (uint32_t)c->cfg.ram_lines;
	case FPG_REG_OUTBUF_SIZE:
		return c->cfg.outbuf_blocks;
	case FPG_REG_UNITS_LEFT:
		return c->op ? c->units_left : 0;
	case FPG_REG_RAYS_LO:
		c->rays_hi_latch = (uint32_t)(c->rays >> 32);
		return (uint32_t)c->rays;
	case FPG_REG_RAYS_HI:
		return c->rays_hi_latch;
	case FPG_REG_SCENES:
		for (i = 0; i < FPG_SCENE_SLOTS; ++i)
			if (c->scenes[i].valid)
				scenes |= 1u << i;
		return scenes;
	default:
		if (word >= FPG_REG_ERRCNT_BASE &&
		    word < FPG_REG_ERRCNT_BASE + FPG_ERRCNT_COUNT)
			return c->errcnt[word - FPG_REG_ERRCNT_BASE];
		if (c->timing && fpg_ct_read_register(c->timing, word, &i))
			return i;
		return FPG_EMPTY_WORD;
	}
}

uint32_t fpg_card_mmio_read(struct fpg_card *c, uint32_t offset)
{
	uint32_t v;

	if (offset & 3)
		return FPG_EMPTY_WORD;
	if (offset < FPG_WINDOW_OFFSET + FPG_WINDOW_SIZE) {
		unsigned word = (offset % 16) / 4;

		if (!c->pio_out_valid) {
			if (fpg_card_read(c, &c->pio_out, 1) != 1)
				return FPG_EMPTY_WORD;
			c->pio_out_valid = 1;
		}
		v = c->pio_out.w[word];
		if (word == 3)
			c->pio_out_valid = 0;
		return v;
	}
	if (offset >= FPG_REG_OFFSET(FPG_REG_WORD_BASE) &&
	    offset <= FPG_REG_OFFSET(FPG_REG_LAST))
		return fpg_card_read_register(c, offset / 4);
	if (offset >= FPG_REG_OFFSET(FPG_REG_TM_BASE) &&
	    offset <= FPG_REG_OFFSET(FPG_REG_TM_LAST))
		return fpg_card_read_register(c, offset / 4);
	switch (offset) {
	case FPG_RST_RESET:
		if (c->reset_ack) {
			c->reset_ack = 0;
			return FPG_RESET_ACK;
		}
		return FPG_EMPTY_WORD;
	case FPG_RST_WDT_CTRL:
		return c->wdt_enabled ? 1u : 0u;
	case FPG_RST_WDT_TIMEOUT_MS:
		return c->cfg.wdt_timeout_ms;
	default:
		return FPG_EMPTY_WORD;
	}
}

void fpg_card_mmio_write(struct fpg_card *c, uint32_t offset, uint32_t value)
{
	if (offset & 3)
		return;
	if (offset < FPG_WINDOW_OFFSET + FPG_WINDOW_SIZE) {
		unsigned word = (offset % 16) / 4;

		c->pio_in.w[word] = value;
		if (word == 3) {
			fpg_card_write(c, &c->pio_in, 1);
			memset(&c->pio_in, 0, sizeof(c->pio_in));
		}
		return;
	}
	if (offset == FPG_REG_OFFSET(FPG_REG_ERROR)) {
		c->error &= ~value;
		return;
	}
	if (c->timing && offset >= FPG_REG_OFFSET(FPG_REG_TM_BASE) &&
	    offset <= FPG_REG_OFFSET(FPG_REG_TM_LAST)) {
		fpg_ct_write_register(c->timing, offset / 4, value);
		return;
	}
	switch (offset) {
	case FPG_RST_RESET:
		if (value == FPG_RESET_KEY)
			card_reset(c, 0);
		return;
	case FPG_RST_WDT_CTRL:
		c->wdt_enabled = value & 1u;
		c->last_alive_ns = c->now_ns;
		return;
	case FPG_RST_WDT_ALIVE:
		c->last_alive_ns = c->now_ns;
		return;
	default:
		return;
	}
}
