/* SPDX-License-Identifier: MIT */
/*
 * The pool behind emu:threads=N (docs/performance.md section 1).
 *
 * The card finishes its rays in flight once per DMA period that reads
 * results, so a batch of 65,536 rays is a few hundred jobs of a few hundred
 * rays each, a fraction of a millisecond apiece. What such a pool must not
 * do is make the caller wait for a worker that has not started: on a
 * loaded machine a sleeping thread gets its core milliseconds after it is
 * woken, and the first version of this pool (the caller waited until every
 * worker had seen the job and found nothing left) spent most of a batch
 * that way (threads=2 at a quarter of threads=1's speed).
 *
 * So:
 * - chunks are claimed with one atomic compare-and-swap on a cursor that
 *   holds the job's generation beside the next index: a worker that comes
 *   late finds the generation moved on and claims nothing, without a lock
 *   and without the caller waiting for it;
 * - a job is over when all its items are done (a count of finished items),
 *   not when every worker has checked in: the caller waits only for chunks
 *   another thread has actually taken, one chunk at most per thread, and
 *   chunks shrink towards the end of a job so that this one is short;
 * - idle workers spin for a short while before they sleep (jobs follow
 *   each other within microseconds inside a batch, and a futex wake-up
 *   costs more than the spin), and the caller wakes sleepers only if there
 *   are any; with more threads than CPUs nobody spins (a spinning thread
 *   would take the core from the one it waits for);
 * - the caller works too and, if no worker shows up, does the whole job
 *   itself: never slower than one thread by more than the publishing.
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, sysconf */
#include "workers.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* How long an idle thread polls before it sleeps (ns). Long enough to span
 * the gap between two flushes of a batch (the input of one DMA period:
 * microseconds), short enough that a pool between batches costs nothing
 * that matters. */
#define FPG_POOL_SPIN_NS 100000

/* The cursor: generation in the high half, next item in the low half. A
 * worker holding a stale copy of a job could claim from a new one only if
 * exactly 2^32 jobs were published while it was descheduled between
 * copying the job and its first claim. */
#define CURSOR(gen, next) (((uint64_t)(gen) << 32) | (uint64_t)(next))
#define CURSOR_GEN(c) ((uint32_t)((c) >> 32))
#define CURSOR_NEXT(c) ((uint32_t)(c))

struct fpg_job {
	fpg_pool_fn fn;
	void *ctx;
	size_t n, chunk;
	unsigned threads;
	uint32_t gen;
};

struct fpg_pool {
	unsigned threads;
	uint64_t spin_ns;      /* FPG_POOL_SPIN_NS, or 0: more threads than CPUs */
	pthread_t *tid;

	/* claimed by every thread: a line of its own */
	_Alignas(64) _Atomic uint64_t cursor;
	_Alignas(64) _Atomic size_t finished; /* items done in this job */
	_Alignas(64) _Atomic uint32_t published; /* generation of the job */

	_Alignas(64) pthread_mutex_t lock;
	pthread_cond_t start;  /* a new job, or shutdown */
	pthread_cond_t done;   /* the job's last item is done */
	unsigned sleepers;     /* workers waiting on start */
	unsigned char *held;   /* per worker: fpg_pool_hold() */
	int caller_waits;      /* the caller waits on done */
	_Atomic int shutdown;
	struct fpg_job job;    /* the current job, written under lock */
};

struct worker_arg {
	struct fpg_pool *pool;
	unsigned index;
};

static void cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
	__builtin_ia32_pause();
#endif
}

static uint64_t now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/* How many of the `left` items still unclaimed the next claim takes: the
 * job's chunk, but a share of what is left once that is smaller (guided
 * self-scheduling), down to an eighth of a chunk: the threads then finish
 * within a short chunk of each other, so the caller's wait for the last
 * chunk another thread holds is short (a card flush is only 8 chunks). */
