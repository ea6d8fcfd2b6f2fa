/* SPDX-License-Identifier: MIT */
/*
 * The cycle model of kdintersect. Every unit of Figure 4.4 is a queue in
 * front of a pipelined stage that takes at most one ray a cycle (thesis
 * 4.3: "full pipelining ability ... a throughput of one"); only the
 * fetchers (waitbuffer, uniquewaitbuffer, RAM) and the free stacks apply
 * back-pressure. Rays move between units through a timing wheel, so a hop
 * costs exactly the stage's documented latency and nothing moves twice in
 * one cycle. Units are stepped in a fixed order each cycle: deterministic.
 *
 * The path of a ray (thesis 4.3, Figure 4.4):
 *   input (2 blocks) -> preparation (27) -> [box missed: final buffer]
 *   -> newray buffer -> (a free stack) -> innernode chain element 0:
 *   kdinnernode (14) -> kdnodefetcher -> inner node: next element (the last
 *   recirculates to 0) | leaf: kdleaf -> 0 prims: stack read -> final or
 *   intersection-path kdnodefetcher; 1 prim: build output; n prims:
 *   kdprimindicesfetcher pages of 4 -> build output -> arbiter ->
 *   kdprimitivefetcher (3 RAM lines) -> kdintersecttri (77) -> kdcompare (3)
 *   -> final buffer or intersection-path kdnodefetcher -> leaf: kdleaf |
 *   inner: reinsertion at element BEGINRETURNINDX (priority over the chain
 *   and over new rays).
 */
#include "timing_model.h"

#include <stdlib.h>
#include <string.h>

#include "timing_cache.h"
#include "timing_ddr3.h"

#define WHEEL_MIN 64u /* the wheel: a power of two above the design's
			* longest single latency, small enough to stay in cache */
#define NEVER UINT64_MAX

/* ------------------------------------------------------------------ */
/* queues and tokens                                                   */
/* ------------------------------------------------------------------ */

struct queue {
	uint32_t *b;
	uint32_t head, n, cap;
};

/* Double a full queue's capacity (rare: out of the per-cycle path). */
static __attribute__((noinline)) int q_grow(struct queue *q)
{
	uint32_t cap = q->cap ? 2 * q->cap : 16, i;
	uint32_t *b = malloc(cap * sizeof(*b));

	if (!b)
		return -1;
	for (i = 0; i < q->n; ++i)
		b[i] = q->b[(q->head + i) & (q->cap - 1)];
	free(q->b);
	q->b = b;
	q->head = 0;
	q->cap = cap;
	return 0;
}

static inline int q_push(struct queue *q, uint32_t v)
{
	if (q->n == q->cap && q_grow(q))
		return -1;
	/* capacities are powers of two */
	q->b[(q->head + q->n) & (q->cap - 1)] = v;
	q->n++;
	return 0;
}

static uint32_t q_front(const struct queue *q)
{
	return q->b[q->head];
}

static uint32_t q_pop(struct queue *q)
{
	uint32_t v = q->b[q->head];

	q->head = (q->head + 1) & (q->cap - 1);
	q->n--;
	return v;
}

/* A ray, or one copy of it for one primitive or index page. */
struct token {
	uint32_t ray;
	uint32_t op;      /* the trace op this token is about */
	uint8_t final;    /* last primitive of its leaf */
	uint8_t port;     /* the intersection slot it took */
	uint8_t gsize;    /* primitives of its arbiter cycle (SYNC_OUTPUT) */
	uint32_t group;   /* its arbiter cycle */
};

struct ray_state {
	const struct fpg_kd_op *ops;
	uint32_t nops, slot;
	uint32_t node_base, prim_base, primidx_base;
	uint32_t pending;    /* primitives of the current leaf in flight */
	uint32_t after_leaf; /* op after the current leaf's primitives */
	uint32_t last_tri;   /* the current leaf's last TRI op */
	uint8_t has_stack;
	uint64_t enter, done;
};

/* ------------------------------------------------------------------ */
/* events                                                              */
/* ------------------------------------------------------------------ */

enum dest {
	D_PREP_OUT,   /* preparation done */
	D_INNER_IN,   /* arg: element; a = 0 chain, 1 reinsertion */
	D_INNER_OUT,  /* arg: element */
	D_FETCH_IN,   /* arg: fetcher */
	D_FETCH_RESP, /* arg: fetcher, tok = unique slot */
	D_FETCH_WAKE, /* arg: fetcher (a hit is ready) */
	D_LEAF_IN,    /* arg: kdleaf */
	D_LEAF_OUT,   /* arg: kdleaf */
	D_STACK_OUT,  /* arg: kdleaf (empty leaf: stack read done) */
	D_PRIMS_IN,   /* arg: kdleaf; a = 0 single, 1 from the pif */
	D_TRI_OUT,
	D_CMP_OUT,
	D_FINAL,
};

struct event {
	uint32_t tok;
	uint16_t dest;
	uint8_t a;
	uint8_t rsvd;
	uint32_t arg;
};

struct bucket {
	struct event *e;
	uint32_t n, cap;
};

/* ------------------------------------------------------------------ */
/* fetchers (kdcachedfetcher, 4.3.3, 4.7.6)                            */
/* ------------------------------------------------------------------ */

struct wentry {          /* waitbuffer entry */
	uint32_t tok;
	int32_t uslot;       /* waiting for this RAM fetch, or -1 */
	uint8_t hit;
	uint64_t ready;      /* data available (NEVER while at RAM) */
	uint64_t accepted;
};

struct uentry {          /* uniquewaitbuffer entry */
	uint64_t key;
	uint64_t line;       /* its first RAM line */
	uint32_t issued;     /* RAM lines sent to the controller */
	uint32_t left;       /* RAM lines still outstanding */
	uint8_t used;
};

struct fetcher {
	struct fpg_clock_cache cache;
	struct queue in;
	struct queue req;    /* RAM line requests (unique slot ids) to kdmemmerger */
	int inorder;
	uint32_t lines;
	struct wentry *w;
	uint32_t wn, wcap;
	struct uentry *u;
	uint32_t un, ucap;
	/* which uniquewaitbuffer entries are used, one bit each, where there
	 * are at most 64 (every design of table 5.1 has 4): a search by the
	 * bits instead of a test of every entry */
	uint64_t uused;
	uint8_t *window;     /* hit bits of the last FPG_TM_WINDOW requests */
	uint32_t wpos;
	struct fpg_tm_fetcher_stats st;
	int blocked;         /* a request waits for room (only an event frees it) */
	uint64_t next_ready; /* earliest ready time in the waitbuffer */
	uint32_t out_to;     /* kdleaf of a pif, slot of a pf, element of an nf */
	uint32_t in_cap;     /* its stalling buffer (no flow control) */
	uint64_t synced_at;  /* SYNC_OUTPUT: forwarded with its group then */
};

struct ram_answer {
	uint64_t when;       /* cycle of this batch */
	uint32_t fetcher, uslot;
};

struct fpg_timing {
	struct fpg_design d;
	uint32_t nleaf, nfet;
	uint32_t f_nf, f_nfp, f_pif, f_pf; /* first fetcher of each kind */
	struct fetcher *f;

