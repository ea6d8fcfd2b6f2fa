/* SPDX-License-Identifier: MIT */
#include "workers.h"

#include <pthread.h>
#include <stdlib.h>

struct fpg_pool {
	unsigned threads;
	pthread_t *tid;
	pthread_mutex_t lock;
	pthread_cond_t start;  /* a new job, or shutdown */
	pthread_cond_t done;   /* a worker finished its share */
	unsigned generation;   /* bumped for every job */
	unsigned busy;         /* workers still in the current job */
	int shutdown;
	/* the current job */
	fpg_pool_fn fn;
	void *ctx;
	size_t n, chunk, next;
};

struct worker_arg {
	struct fpg_pool *pool;
	unsigned index;
};

/* Take chunks until none are left. Called with the lock held. */
static void drain(struct fpg_pool *p, unsigned worker)
{
	while (p->next < p->n) {
		size_t begin = p->next;
		size_t end = begin + p->chunk;

		if (end > p->n)
			end = p->n;
		p->next = end;
		pthread_mutex_unlock(&p->lock);
		p->fn(p->ctx, begin, end, worker);
		pthread_mutex_lock(&p->lock);
	}
}

static void *worker_main(void *arg)
{
	struct worker_arg wa = *(struct worker_arg *)arg;
	struct fpg_pool *p = wa.pool;
	unsigned seen = 0;

	free(arg);
	pthread_mutex_lock(&p->lock);
	for (;;) {
		while (!p->shutdown && p->generation == seen)
			pthread_cond_wait(&p->start, &p->lock);
		if (p->shutdown)
			break;
		seen = p->generation;
		drain(p, wa.index);
		if (--p->busy == 0)
			pthread_cond_signal(&p->done);
	}
	pthread_mutex_unlock(&p->lock);
	return NULL;
}

struct fpg_pool *fpg_pool_new(unsigned threads)
{
	struct fpg_pool *p;
	unsigned i;

	if (threads < 1)
		threads = 1;
	p = calloc(1, sizeof(*p));
	if (!p)
		return NULL;
	p->threads = threads;
	pthread_mutex_init(&p->lock, NULL);
	pthread_cond_init(&p->start, NULL);
	pthread_cond_init(&p->done, NULL);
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
	free(p);
	return NULL;
}

void fpg_pool_free(struct fpg_pool *p)
{
	unsigned i;

	if (!p)
		return;
	pthread_mutex_lock(&p->lock);
	p->shutdown = 1;
	pthread_cond_broadcast(&p->start);
	pthread_mutex_unlock(&p->lock);
	for (i = 1; i < p->threads; ++i)
		pthread_join(p->tid[i - 1], NULL);
	pthread_cond_destroy(&p->start);
	pthread_cond_destroy(&p->done);
	pthread_mutex_destroy(&p->lock);
	free(p->tid);
	free(p);
}

unsigned fpg_pool_threads(const struct fpg_pool *p)
{
	return p->threads;
}

void fpg_pool_run(struct fpg_pool *p, size_t n, size_t chunk, fpg_pool_fn fn,
		  void *ctx)
{
	if (n == 0)
		return;
	if (chunk == 0)
		chunk = 1;
	/* small jobs are not worth waking anybody */
	if (p->threads == 1 || n <= chunk) {
		fn(ctx, 0, n, 0);
		return;
	}
	pthread_mutex_lock(&p->lock);
	p->fn = fn;
	p->ctx = ctx;
	p->n = n;
	p->chunk = chunk;
	p->next = 0;
	p->busy = p->threads - 1;
	p->generation++;
	pthread_cond_broadcast(&p->start);
	drain(p, 0);
	while (p->busy)
		pthread_cond_wait(&p->done, &p->lock);
	pthread_mutex_unlock(&p->lock);
}
