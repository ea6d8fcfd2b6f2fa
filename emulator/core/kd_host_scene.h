/* SPDX-License-Identifier: MIT */
/*
 * A host-side copy of one scene slot, laid out for the CPU rather than for
 * the card: 8-byte nodes (half the card's 16-byte line), a leaf's triangle
 * ids side by side (4 bytes each instead of a quarter line), each triangle
 * once with its degeneracy test done. The card RAM image
 * stays as hw.h says; this copy only serves kd_fast.c, and only for a tree
 * that is proven well formed when the copy is made, so the fast traversal
 * needs no range checks and answers every ray bit for bit as the reference
 * kdintersect.c does on the same RAM.
 *
 * Well formed means: the tree reachable from the root is laid out in
 * pre-order with nested index ranges (below child = index + 1, above child
 * beyond the below subtree and inside the parent's range), so no node is
 * reachable twice and none is the root again; every node, primitive-index
 * line and vertex line it reads lies in card RAM. Anything else (a fuzzed
 * or half-loaded RAM) gets no copy and is answered by the reference path,
 * with the reference path's error codes.
 */
#ifndef FPGRAY_KD_HOST_SCENE_H
#define FPGRAY_KD_HOST_SCENE_H

#include <stddef.h>
#include <stdint.h>

#include "kdintersect.h"

#ifdef __cplusplus
extern "C" {
#endif

/* bits & 3: the split axis (0..2) or FPG_NODE_LEAF; bits >> 2: the above
 * child (inner) or the number of triangles (leaf). w0: the split's float
 * bits (inner); for a leaf of one triangle its id, else where the leaf's
 * ids start in fpg_host_scene.refs (as the card's word0 does). */
struct fpg_hs_node {
	uint32_t w0;
	uint32_t bits;
};

/* One triangle, at its 0-based id in fpg_host_scene.tris: its vertices as
 * in card RAM. */
struct fpg_hs_tri {
	float p[3][3];
	uint32_t prim;
	uint32_t degenerate; /* fpgi_is_degenerate(p): never a hit */
	uint32_t pad;
};

struct fpg_host_scene {
	struct fpg_hs_node *nodes; /* nodes[0] is the root */
	struct fpg_hs_tri *tris;   /* by triangle id, those the tree uses */
	uint32_t *refs;            /* the ids of the leaves of 2+ triangles */
	size_t nnodes, ntris, nrefs;
	float bmin[3], bmax[3];
	/* the card RAM lines the copy was made from: [lo, hi) per kind */
	uint64_t lo[3], hi[3];
};

/* The copy of slot sc over ram, or NULL if the tree is not well formed or
 * memory is short (then the reference path answers). */
struct fpg_host_scene *fpg_hs_build(const struct fpg_ram *ram,
				    const struct fpg_scene *sc);
void fpg_hs_free(struct fpg_host_scene *hs);

/* Whether a write to card RAM lines [lo, hi) can change the copy. */
int fpg_hs_overlaps(const struct fpg_host_scene *hs, uint64_t lo,
		    uint64_t hi);

/*
 * The card's set of copies, one per scene slot, made on demand before a
 * batch and dropped when a CHGSCN changes the slot (one that sets the same
 * parameters again keeps it), a LOAD writes lines it was made from, or a
 * reset empties the card.
 */
struct fpg_hs_cache {
	struct fpg_host_scene *slot[FPG_SCENE_SLOTS];
	uint8_t tried[FPG_SCENE_SLOTS]; /* built, or found not well formed */
	struct fpg_scene built_for[FPG_SCENE_SLOTS]; /* the slot it was tried on */
	uint64_t dirty_lo, dirty_hi;    /* RAM lines written since */
};

void fpg_hsc_init(struct fpg_hs_cache *c);
void fpg_hsc_clear(struct fpg_hs_cache *c);
void fpg_hsc_drop_slot(struct fpg_hs_cache *c, unsigned slot);
static inline void fpg_hsc_ram_written(struct fpg_hs_cache *c, uint64_t line)
{
	if (line < c->dirty_lo)
		c->dirty_lo = line;
	if (line + 1 > c->dirty_hi)
		c->dirty_hi = line + 1;
}
/* Drop what the RAM writes made stale, then make the copies of the slots
 * in slot_mask that are missing. Single-threaded: call before a batch. */
void fpg_hsc_prepare(struct fpg_hs_cache *c, const struct fpg_ram *ram,
		     const struct fpg_scene *scenes, uint32_t slot_mask);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_KD_HOST_SCENE_H */