static size_t chunk_at(const struct fpg_job *j, size_t left)
{
	const size_t least = (j->chunk + 7) / 8;
	size_t take = left / (2 * (size_t)j->threads);

	if (take > j->chunk)
		take = j->chunk;
	if (take < least)
		take = least;
	return take < left ? take : left;
}

/* Claim the next chunk of job j; 0 when none is left or j is over. */
static int claim(struct fpg_pool *p, const struct fpg_job *j, size_t *begin,
		 size_t *end)
{
	uint64_t c = atomic_load_explicit(&p->cursor, memory_order_acquire);

	for (;;) {
		size_t next = CURSOR_NEXT(c), stop;

		if (CURSOR_GEN(c) != j->gen || next >= j->n)
			return 0;
		stop = next + chunk_at(j, j->n - next);
		if (atomic_compare_exchange_weak_explicit(
			    &p->cursor, &c, CURSOR(j->gen, stop),
			    memory_order_acq_rel, memory_order_acquire)) {
			*begin = next;
			*end = stop;
			return 1;
		}
	}
}

/* Run chunks of j until none is left. Returns after the caller may have
 * returned from fpg_pool_run if this thread did not finish the last item:
 * nothing of j is touched after its last item is counted. */
static void work(struct fpg_pool *p, const struct fpg_job *j, unsigned worker)
{
	size_t begin, end;

	while (claim(p, j, &begin, &end)) {
		size_t before;

		j->fn(j->ctx, begin, end, worker);
		before = atomic_fetch_add_explicit(&p->finished, end - begin,
						   memory_order_acq_rel);
		if (worker && before + (end - begin) == j->n) {
			/* the last item: the caller may be asleep */
			pthread_mutex_lock(&p->lock);
			if (p->caller_waits)
				pthread_cond_signal(&p->done);
			pthread_mutex_unlock(&p->lock);
		}
	}
}

/* Wait until a job newer than seen is published (or shutdown); 0 on
 * shutdown, else 1 with the job copied to *j. */
static int wait_job(struct fpg_pool *p, unsigned worker, uint32_t seen,
		    struct fpg_job *j)
{
	const uint64_t until = now_ns() + p->spin_ns;
	unsigned spins = 0;

	while (p->spin_ns &&
	       atomic_load_explicit(&p->published, memory_order_acquire) ==
		       seen &&
	       !atomic_load_explicit(&p->shutdown, memory_order_relaxed)) {
		cpu_relax();
		if (++spins % 64 == 0 && now_ns() > until)
			break;
	}
	pthread_mutex_lock(&p->lock);
	while ((p->job.gen == seen || p->held[worker]) && !p->shutdown) {
		p->sleepers++;
		pthread_cond_wait(&p->start, &p->lock);
		p->sleepers--;
	}
	*j = p->job;
	pthread_mutex_unlock(&p->lock);
	return !atomic_load_explicit(&p->shutdown, memory_order_relaxed);
}

static void *worker_main(void *arg)
{
	struct worker_arg wa = *(struct worker_arg *)arg;
	struct fpg_pool *p = wa.pool;
	struct fpg_job j;
	uint32_t seen = 0;

	free(arg);
	while (wait_job(p, wa.index, seen, &j)) {
		seen = j.gen;
		work(p, &j, wa.index);
	}
	return NULL;
}

struct fpg_pool *fpg_pool_new(unsigned threads)
{
	struct fpg_pool *p;
	unsigned i;
	long cpus;

