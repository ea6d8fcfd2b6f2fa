/* SPDX-License-Identifier: MIT */
/*
 * A small fixed pool of threads for the card's batches: the card pipelines
 * many rays at once, the model spreads a batch over threads. Work items are
 * independent, so results do not depend on the number of threads.
 */
#ifndef FPGRAY_WORKERS_H
#define FPGRAY_WORKERS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

struct fpg_pool;

/* fn processes items [begin, end) on behalf of worker number `worker`
 * (0 .. threads-1; 0 is the calling thread). */
typedef void (*fpg_pool_fn)(void *ctx, size_t begin, size_t end,
			    unsigned worker);

/* threads >= 1; threads - 1 are started. NULL on failure. */
struct fpg_pool *fpg_pool_new(unsigned threads);
void fpg_pool_free(struct fpg_pool *pool);
unsigned fpg_pool_threads(const struct fpg_pool *pool);

/* Run fn over n items in chunks; returns when all are done. */
void fpg_pool_run(struct fpg_pool *pool, size_t n, size_t chunk,
		  fpg_pool_fn fn, void *ctx);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_WORKERS_H */