	/* per-run */
	struct ray_state *rs;
	size_t nrays, rs_cap;
	struct token *tk;
	uint32_t ntk, tk_cap;
	struct queue tk_free;
	struct bucket *wheel;
	uint32_t wmask;
	/* which wheel slots hold events, one bit a slot: the skip to the
	 * next event scans words, not buckets */
	uint64_t *wbits;
	/* the per-cycle step visits, in index order, only the fetchers with
	 * data that may leave (an entry ready: fdue) and then those with a
	 * request in their input buffer (finput), one bit each. An entry
	 * becomes ready by an event (a hit's wake-up, a RAM answer), which
	 * sets the bit; one whose entries are all still waiting is not
	 * visited. Outputs before inputs: a fetcher's input depends only on
	 * its own output of that cycle (room in its waitbuffer), and
	 * SYNC_OUTPUT takes another fetcher's head only where that fetcher
	 * would have taken it itself, earlier in the same order. */
	uint64_t *fdue, *finput;
	/* fetchers with RAM line requests queued for kdmemmerger, one bit
	 * each: its round robin finds the next one by the bits */
	uint64_t *fqueued;
	uint32_t fwords;
	uint64_t req_total;        /* RAM line requests queued at kdmemmerger */
	uint64_t events;
	uint64_t now;
	int oom;

	struct queue newray;
	uint32_t in_prep;          /* rays in the preparation (count against newray) */
	uint32_t stacks_free;
	struct queue *inner_chain; /* [N] */
	struct queue reinsert;     /* at element BEGINRETURNINDX */
	uint32_t inner_queued;     /* rays in inner_chain[] and reinsert */
	struct queue *leaf_in;     /* [nleaf] */
	uint32_t leaf_queued;      /* rays in leaf_in[] */
	struct queue *single;      /* [nleaf] build output: single-prim nodes */
	struct queue *multi;       /* [nleaf] build output: prims from the pif */
	int *multi_open;           /* [nleaf] a pif node is being forwarded */
	uint32_t prims_queued;     /* primitives in single[] and multi[] */
	uint32_t *leaf_rr;
	int arb_lock;              /* kdleaf the arbiter is bound to, or -1 */
	int arb_lock_multi;
	uint32_t arb_rr;
	uint32_t merger_rr, ram_rr;
	uint64_t port_free[16];    /* a RAM port takes its next request then */
	struct fpg_ddr3 ram;       /* the DDR3 model (ram_model DDR3) */
	/* its answers, in order (the controller returns in order): kept
	 * off the timing wheel, which then stays as small as the pipeline's
	 * latencies (in cache) whatever the DRAM's queueing */
	struct ram_answer *ans;
	uint32_t ans_head, ans_n, ans_cap;
	uint64_t merger_wake;      /* the queue has room again (NEVER: not full) */
	uint64_t time_base;        /* cycles before this batch: the DRAM's clock */
	uint32_t arb_cycle;        /* arbiter cycles that sent (SYNC_OUTPUT groups) */
	uint64_t in_flight;
	int stack_blocked, feed_blocked;

	/* statistics */
	uint64_t cycles, rays, ram_requests, newray_stalls, stack_stalls;
	uint64_t max_in_flight;
	uint64_t *win_raw, *win_out; /* rings of FPG_TM_WINDOW */
	uint64_t win_n, win_pos;
	uint64_t win_raw_sum, win_out_sum;
	struct fpg_tm_fetcher_stats *fst;
};

static void *zalloc(size_t n, size_t sz)
{
	return calloc(n ? n : 1, sz);
}

/* ------------------------------------------------------------------ */
/* construction                                                        */
/* ------------------------------------------------------------------ */

static int fetcher_init(struct fetcher *f, enum fpg_tm_fetcher_kind kind,
			uint32_t inst, uint32_t entries, int inorder,
			uint32_t lines, const struct fpg_design *d)
{
	memset(f, 0, sizeof(*f));
	f->next_ready = NEVER;
	f->st.kind = kind;
	f->st.instance = inst;
	f->inorder = inorder;
	f->lines = lines;
	f->wcap = d->waitbuf;
	f->ucap = d->uniquewaitbuf;
	f->w = zalloc(f->wcap, sizeof(*f->w));
	f->u = zalloc(f->ucap, sizeof(*f->u));
	f->window = zalloc(FPG_TM_WINDOW, 1);
	if (!f->w || !f->u || !f->window)
		return -1;
	return fpg_clock_init(&f->cache, entries);
}

static void fetcher_free(struct fetcher *f)
{
	fpg_clock_free(&f->cache);
	free(f->in.b);
	free(f->req.b);
	free(f->w);
	free(f->u);
	free(f->window);
}

void fpg_timing_free(struct fpg_timing *t)
{
	uint32_t i;

	if (!t)
		return;
	if (t->f)
		for (i = 0; i < t->nfet; ++i)
			fetcher_free(&t->f[i]);
	if (t->wheel)
		for (i = 0; i <= t->wmask; ++i)
			free(t->wheel[i].e);
	free(t->wheel);
	free(t->wbits);
	free(t->fdue);
	free(t->finput);
	free(t->fqueued);
	if (t->inner_chain)
		for (i = 0; i < t->d.num_innernodes; ++i)
			free(t->inner_chain[i].b);
	if (t->leaf_in)
		for (i = 0; i < t->nleaf; ++i) {
			free(t->leaf_in[i].b);
			free(t->single[i].b);
			free(t->multi[i].b);
		}
	free(t->f);
	free(t->rs);
	free(t->tk);
	free(t->tk_free.b);
	free(t->newray.b);
	free(t->reinsert.b);
	free(t->inner_chain);
	free(t->leaf_in);
	free(t->single);
	free(t->multi);
	free(t->multi_open);
	free(t->leaf_rr);
	free(t->win_raw);
	free(t->win_out);
	free(t->fst);
	free(t->ans);
	free(t);
}

struct fpg_timing *fpg_timing_new(const struct fpg_design *d)
{
	struct fpg_timing *t;
	uint32_t i, k = 0;
	int bad = 0;