	if (threads < 1)
		threads = 1;
	p = aligned_alloc(64, (sizeof(*p) + 63) / 64 * 64);
	if (!p)
		return NULL;
	memset(p, 0, sizeof(*p));
	p->threads = threads;
	cpus = sysconf(_SC_NPROCESSORS_ONLN);
	p->spin_ns = cpus >= (long)threads ? FPG_POOL_SPIN_NS : 0;
	atomic_init(&p->cursor, CURSOR(0, 0));
	atomic_init(&p->finished, 0);
	atomic_init(&p->published, 0);
	atomic_init(&p->shutdown, 0);
	pthread_mutex_init(&p->lock, NULL);
	pthread_cond_init(&p->start, NULL);
	pthread_cond_init(&p->done, NULL);
	p->held = calloc(threads, 1);
	if (!p->held)
		goto fail;
	if (threads > 1) {
		p->tid = calloc(threads - 1, sizeof(*p->tid));
		if (!p->tid)
			goto fail;
	}
	for (i = 1; i < threads; ++i) {
		struct worker_arg *wa = malloc(sizeof(*wa));

		if (!wa)
			goto fail_started;
		wa->pool = p;
		wa->index = i;
		if (pthread_create(&p->tid[i - 1], NULL, worker_main, wa)) {
			free(wa);
			goto fail_started;
		}
	}
	return p;

fail_started:
	p->threads = i; /* join only those started */
	fpg_pool_free(p);
	return NULL;
fail:
	pthread_cond_destroy(&p->start);
	pthread_cond_destroy(&p->done);
	pthread_mutex_destroy(&p->lock);
	free(p->held);
	free(p);
	return NULL;
}

void fpg_pool_free(struct fpg_pool *p)
{
	unsigned i;

	if (!p)
		return;
	pthread_mutex_lock(&p->lock);
	atomic_store(&p->shutdown, 1);
	pthread_cond_broadcast(&p->start);
	pthread_mutex_unlock(&p->lock);
	for (i = 1; i < p->threads; ++i)
		pthread_join(p->tid[i - 1], NULL);
	pthread_cond_destroy(&p->start);
	pthread_cond_destroy(&p->done);
	pthread_mutex_destroy(&p->lock);
	free(p->tid);
	free(p->held);
	free(p);
}

void fpg_pool_hold(struct fpg_pool *p, unsigned worker, int hold)
{
	if (worker == 0 || worker >= p->threads)
		return;
	pthread_mutex_lock(&p->lock);
	p->held[worker] = hold != 0;
	if (!hold)
		pthread_cond_broadcast(&p->start);
	pthread_mutex_unlock(&p->lock);
}

unsigned fpg_pool_threads(const struct fpg_pool *p)
{
	return p->threads;
}

void fpg_pool_run(struct fpg_pool *p, size_t n, size_t chunk, fpg_pool_fn fn,
		  void *ctx)
{
	struct fpg_job j;
	uint64_t until;
	unsigned spins = 0;

	if (n == 0)
		return;
	if (chunk == 0)
		chunk = 1;
	/* small jobs are not worth waking anybody; the cursor holds 32 bits
	 * of index (the card's jobs are at most its output buffer, 2^24) */
	if (p->threads == 1 || n <= chunk || n > UINT32_MAX - chunk) {
		fn(ctx, 0, n, 0);
		return;
	}
	pthread_mutex_lock(&p->lock);
	j = (struct fpg_job){ fn, ctx, n, chunk, p->threads, p->job.gen + 1 };
	if (!j.gen) /* 0 is "no job yet" for the workers */
		j.gen = 1;
	p->job = j;
	atomic_store_explicit(&p->finished, 0, memory_order_relaxed);
	atomic_store_explicit(&p->cursor, CURSOR(j.gen, 0),
			      memory_order_release);
	atomic_store_explicit(&p->published, j.gen, memory_order_release);
	if (p->sleepers)
		pthread_cond_broadcast(&p->start);
	pthread_mutex_unlock(&p->lock);

	work(p, &j, 0);

	/* only chunks other threads took are left: poll a while, then sleep */
	until = now_ns() + p->spin_ns;
	while (p->spin_ns &&
	       atomic_load_explicit(&p->finished, memory_order_acquire) != n) {
		cpu_relax();
		if (++spins % 64 == 0 && now_ns() > until)
			break;
	}
	pthread_mutex_lock(&p->lock);
	p->caller_waits = 1;
	while (atomic_load_explicit(&p->finished, memory_order_acquire) != n)
		pthread_cond_wait(&p->done, &p->lock);
	p->caller_waits = 0;
	pthread_mutex_unlock(&p->lock);
}
