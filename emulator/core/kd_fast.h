/* SPDX-License-Identifier: MIT */
/*
 * The fast kdintersect: the reference traversal of kdintersect.c over the
 * host-side copy of a scene (kd_host_scene.h), several rays in flight at
 * once so that one ray's node fetch overlaps another's arithmetic, the
 * ray's share of the triangle test hoisted out of the per-triangle loop.
 * Every result (hit, t, prim, b1, b2, error, steps) is the reference's bit
 * for bit: the arithmetic is the same operations in the same order, only
 * where the data lives and when each ray runs differ. The reference stays
 * the oracle (tests/core/test_kd_fast.cpp) and the path the cycle model
 * traces.
 */
#ifndef FPGRAY_KD_FAST_H
#define FPGRAY_KD_FAST_H

#include <stddef.h>

#include "kd_host_scene.h"
#include "kdintersect.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One ray for the fast path: its scene copy (not NULL), mode and result. */
struct fpg_kd_job {
	const struct fpg_host_scene *hs;
	const struct inIntersectRay *in;
	struct fpg_kd_result *res;
	enum fpg_kd_mode mode;
};

/* Answer jobs[0..n); the same as fpg_kd_intersect() on each ray over the
 * RAM and slot the copies were made from. */
void fpg_kd_fast_run(const struct fpg_kd_job *jobs, size_t n);

/* The kernel fpg_kd_fast_run uses on this CPU ("avx2", "sse4.1" or
 * "generic"): chosen once at run time. */
const char *fpg_kd_fast_isa(void);

/* fpg_kd_fast_run with the kernel of one instruction set ("avx2",
 * "sse4.1", "generic"), for tests and benchmarks; -1 if this CPU lacks it. */
int fpg_kd_fast_run_isa(const char *isa, const struct fpg_kd_job *jobs,
			size_t n);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_KD_FAST_H */