	if (!d || fpg_design_check(d, NULL, 0))
		return NULL;
	t = zalloc(1, sizeof(*t));
	if (!t)
		return NULL;
	t->d = *d;
	{
		const uint32_t lat[] = { d->lat_prepare, d->lat_innernode,
					 d->lat_intersect, d->lat_compare + 8,
					 d->lat_stack, d->lat_decode, d->lat_leaf,
					 d->lat_cache_hit, d->lat_ram };
		uint32_t w = WHEEL_MIN, m = 0;

		for (i = 0; i < sizeof(lat) / sizeof(lat[0]); ++i)
			if (lat[i] > m)
				m = lat[i];
		if (d->ram_model == FPG_RAM_DDR3) {
			/* the DRAM's answers are not on the wheel: it need
			 * not reach them (only a sane bound is checked) */
			struct fpg_ddr3_params p;
			uint64_t l;

			fpg_design_ddr3(d, &p);
			fpg_ddr3_init(&t->ram, &p);
			l = fpg_ddr3_max_latency(&p);
			if (l > (1u << 20)) {
				free(t);
				return NULL;
			}
		}
		while (w < m + 2)
			w <<= 1;
		t->wmask = w - 1;
		t->wheel = zalloc(w, sizeof(*t->wheel));
		t->wbits = zalloc((w + 63) / 64, sizeof(*t->wbits));
		if (!t->wheel || !t->wbits) {
			free(t->wheel);
			free(t->wbits);
			free(t);
			return NULL;
		}
	}
	t->nleaf = fpg_design_kdleaves(d);
	t->nfet = fpg_design_fetchers(d);
	t->f = zalloc(t->nfet, sizeof(*t->f));
	t->fwords = (t->nfet + 63) / 64;
	t->fdue = zalloc(t->fwords, sizeof(*t->fdue));
	t->finput = zalloc(t->fwords, sizeof(*t->finput));
	t->fqueued = zalloc(t->fwords, sizeof(*t->fqueued));
	t->fst = zalloc(t->nfet, sizeof(*t->fst));
	t->inner_chain = zalloc(d->num_innernodes, sizeof(struct queue));
	t->leaf_in = zalloc(t->nleaf, sizeof(struct queue));
	t->single = zalloc(t->nleaf, sizeof(struct queue));
	t->multi = zalloc(t->nleaf, sizeof(struct queue));
	t->multi_open = zalloc(t->nleaf, sizeof(int));
	t->leaf_rr = zalloc(t->nleaf, sizeof(uint32_t));
	t->win_raw = zalloc(FPG_TM_WINDOW, sizeof(uint64_t));
	t->win_out = zalloc(FPG_TM_WINDOW, sizeof(uint64_t));
	if (!t->f || !t->fdue || !t->finput || !t->fqueued || !t->fst || !t->inner_chain || !t->leaf_in || !t->single ||
	    !t->multi || !t->multi_open || !t->leaf_rr || !t->win_raw ||
	    !t->win_out) {
		fpg_timing_free(t);
		return NULL;
	}
	/* node fetchers: out-of-order; pif and pf: in-order (4.3.3) */
	t->f_nf = k;
	for (i = 0; i < d->num_innernodes; ++i, ++k) {
		bad |= fetcher_init(&t->f[k], FPG_TM_NF, i, d->cache_nodes, 0, 1, d);
		t->f[k].out_to = i;
	}
	t->f_nfp = k;
	for (i = 0; i < d->nfp_fetchers; ++i, ++k)
		bad |= fetcher_init(&t->f[k], FPG_TM_NFP, i, d->cache_nodes, 0, 1, d);
	t->f_pif = k;
	for (i = 0; i < t->nleaf; ++i, ++k) {
		bad |= fetcher_init(&t->f[k], FPG_TM_PIF, i, d->cache_indices, 1, 1, d);
		t->f[k].out_to = i;
	}
	t->f_pf = k;
	for (i = 0; i < d->num_intersecttri; ++i, ++k) {
		/* kdmemmerger splits a triangle into three RAM lines (4.7.7) */
		bad |= fetcher_init(&t->f[k], FPG_TM_PF, i, d->cache_prims, 1, 3, d);
		t->f[k].out_to = i;
	}
	if (bad) {
		fpg_timing_free(t);
		return NULL;
	}
	for (i = 0; i < t->nfet; ++i)
		t->f[i].in_cap = t->f[i].st.kind == FPG_TM_PF ||
				 t->f[i].st.kind == FPG_TM_PIF ?
				 d->stall_buffer_prims : d->stall_buffer;
	t->arb_lock = -1;
	return t;
}

const struct fpg_design *fpg_timing_design(const struct fpg_timing *t)
{
	return &t->d;
}

void fpg_timing_flush(struct fpg_timing *t)
{
	uint32_t i;

	for (i = 0; i < t->nfet; ++i)
		fpg_clock_flush(&t->f[i].cache);
}

void fpg_timing_reset(struct fpg_timing *t)
{
	uint32_t i;

	fpg_timing_flush(t);
	for (i = 0; i < t->nfet; ++i) {
		struct fetcher *f = &t->f[i];
		enum fpg_tm_fetcher_kind kind = f->st.kind;
		uint32_t inst = f->st.instance;

		memset(&f->st, 0, sizeof(f->st));
		f->st.kind = kind;
		f->st.instance = inst;
		memset(f->window, 0, FPG_TM_WINDOW);
		f->wpos = 0;
	}
	if (t->d.ram_model == FPG_RAM_DDR3) {
		struct fpg_ddr3_params p;

		fpg_design_ddr3(&t->d, &p);
		fpg_ddr3_init(&t->ram, &p);
	}
	t->cycles = t->rays = t->ram_requests = 0;
	t->newray_stalls = t->stack_stalls = t->max_in_flight = 0;
	t->win_n = t->win_pos = 0;
	t->win_raw_sum = t->win_out_sum = 0;
	memset(t->win_raw, 0, FPG_TM_WINDOW * sizeof(*t->win_raw));
	memset(t->win_out, 0, FPG_TM_WINDOW * sizeof(*t->win_out));
}

/* ------------------------------------------------------------------ */
/* the wheel                                                           */
/* ------------------------------------------------------------------ */

/* Double a full wheel slot (rare: the slots keep their arrays). */
static __attribute__((noinline)) int bucket_grow(struct bucket *b)
{
	uint32_t cap = b->cap ? 2 * b->cap : 8;
	struct event *ne = realloc(b->e, cap * sizeof(*ne));

	if (!ne)
		return -1;
	b->e = ne;
	b->cap = cap;
	return 0;
}

static inline void at(struct fpg_timing *t, uint64_t when, enum dest dest,
		      uint32_t arg, uint8_t a, uint32_t tok)
{
	struct bucket *b = &t->wheel[when & t->wmask];
	struct event *e;

	if (b->n == b->cap && bucket_grow(b)) {
		t->oom = 1;
		return;
	}
	t->wbits[(when & t->wmask) >> 6] |= 1ull << (when & 63);
	e = &b->e[b->n++];
	e->tok = tok;
	e->dest = (uint16_t)dest;
	e->a = a;
	e->rsvd = 0;
	e->arg = arg;
	t->events++;
}

static uint32_t tok_new(struct fpg_timing *t, uint32_t ray, uint32_t op)
{
	uint32_t id;

	if (t->tk_free.n) {
		id = q_pop(&t->tk_free);
	} else {
		if (t->ntk == t->tk_cap) {
			uint32_t cap = t->tk_cap ? 2 * t->tk_cap : 256;
			struct token *n = realloc(t->tk, cap * sizeof(*n));

			if (!n) {
				t->oom = 1;
				return 0;
			}
			t->tk = n;
			t->tk_cap = cap;
		}
		id = t->ntk++;
	}
	t->tk[id].ray = ray;
	t->tk[id].op = op;
	t->tk[id].final = 0;
	t->tk[id].port = 0;
	t->tk[id].gsize = 1;
	t->tk[id].group = 0;
	return id;
}

static void tok_free(struct fpg_timing *t, uint32_t id)
{
	if (q_push(&t->tk_free, id))
		t->oom = 1;
}

static void push(struct fpg_timing *t, struct queue *q, uint32_t v)
{
	if (q_push(q, v))
		t->oom = 1;
}

static inline void set_bit(uint64_t *bits, uint32_t i)
{
	bits[i >> 6] |= 1ull << (i & 63);
}

/* Into a fetcher's stalling buffer. Nothing upstream waits for room (the
 * hardware's buffers there have no ready signal): a request that finds it
 * full would be lost on the card; here it is counted and kept. */
static void fetcher_push(struct fpg_timing *t, struct fetcher *f, uint32_t tok)
{
	if (f->in.n >= f->in_cap)
		f->st.overflows++;
	push(t, &f->in, tok);
	set_bit(t->finput, (uint32_t)(f - t->f));
	if (f->in.n > f->st.max_queue)
		f->st.max_queue = f->in.n;
}

static const struct fpg_kd_op *op_of(const struct fpg_timing *t, uint32_t tok)
{
	const struct token *k = &t->tk[tok];
	const struct ray_state *r = &t->rs[k->ray];

	return k->op < r->nops ? &r->ops[k->op] : NULL;
}

