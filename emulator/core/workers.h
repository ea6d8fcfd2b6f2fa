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

/* Run fn over n items in chunks of at most `chunk` (smaller towards the
 * end of the job), taken by whichever thread is free (the caller included); returns when all are done. One caller at a
 * time. Workers that are not running when a job starts do not delay it:
 * the caller waits only for chunks already taken. */
void fpg_pool_run(struct fpg_pool *pool, size_t n, size_t chunk,
		  fpg_pool_fn fn, void *ctx);

/* For the tests: a held worker (1 .. threads-1) takes no new job until it
 * is released, as a thread the system does not schedule; jobs must still
 * finish, on the other threads. */
void fpg_pool_hold(struct fpg_pool *pool, unsigned worker, int hold);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_WORKERS_H */
