/* SPDX-License-Identifier: MIT */
/*
 * kdintersect (thesis 4.2, 4.3, 4.7.3): one ray against the k-d tree of a
 * scene slot in card RAM. Pure function of (RAM, slot, ray); safe for any
 * RAM content: every fetch is bounds-checked, the stack has the card's 85
 * entries, and the number of steps per ray is bounded.
 */
#ifndef FPGRAY_KDINTERSECT_H
#define FPGRAY_KDINTERSECT_H

#include <stddef.h>
#include <stdint.h>

#include "fpgray/hw.h"

#ifdef __cplusplus
extern "C" {
#endif

struct fpg_ram {
	const struct fpg_block *lines;
	uint64_t nlines;
};

/* A scene slot as set by CHGSCN. */
struct fpg_scene {
	int valid;
	float bmin[3], bmax[3];
	uint32_t root_node;
	struct fpg_node root; /* the root as given by CHGSCN, not fetched */
	uint32_t node_base, prim_base, primidx_base;
};

/* The slot a CHGSCN sets: its bounds, root and bases, valid. It checks
 * nothing (the card validates the CHGSCN before, tests set their own). */
void fpg_scene_from_chgscn(struct fpg_scene *sc, const struct fpg_chgscn *u);

enum fpg_kd_mode {
	FPG_KD_NEAREST = 0,  /* KdINT, KdINTB */
	FPG_KD_ANY = 1,      /* KdOCC: pbrt's IntersectP */
};

struct fpg_kd_result {
	int hit;
	float t;            /* hit distance, or the ray's tmax on a miss */
	uint32_t prim;      /* 0-based triangle id, valid if hit */
	float b1, b2;       /* barycentrics of vertices 1 and 2 */
	uint32_t error;     /* FPG_RAYERR_* */
	uint32_t steps;     /* node visits + triangle tests (statistics) */
};

void fpg_kd_intersect(const struct fpg_ram *ram, const struct fpg_scene *sc,
		      const struct inIntersectRay *in, enum fpg_kd_mode mode,
		      struct fpg_kd_result *res);

/*
 * The operation trace of one ray, for the cycle model (emulator/core/
 * timing_*.c): the node visits, primitive-index pages and triangle tests of
 * the functional traversal, in order. The trace never changes a result.
 */
enum fpg_kd_op_kind {
	FPG_KDOP_INNER = 1, /* an inner node traversed (kdinnernode) */
	FPG_KDOP_LEAF = 2,  /* a leaf reached (kdleaf); count = nPrims */
	FPG_KDOP_IDX = 3,   /* a primitive-index page read; count = its indices used */
	FPG_KDOP_TRI = 4,   /* a triangle tested (kdprimitivefetcher + kdintersecttri) */
	FPG_KDOP_POP = 5,   /* a node taken from the stack for the next visit */
};

struct fpg_kd_op {
	uint8_t kind;       /* enum fpg_kd_op_kind */
	uint8_t rsvd;
	uint16_t count;     /* LEAF: nPrims (saturated), IDX: indices of the page used */
	uint32_t index;     /* node index, page line (from primidx_base) or triangle */
};

/* A growable op list; ops[0..n) valid. oom set if it could not grow (the
 * trace is then cut short, the result is still exact). */
struct fpg_kd_trace {
	struct fpg_kd_op *ops;
	size_t n, cap;
	int oom;
};

/* fpg_kd_intersect that also appends the ray's operations to *trace (which
 * it empties first). Same result, bit for bit. */
void fpg_kd_intersect_traced(const struct fpg_ram *ram,
			     const struct fpg_scene *sc,
			     const struct inIntersectRay *in,
			     enum fpg_kd_mode mode, struct fpg_kd_result *res,
			     struct fpg_kd_trace *trace);
void fpg_kd_trace_free(struct fpg_kd_trace *trace);

/* Fetch one vertex line as floats; 0 if out of range. */
int fpg_ram_vertex(const struct fpg_ram *ram, uint64_t line, float v[3]);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_KDINTERSECT_H */