/* ------------------------------------------------------------------ */
/* routing                                                             */
/* ------------------------------------------------------------------ */

static void finish(struct fpg_timing *t, uint32_t tok, uint64_t when)
{
	/* the final buffer: one cycle to the output buffer */
	at(t, when + 1, D_FINAL, 0, 0, tok);
}

/* A fetched node (token op = the node visit) leaves a node fetcher. */
static void route_node(struct fpg_timing *t, uint32_t tok, uint32_t element,
		       int from_path, uint64_t when)
{
	const struct fpg_kd_op *op = op_of(t, tok);
	uint32_t per = t->d.dinds ? 4 : 8;

	if (!op) {
		finish(t, tok, when);
	} else if (op->kind == FPG_KDOP_INNER) {
		if (from_path)
			at(t, when, D_INNER_IN, t->d.begin_return_index, 1, tok);
		else
			at(t, when, D_INNER_IN,
			   (element + 1) % t->d.num_innernodes, 0, tok);
	} else {
		at(t, when, D_LEAF_IN,
		   from_path ? t->nleaf - 1 : element / per, 0, tok);
	}
}

/* After a leaf (or its comparison): finish, or fetch the popped node. */
static void after_leaf(struct fpg_timing *t, uint32_t tok, uint32_t nfp,
		       uint64_t when)
{
	struct token *k = &t->tk[tok];
	const struct ray_state *r = &t->rs[k->ray];
	uint32_t p = r->after_leaf;

	if (p + 1 < r->nops && r->ops[p].kind == FPG_KDOP_POP) {
		k->op = p + 1;
		at(t, when, D_FETCH_IN, t->f_nfp + nfp % t->d.nfp_fetchers, 0,
		   tok);
	} else {
		finish(t, tok, when);
	}
}

/* kdleaf's decision (4.3.6): the three paths. */
static void leaf_out(struct fpg_timing *t, uint32_t tok, uint32_t leaf,
		     uint64_t now)
{
	struct token *k = &t->tk[tok];
	struct ray_state *r = &t->rs[k->ray];
	uint32_t p = k->op + 1, tris = 0, last = 0;

	while (p < r->nops && (r->ops[p].kind == FPG_KDOP_IDX ||
			       r->ops[p].kind == FPG_KDOP_TRI)) {
		if (r->ops[p].kind == FPG_KDOP_TRI) {
			tris++;
			last = p;
		}
		p++;
	}
	r->after_leaf = p;
	r->pending = tris;
	r->last_tri = last;
	if (!tris) {
		/* path one: read the stack (3 cycles, 4.3.5) */
		at(t, now + t->d.lat_stack, D_STACK_OUT, leaf, 0, tok);
		return;
	}
	if (r->ops[k->op + 1].kind == FPG_KDOP_TRI) {
		/* path two: the node holds its one primitive */
		k->op += 1;
		k->final = 1;
		at(t, now + 1, D_PRIMS_IN, leaf, 0, tok);
		return;
	}
	/* path three: prepare pif copies the ray once per index page (the
	 * token array may move under tok_new: no pointer into it is kept) */
	{
		const uint32_t ray = k->ray, first = k->op + 1;

		for (p = first; p < r->after_leaf; ++p) {
			uint32_t c;

			if (r->ops[p].kind != FPG_KDOP_IDX)
				continue;
			c = tok_new(t, ray, p);
			if (t->oom)
				return;
			at(t, now + 1, D_FETCH_IN, t->f_pif + leaf, 0, c);
		}
	}
	tok_free(t, tok);
}

/* ------------------------------------------------------------------ */
/* fetchers                                                            */
/* ------------------------------------------------------------------ */

static uint64_t key_of(const struct fpg_timing *t, uint32_t tok)
{
	const struct fpg_kd_op *op = op_of(t, tok);

	return ((uint64_t)t->rs[t->tk[tok].ray].slot << 32) |
	       (op ? op->index : 0);
}

/* The RAM line kdmemmerger makes of a fetcher's request: the scene's
 * base for the fetcher's kind plus the index; a triangle is three lines
 * from prim_base + 3 x index (4.7.7, kdintersect.c). */
static uint64_t line_of(const struct fpg_timing *t, const struct fetcher *f,
			uint32_t tok)
{
	const struct fpg_kd_op *op = op_of(t, tok);
	const struct ray_state *r = &t->rs[t->tk[tok].ray];
	uint64_t index = op ? op->index : 0;

	switch (f->st.kind) {
	case FPG_TM_PIF:
		return r->primidx_base + index;
	case FPG_TM_PF:
		return r->prim_base + 3 * index;
	default:
		return r->node_base + index;
	}
}

static void record(struct fetcher *f, int hit)
{
	f->st.requests++;
	f->st.hits += hit ? 1u : 0u;
	if (f->st.window_requests == FPG_TM_WINDOW)
		f->st.window_hits -= f->window[f->wpos];
	else
		f->st.window_requests++;
	f->window[f->wpos] = hit ? 1 : 0;
	f->st.window_hits += hit ? 1u : 0u;
	f->wpos = (f->wpos + 1) % FPG_TM_WINDOW;
}

/* The uniquewaitbuffer entry fetching key, or -1 (there is at most one:
 * a second request for it waits on the first). */
static int32_t unique_find(const struct fetcher *f, uint64_t key)
{
	uint32_t i;

	if (f->ucap <= 64) {
		uint64_t bits = f->uused;

		while (bits) {
			i = (uint32_t)__builtin_ctzll(bits);
			bits &= bits - 1;
			if (f->u[i].key == key)
				return (int32_t)i;
		}
		return -1;
	}
	for (i = 0; i < f->ucap; ++i)
		if (f->u[i].used && f->u[i].key == key)
			return (int32_t)i;
	return -1;
}

/* Its first free entry (one is free: un < ucap). */
static uint32_t unique_free(const struct fetcher *f)
{
	uint32_t i;

	if (f->ucap <= 64)
		return (uint32_t)__builtin_ctzll(~f->uused);
	for (i = 0; i < f->ucap && f->u[i].used; ++i)
		;
	return i;
}

/* Accept one request if the waitbuffer and, for a new miss, the
 * uniquewaitbuffer have room (the fetcher's rdy, 4.3.3). */
static int fetcher_accept(struct fpg_timing *t, struct fetcher *f,
			  uint32_t fi, uint64_t now)
{
	struct wentry *w;
	uint32_t tok, i;
	uint64_t key;
	int32_t us = -1;

	f->blocked = 0;
	if (!f->in.n)
		return 0;
	if (f->wn == f->wcap) {
		f->st.input_stalls++;
		f->blocked = 1;
		return 0;
	}
	tok = q_front(&f->in);
	key = key_of(t, tok);
	w = &f->w[f->wn];
	if (fpg_clock_lookup(&f->cache, key)) {
		w->hit = 1;
		w->uslot = -1;
		w->ready = now + t->d.lat_cache_hit;
		if (w->ready < f->next_ready)
			f->next_ready = w->ready;
		at(t, w->ready, D_FETCH_WAKE, fi, 0, 0);
	} else {
		us = unique_find(f, key);
		if (us < 0) {
			if (f->un == f->ucap) {
				f->st.input_stalls++;
				f->blocked = 1;
				return 0;
			}
			i = unique_free(f);
			us = (int32_t)i;
			if (f->ucap <= 64)
				f->uused |= 1ull << i;
			f->u[i].used = 1;
			f->u[i].key = key;
			f->u[i].line = line_of(t, f, tok);
			f->u[i].issued = 0;
			f->u[i].left = f->lines;
			f->un++;
			for (i = 0; i < f->lines; ++i) {
				/* kdmemmerger's port buffer (4.3.4) */
				if (f->req.n >= t->d.stall_buffer)
					f->st.overflows++;
				push(t, &f->req, (uint32_t)us);
				t->req_total++;
			}
			t->fqueued[fi >> 6] |= 1ull << (fi & 63);
			if (f->req.n > f->st.max_ram_queue)
				f->st.max_ram_queue = f->req.n;
		}
		w->hit = 0;
		w->uslot = us;
		w->ready = NEVER;
	}
	record(f, w->hit);
	w->tok = tok;
	w->accepted = now;
	f->wn++;
	q_pop(&f->in);
	return 1;
}

static void fetcher_emit(struct fpg_timing *t, struct fetcher *f,
			 uint32_t fi, uint32_t tok, uint64_t now)
{
	switch (f->st.kind) {
	case FPG_TM_NF:
		route_node(t, tok, f->out_to, 0, now + t->d.lat_decode);
		break;
	case FPG_TM_NFP:
		route_node(t, tok, 0, 1, now + t->d.lat_decode);
		break;
	case FPG_TM_PIF:
		at(t, now + 1, D_PRIMS_IN, f->out_to, 1, tok);
		break;
	case FPG_TM_PF:
		t->tk[tok].port = (uint8_t)f->out_to;
		at(t, now + t->d.lat_intersect, D_TRI_OUT, 0, 0, tok);
		break;
	}
	(void)fi;
}

/* Close the waitbuffer's gap at entry i (a few entries: a loop, not a
 * library call) */
static void wb_remove(struct fetcher *f, uint32_t i)
{
	for (; i + 1 < f->wn; ++i)
		f->w[i] = f->w[i + 1];
	f->wn--;
}

static void fetcher_take_head(struct fpg_timing *t, struct fetcher *f,
			      uint32_t fi, uint64_t now)
{
	struct wentry *w = &f->w[0];
	uint32_t i;

	if (w->hit) {
		f->st.hit_latency_sum += w->ready - w->accepted;
		f->st.hit_count++;
	} else {
		f->st.ram_latency_sum += w->ready - w->accepted;
		f->st.ram_count++;
	}
	fetcher_emit(t, f, fi, w->tok, now);
	wb_remove(f, 0);
	f->next_ready = NEVER;
	for (i = 0; i < f->wn; ++i)
		if (f->w[i].ready < f->next_ready)
			f->next_ready = f->w[i].ready;
}

/*
 * SYNC_OUTPUT (4.3.3): the primitive fetchers forward the primitives the
 * arbiter sent in one cycle together, once every one of them is fetched
 * (each fetcher is in-order, so a group's primitives are at the heads of
 * their fetchers in the same order everywhere). Returns 1 if the group
 * of f's head left.
 */
static int sync_output(struct fpg_timing *t, struct fetcher *f, uint64_t now)
{
	const struct token *k = &t->tk[f->w[0].tok];
	uint32_t j, ready = 0;

	for (j = t->f_pf; j < t->nfet; ++j) {
		const struct fetcher *g = &t->f[j];

		if (g->wn && g->w[0].ready <= now && g->synced_at != now &&
		    t->tk[g->w[0].tok].group == k->group)
			ready++;
	}
	if (ready < k->gsize)
		return 0; /* the group's last primitive wakes it (an event) */
	{
		const uint32_t group = k->group;

		for (j = t->f_pf; j < t->nfet; ++j) {
			struct fetcher *g = &t->f[j];

			if (g->wn && g->w[0].ready <= now && g->synced_at != now &&
			    t->tk[g->w[0].tok].group == group) {
				fetcher_take_head(t, g, j, now);
				g->synced_at = now;
			}
		}
	}
	return 1;
}

/* Forward ready data: in-order fetchers the head only, one a cycle;
 * out-of-order node fetchers up to two a cycle (the cache port and the
 * RAM port, two kdnodedecode instances, Figure 4.7). */
static int fetcher_output(struct fpg_timing *t, struct fetcher *f,
			  uint32_t fi, uint64_t now)
{
	uint32_t i = 0, sent = 0, limit = f->inorder ? 1 : 2;
	int more = 0;

	if (f->next_ready > now)
		return f->next_ready <= now + 1;
	if (f->st.kind == FPG_TM_PF && t->d.sync_output) {
		if (f->synced_at == now)
			return 1; /* its next head may go next cycle */
		if (f->w[0].ready > now)
			return f->w[0].ready <= now + 1;
		return sync_output(t, f, now);
	}

	while (i < f->wn && sent < limit) {
		struct wentry *w = &f->w[i];

		if (w->ready > now) {
			if (f->inorder)
				break;
			++i;
			continue;
		}
		/* the fetch latency: request to data (an in-order fetcher
		 * may hold the data longer; that shows in the throughput) */
		if (w->hit) {
			f->st.hit_latency_sum += w->ready - w->accepted;
			f->st.hit_count++;
		} else {
			f->st.ram_latency_sum += w->ready - w->accepted;
			f->st.ram_count++;
		}
		fetcher_emit(t, f, fi, w->tok, now);
		wb_remove(f, i);
		sent++;
	}
	f->next_ready = NEVER;
	for (i = 0; i < f->wn; ++i) {
		if (f->w[i].ready < f->next_ready)
			f->next_ready = f->w[i].ready;
		if (f->w[i].ready <= now + 1)
			more = 1;
	}
	return more;
}

static void fetcher_response(struct fpg_timing *t, struct fetcher *f,
			     uint32_t fi, uint32_t us, uint64_t now)
{
	struct uentry *u = &f->u[us];
	uint32_t i;

	if (--u->left)
		return;
	/* the data goes into the cache and to every waiting request */
	if (!fpg_clock_lookup(&f->cache, u->key))
		fpg_clock_insert(&f->cache, u->key);
	for (i = 0; i < f->wn; ++i)
		if (f->w[i].uslot == (int32_t)us) {
			f->w[i].uslot = -1;
			f->w[i].ready = now;
			f->next_ready = now;
			set_bit(t->fdue, fi);
		}
	u->used = 0;
	if (f->ucap <= 64)
		f->uused &= ~(1ull << us);
	f->un--;
}

static void ram_answer_push(struct fpg_timing *t, uint64_t when,
			    uint32_t fetcher, uint32_t uslot)
{
	struct ram_answer *a;

	if (t->ans_n == t->ans_cap) {
		uint32_t cap = t->ans_cap ? 2 * t->ans_cap : 64, i;
		struct ram_answer *b = malloc(cap * sizeof(*b));

		if (!b) {
			t->oom = 1;
			return;
		}
		for (i = 0; i < t->ans_n; ++i)
			b[i] = t->ans[(t->ans_head + i) & (t->ans_cap - 1)];
		free(t->ans);
		t->ans = b;
		t->ans_head = 0;
		t->ans_cap = cap;
	}
	a = &t->ans[(t->ans_head + t->ans_n) & (t->ans_cap - 1)];
	a->when = when;
	a->fetcher = fetcher;
	a->uslot = uslot;
	t->ans_n++;
}

/* The first fetcher at or after `from`, round the ring, with RAM line
 * requests queued (there is one: req_total is not 0). */
static uint32_t next_queued(const struct fpg_timing *t, uint32_t from)
{
	uint32_t w = from >> 6, n;
	uint64_t bits = t->fqueued[w] & (~0ull << (from & 63));

	for (n = 0; n <= t->fwords; ++n) {
		if (bits)
			return (w << 6) + (uint32_t)__builtin_ctzll(bits);
		if (++w == t->fwords)
			w = 0;
		bits = t->fqueued[w];
	}
	return from; /* not reached */
}

static void merger_popped(struct fpg_timing *t, struct fetcher *f, uint32_t fi)
{
	t->req_total--;
	if (!f->req.n)
		t->fqueued[fi >> 6] &= ~(1ull << (fi & 63));
}

/* kdmemmerger (4.7.7): one request a cycle, round robin over the fetchers,
 * alternating between the RAM ports; the RAM answers in order after its
 * latency. The round robin's pointer moves past each fetcher it serves;
 * one it finds waiting (DDR3 queue full, port busy) keeps its turn. */
static int merger_step(struct fpg_timing *t, uint64_t now)
{
	uint32_t sent = 0;

	while (sent < t->d.merger_per_cycle && t->req_total) {
		const uint32_t fi = next_queued(t, t->merger_rr);
		struct fetcher *f = &t->f[fi];
		uint32_t r;

		if (t->d.ram_model == FPG_RAM_DDR3) {
			/* both ports lead to the one controller, in the order
			 * kdmemmerger sends: its queue full, the request
			 * waits in the fetcher's buffer */
			uint64_t abs = t->time_base + now, done;
			uint32_t us;
			struct uentry *u;

			uint64_t ready = fpg_ddr3_ready(&t->ram, abs);

			if (ready > abs) {
				t->merger_rr = fi;
				/* nothing moves here before the queue has room:
				 * an event then lets the run skip the cycles */
				t->merger_wake = ready - t->time_base;
				return sent ? 1 : 0;
			}
			us = q_pop(&f->req);
			merger_popped(t, f, fi);
			u = &f->u[us];
			done = fpg_ddr3_access(&t->ram, abs, u->line + u->issued++,
					       0, NULL);
			ram_answer_push(t, done - t->time_base, fi, us);
		} else {
			if (t->port_free[t->ram_rr] > now) {
				/* the port is busy: the request waits in its
				 * buffer */
				t->merger_rr = fi;
				break;
			}
			t->port_free[t->ram_rr] = now + t->d.ram_interval;
			at(t, now + t->d.lat_ram, D_FETCH_RESP, fi, 0,
			   q_pop(&f->req));
			merger_popped(t, f, fi);
		}
		t->merger_rr = fi + 1 == t->nfet ? 0 : fi + 1;
		r = t->ram_rr + 1;
		t->ram_rr = r == t->d.ram_ports ? 0 : r;
		t->ram_requests++;
		sent++;
	}
	return t->req_total != 0;
}

/* ------------------------------------------------------------------ */
/* build output and arbiter (4.3.6, 4.7.9)                             */
/* ------------------------------------------------------------------ */

/* Take the next primitive of kdleaf j for the arbiter: a pif node is
 * never interleaved with single-primitive nodes. */
static int leaf_take(struct fpg_timing *t, uint32_t j, int *from_multi)
{
	struct queue *s = &t->single[j], *m = &t->multi[j];
	int use_multi;

	if (t->multi_open[j])
		use_multi = 1;
	else if (s->n && m->n)
		use_multi = (t->leaf_rr[j]++ & 1u) != 0;
	else if (m->n)
		use_multi = 1;
	else if (s->n)
		use_multi = 0;
	else
		return -1;
	if (use_multi && !m->n)
		return -1;
	*from_multi = use_multi;
	return 0;
}

static int arbiter_step(struct fpg_timing *t, uint64_t now)
{
	uint32_t slot, tries;
	int sent = 0;

	uint32_t sent_tok[FPG_TM_MAX_INSTANCES], nsent = 0;

	if (!t->prims_queued)
		return 0;
	for (slot = 0; slot < t->d.num_intersecttri; ++slot) {
		int multi = 0;
		uint32_t j = 0, tok;
		struct queue *q;

		if (t->arb_lock >= 0) {
			j = (uint32_t)t->arb_lock;
			if (leaf_take(t, j, &multi))
				break;
		} else {
			for (tries = 0; tries < t->nleaf; ++tries) {
				j = (t->arb_rr + tries) % t->nleaf;
				if (!leaf_take(t, j, &multi))
					break;
			}
			if (tries == t->nleaf)
				break;
			t->arb_rr = (j + 1) % t->nleaf;
		}
		q = multi ? &t->multi[j] : &t->single[j];
		tok = q_pop(q);
		t->prims_queued--;
		if (multi)
			t->multi_open[j] = !t->tk[tok].final;
		t->arb_lock = t->tk[tok].final ? -1 : (int)j;
		at(t, now + 1, D_FETCH_IN, t->f_pf + slot, 0, tok);
		sent_tok[nsent++] = tok;
		sent = 1;
	}
	/* one group for SYNC_OUTPUT: what left the arbiter in this cycle */
	if (nsent) {
		t->arb_cycle++;
		for (slot = 0; slot < nsent; ++slot) {
			t->tk[sent_tok[slot]].group = t->arb_cycle;
			t->tk[sent_tok[slot]].gsize = (uint8_t)nsent;
		}
	}
	/* what it could not send waits for a kdleaf's output: an event */
	return sent;
}

/* ------------------------------------------------------------------ */
/* the innernode chain                                                 */
/* ------------------------------------------------------------------ */

static int inner_step(struct fpg_timing *t, uint32_t k, uint64_t now)
{
	struct queue *q = NULL;
	uint32_t tok;

	/* reinsertion first, then the chain, then new rays (4.3) */
	if (k == t->d.begin_return_index && t->reinsert.n)
		q = &t->reinsert;
	else if (t->inner_chain[k].n)
		q = &t->inner_chain[k];
	if (q) {
		tok = q_pop(q);
		t->inner_queued--;
	} else if (k == 0 && t->newray.n) {
		if (!t->stacks_free) {
			/* only a ray leaving frees one: an event */
			t->stack_stalls++;
			t->stack_blocked = 1;
			return 0;
		}
		tok = q_pop(&t->newray);
		t->stacks_free--;
		t->rs[t->tk[tok].ray].has_stack = 1;
	} else {
		return 0;
	}
	at(t, now + t->d.lat_innernode, D_INNER_OUT, k, 0, tok);
	return 1;
}

/* ------------------------------------------------------------------ */
/* events                                                              */
/* ------------------------------------------------------------------ */

static void deliver(struct fpg_timing *t, const struct event *e, uint64_t now)
{
	struct token *k = &t->tk[e->tok];
	struct ray_state *r;
	const struct fpg_kd_op *op;

	switch ((enum dest)e->dest) {
	case D_PREP_OUT:
		t->in_prep--;
		r = &t->rs[k->ray];
		if (!r->nops) {
			finish(t, e->tok, now); /* the box is missed */
		} else if (r->ops[0].kind == FPG_KDOP_LEAF) {
			/* a root leaf: straight to the last kdleaf (4.7.4) */
			at(t, now + 1, D_LEAF_IN, t->nleaf - 1, 0, e->tok);
		} else {
			push(t, &t->newray, e->tok);
		}
		break;
	case D_INNER_IN:
		push(t, e->a ? &t->reinsert : &t->inner_chain[e->arg], e->tok);
		t->inner_queued++;
		break;
	case D_INNER_OUT:
		k->op += 1; /* the next node to fetch */
		if (!op_of(t, e->tok))
			finish(t, e->tok, now);
		else
			fetcher_push(t, &t->f[t->f_nf + e->arg], e->tok);
		break;
	case D_FETCH_IN:
		fetcher_push(t, &t->f[e->arg], e->tok);
		break;
	case D_FETCH_RESP:
		fetcher_response(t, &t->f[e->arg], e->arg, e->tok, now);
		break;
	case D_FETCH_WAKE:
		set_bit(t->fdue, e->arg); /* a hit's data is ready */
		break;
	case D_LEAF_IN:
		push(t, &t->leaf_in[e->arg], e->tok);
		t->leaf_queued++;
		break;
	case D_LEAF_OUT:
		leaf_out(t, e->tok, e->arg, now);
		break;
	case D_STACK_OUT:
		after_leaf(t, e->tok, e->arg, now);
		break;
	case D_PRIMS_IN:
		if (!e->a) {
			push(t, &t->single[e->arg], e->tok);
			t->prims_queued++;
			break;
		}
		/* a page of indices: one copy per primitive of this node (no
		 * pointer into the token array is kept across tok_new) */
		r = &t->rs[k->ray];
		{
			const uint32_t ray = k->ray;
			uint32_t p;

			for (p = k->op + 1; p < r->nops &&
			     r->ops[p].kind == FPG_KDOP_TRI; ++p) {
				uint32_t c = tok_new(t, ray, p);

				if (t->oom)
					return;
				t->tk[c].final = p == r->last_tri;
				push(t, &t->multi[e->arg], c);
				t->prims_queued++;
			}
		}
		tok_free(t, e->tok);
		break;
	case D_TRI_OUT:
		r = &t->rs[k->ray];
		if (--r->pending) {
			tok_free(t, e->tok);
			break;
		}
		/* kdcompare: plain (3) or complex with log2 stages (4.3.7) */
		{
			uint32_t lat = t->d.lat_compare, n = 1;

			while (n < t->d.num_intersecttri) {
				n <<= 1;
				lat++;
			}
			at(t, now + lat, D_CMP_OUT, k->port, 0, e->tok);
		}
		break;
	case D_CMP_OUT:
		after_leaf(t, e->tok, e->arg, now);
		break;
	case D_FINAL:
		r = &t->rs[k->ray];
		r->done = now;
		if (r->has_stack) {
			t->stacks_free++;
			r->has_stack = 0;
		}
		t->in_flight--;
		tok_free(t, e->tok);
		break;
	}
	(void)op;
}

/* ------------------------------------------------------------------ */
/* a batch                                                             */
/* ------------------------------------------------------------------ */

void fpg_tm_count_ops(const struct fpg_kd_op *ops, uint32_t nops,
		      struct fpg_tm_opcounts *c)
{
	uint32_t p, leaf_tris = 0;
	int in_leaf = 0;

	memset(c, 0, sizeof(*c));
	for (p = 0; p < nops; ++p) {
		switch (ops[p].kind) {
		case FPG_KDOP_INNER:
			c->t++;
			c->nf++;
			break;
		case FPG_KDOP_LEAF:
			if (in_leaf && leaf_tris)
				c->c++;
			in_leaf = 1;
			leaf_tris = 0;
			c->l++;
			break;
		case FPG_KDOP_IDX:
			c->ip++;
			break;
		case FPG_KDOP_TRI:
			c->i++;
			c->pf++;
			leaf_tris++;
			break;
		case FPG_KDOP_POP:
			c->nfp++;
			break;
		}
		if (ops[p].kind == FPG_KDOP_INNER || ops[p].kind == FPG_KDOP_POP) {
			if (in_leaf && leaf_tris)
				c->c++;
			in_leaf = 0;
			leaf_tris = 0;
		}
	}
	if (in_leaf && leaf_tris)
		c->c++;
	/* the root's node comes with CHGSCN: the first INNER fetches the
	 * next node, so nf counts the INNER ops; a POP's node is fetched by
	 * an nfp */
}

static uint64_t next_event_time(const struct fpg_timing *t, uint64_t now)
{
	uint64_t dt, first = NEVER;

	if (t->ans_n)
		first = t->ans[t->ans_head].when;
	if (t->merger_wake != NEVER && t->merger_wake > now &&
	    t->merger_wake < first)
		first = t->merger_wake;
	if (!t->events)
		return first;
	/* the slots now+1 .. now+wmask, word by word from the bitmap */
	for (dt = 1; dt <= t->wmask && now + dt < first;) {
		uint64_t slot = (now + dt) & t->wmask;
		uint64_t word = t->wbits[slot >> 6] >> (slot & 63);

		if (word) {
			dt += (uint64_t)__builtin_ctzll(word);
			return dt <= t->wmask && now + dt < first ? now + dt : first;
		}
		dt += 64 - (slot & 63);
	}
	return first;
}

int fpg_timing_run(struct fpg_timing *t, const struct fpg_tm_ray *rays,
		   size_t n, const uint64_t *arrive,
		   struct fpg_tm_ray_time *times, struct fpg_tm_batch *out)
{
	uint64_t now = 0, next_feed = 0, done_count, last_feed = 0;
	size_t fed = 0, i;
	uint32_t k, w;

	memset(out, 0, sizeof(*out));
	out->rays = n;
	if (!n)
		return 0;
	if (n > t->rs_cap) {
		struct ray_state *rs = realloc(t->rs, n * sizeof(*rs));

		if (!rs)
			return -1;
		t->rs = rs;
		t->rs_cap = n;
	}
	t->nrays = n;
	for (i = 0; i < n; ++i) {
		memset(&t->rs[i], 0, sizeof(t->rs[i]));
		t->rs[i].ops = rays[i].ops;
		t->rs[i].nops = rays[i].nops;
		t->rs[i].slot = rays[i].slot;
		t->rs[i].node_base = rays[i].node_base;
		t->rs[i].prim_base = rays[i].prim_base;
		t->rs[i].primidx_base = rays[i].primidx_base;
	}
	t->time_base = t->cycles;
	t->oom = 0;
	t->merger_wake = NEVER;
	t->ans_n = 0;
	t->ans_head = 0;
	memset(t->port_free, 0, sizeof(t->port_free));
	t->stacks_free = t->d.num_stacks;
	t->in_prep = 0;
	t->in_flight = 0;
	done_count = 0;
	/* cycle 0 is the command block; each ray takes in_cycles_per_ray */
	next_feed = arrive ? arrive[0] : t->d.in_cycles_per_ray;
	if (next_feed < t->d.in_cycles_per_ray)
		next_feed = t->d.in_cycles_per_ray;

	while (done_count < n && !t->oom) {
		struct bucket *b = &t->wheel[now & t->wmask];
		int busy = 0;
		uint32_t e;

		/* 1. what arrives this cycle, in the order it was sent: the
		 * DRAM's answers first (they only fill caches and waitbuffer
		 * entries, nothing the other events read) */
		while (t->ans_n && t->ans[t->ans_head].when == now) {
			const struct ram_answer *a = &t->ans[t->ans_head];

			fetcher_response(t, &t->f[a->fetcher], a->fetcher,
					 a->uslot, now);
			t->ans_head = (t->ans_head + 1) & (t->ans_cap - 1);
			t->ans_n--;
		}
		if (t->merger_wake == now)
			t->merger_wake = NEVER;
		if (b->n) {
			/* a delivery may add events for this cycle (and move
			 * the slot's array): each is copied out first */
			for (e = 0; e < b->n; ++e) {
				struct event ev = b->e[e];

				if (ev.dest == D_FINAL)
					done_count++;
				deliver(t, &ev, now);
			}
			t->events -= b->n;
			b->n = 0;
			t->wbits[(now & t->wmask) >> 6] &= ~(1ull << (now & 63));
		}

		/* 2. FPGRayIF's input: a ray when its blocks are in and the
		 * newray buffer (kdintersect's ready) has room */
		t->feed_blocked = 0;
		t->stack_blocked = 0;
		if (fed < n && next_feed <= now) {
			if (t->newray.n + t->in_prep < t->d.newray_buffer) {
				uint32_t tok = tok_new(t, (uint32_t)fed, 0);

				t->rs[fed].enter = now;
				t->in_prep++;
				t->in_flight++;
				if (t->in_flight > out->max_in_flight)
					out->max_in_flight = t->in_flight;
				at(t, now + t->d.lat_prepare, D_PREP_OUT, 0, 0, tok);
				last_feed = now;
				fed++;
				if (fed < n) {
					next_feed = last_feed + t->d.in_cycles_per_ray;
					if (arrive && arrive[fed] > next_feed)
						next_feed = arrive[fed];
				}
				busy = 1;
			} else {
				t->newray_stalls++;
				t->feed_blocked = 1;
			}
		}

		/* 3. fetchers: forward ready data, then take a request */
		for (w = 0; w < t->fwords; ++w) {
			uint64_t bits = t->fdue[w];

			while (bits) {
				struct fetcher *f;

				k = w * 64 + (uint32_t)__builtin_ctzll(bits);
				bits &= bits - 1;
				f = &t->f[k];
				busy |= fetcher_output(t, f, k, now);
				if (f->next_ready > now)
					t->fdue[w] &= ~(1ull << (k & 63));
			}
		}
		for (w = 0; w < t->fwords; ++w) {
			uint64_t bits = t->finput[w];

			while (bits) {
				struct fetcher *f;

				k = w * 64 + (uint32_t)__builtin_ctzll(bits);
				bits &= bits - 1;
				f = &t->f[k];
				busy |= fetcher_accept(t, f, k, now);
				if (!f->in.n)
					t->finput[w] &= ~(1ull << (k & 63));
			}
		}
		/* 4. kdmemmerger */
		busy |= merger_step(t, now);
		/* 5. kdleaf inputs, one a cycle each */
		for (k = 0; t->leaf_queued && k < t->nleaf; ++k)
			if (t->leaf_in[k].n) {
				at(t, now + t->d.lat_leaf, D_LEAF_OUT, k, 0,
				   q_pop(&t->leaf_in[k]));
				t->leaf_queued--;
				busy = 1;
			}
		/* 6. build output and arbiter to the primitive fetchers */
		busy |= arbiter_step(t, now);
		/* 7. the innernode chain, one ray per element a cycle */
		if (t->inner_queued || t->newray.n)
			for (k = 0; k < t->d.num_innernodes; ++k)
				busy |= inner_step(t, k, now);

		if (done_count == n)
			break;
		if (busy) {
			now++;
		} else {
			/* nothing can move before the next event or input: skip
			 * there, counting the stalls of the skipped cycles */
			uint64_t next = next_event_time(t, now), skipped;

			if (fed < n && !t->feed_blocked && next_feed < next)
				next = next_feed > now ? next_feed : now + 1;
			if (next == NEVER)
				break; /* cannot happen: a ray is always somewhere */
			skipped = next - now - 1;
			if (t->stack_blocked)
				t->stack_stalls += skipped;
			if (t->feed_blocked)
				t->newray_stalls += skipped;
			/* a request waits only in a fetcher with input */
			for (w = 0; w < t->fwords; ++w) {
				uint64_t bits = t->finput[w];

				while (bits) {
					k = w * 64 + (uint32_t)__builtin_ctzll(bits);
					bits &= bits - 1;
					if (t->f[k].blocked)
						t->f[k].st.input_stalls += skipped;
				}
			}
			now = next;
		}
	}

	/* the output buffer gives results back in request order (resorting),
	 * one block a cycle: the theoretical output time (5.3.2) */
	{
		uint64_t prev_out = 0;

		out->first_enter = t->rs[0].enter;
		for (i = 0; i < n; ++i) {
			struct ray_state *r = &t->rs[i];
			uint64_t o = (r->done > prev_out ? r->done : prev_out) +
				     t->d.out_cycles_per_ray;

			prev_out = o;
			if (r->done > out->last_done)
				out->last_done = r->done;
			out->latency_sum += r->done - r->enter;
			if (times) {
				times[i].enter = r->enter;
				times[i].done = r->done;
				times[i].out = o;
			}
			/* running sums over the window: statistics reads are
			 * cheap whatever the window */
			t->win_raw_sum -= t->win_raw[t->win_pos];
			t->win_out_sum -= t->win_out[t->win_pos];
			t->win_raw[t->win_pos] = r->done - r->enter;
			t->win_out[t->win_pos] = o - r->enter;
			t->win_raw_sum += t->win_raw[t->win_pos];
			t->win_out_sum += t->win_out[t->win_pos];
			t->win_pos = (t->win_pos + 1) % FPG_TM_WINDOW;
			if (t->win_n < FPG_TM_WINDOW)
				t->win_n++;
		}
		out->last_out = prev_out;
	}
	t->cycles += out->last_out;
	t->rays += n;
	if (out->max_in_flight > t->max_in_flight)
		t->max_in_flight = out->max_in_flight;
	/* nothing is left in flight; drop stray tokens */
	t->ntk = 0;
	t->tk_free.n = 0;
	t->tk_free.head = 0;
	return t->oom ? -1 : 0;
}

void fpg_timing_stats(const struct fpg_timing *t, struct fpg_tm_stats *s)
{
	uint32_t k;

	memset(s, 0, sizeof(*s));
	s->cycles = t->cycles;
	s->rays = t->rays;
	s->ram_requests = t->ram_requests;
	s->newray_stalls = t->newray_stalls;
	s->stack_stalls = t->stack_stalls;
	s->max_in_flight = t->max_in_flight;
	s->window_rays = t->win_n;
	s->window_raw_sum = t->win_raw_sum;
	s->window_out_sum = t->win_out_sum;
	/* a snapshot the caller reads; the model itself does not change */
	for (k = 0; k < t->nfet; ++k) {
		((struct fpg_timing *)t)->fst[k] = t->f[k].st;
		s->overflows += t->f[k].st.overflows;
	}
	s->fetchers = t->nfet;
	s->fetcher = t->fst;
	s->ram_row_hits = t->ram.hits;
	s->ram_row_misses = t->ram.misses;
	s->ram_row_conflicts = t->ram.conflicts;
	s->ram_refreshes = t->ram.refreshes;
}

double fpg_tm_hit_rate_pct(const struct fpg_tm_stats *s)
{
	double sum = 0;
	uint32_t k, used = 0;

	for (k = 0; k < s->fetchers; ++k) {
		const struct fpg_tm_fetcher_stats *f = &s->fetcher[k];

		if (!f->window_requests)
			continue;
		sum += 100.0 * f->window_hits / f->window_requests;
		used++;
	}
	return used ? sum / used : -1;
}
