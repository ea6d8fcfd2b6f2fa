/* SPDX-License-Identifier: MIT */
/*
 * Making the host-side copy of a scene slot (kd_host_scene.h): one walk
 * over the tree in card RAM that checks it is well formed and writes the
 * compact layout as it goes.
 */
#include "kd_host_scene.h"

#include <stdlib.h>
#include <string.h>

#include "geometry_impl.h"

/* Larger trees are left to the reference path (a copy would cost more
 * memory than it saves time). */
#define HS_MAX_NODES (1u << 29)
#define HS_MAX_TRIS  (1u << 26)

enum { EXT_NODE, EXT_IDX, EXT_VTX };

/* fpg_hsc_prepare compares scene slots with memcmp */
_Static_assert(sizeof(struct fpg_scene) == 60, "fpg_scene has no padding");

/* A node still to copy: its card index, the end of the index range its
 * subtree must stay in, and the copied parent whose above child it is. */
struct pending {
	uint64_t index, end;
	size_t parent; /* SIZE_MAX: none */
};

struct builder {
	const struct fpg_ram *ram;
	const struct fpg_scene *sc;
	struct fpg_host_scene *hs;
	size_t cap_nodes, ntri_refs, nrefs;
	uint64_t max_prim;
	struct pending *stack;
	size_t depth, cap_stack;
};

static void extent(struct fpg_host_scene *hs, int kind, uint64_t line)
{
	if (line < hs->lo[kind])
		hs->lo[kind] = line;
	if (line + 1 > hs->hi[kind])
		hs->hi[kind] = line + 1;
}

static int grow(void **p, size_t *cap, size_t need, size_t size)
{
	size_t cap2 = *cap ? *cap : 256;
	void *q;

	if (need <= *cap)
		return 1;
	while (cap2 < need)
		cap2 *= 2;
	q = realloc(*p, cap2 * size);
	if (!q)
		return 0;
	*p = q;
	*cap = cap2;
	return 1;
}

static int push(struct builder *b, uint64_t index, uint64_t end, size_t parent)
{
	struct pending *p;

	if (!grow((void **)&b->stack, &b->cap_stack, b->depth + 1,
		  sizeof(*b->stack)))
		return 0;
	p = &b->stack[b->depth++];
	p->index = index;
	p->end = end;
	p->parent = parent;
	return 1;
}

/* Check that triangle prim lies in RAM (the walk's first pass). */
static int check_tri(struct builder *b, uint64_t prim)
{
	const uint64_t line = (uint64_t)b->sc->prim_base + 3ull * prim;

	if (line + 2 >= b->ram->nlines)
		return 0;
	if (prim > b->max_prim || b->max_prim == UINT64_MAX)
		b->max_prim = prim;
	extent(b->hs, EXT_VTX, line);
	extent(b->hs, EXT_VTX, line + 2);
	return 1;
}

/* The triangle id the reference tests as the leaf's i-th. */
static uint32_t leaf_prim(const struct builder *b, const struct fpg_node *n,
			  uint32_t i)
{
	const uint64_t j = (uint64_t)n->primidx_offset + i;

	if (n->nprims == 1)
		return n->one_primitive;
	return b->ram->lines[b->sc->primidx_base + j / FPG_PRIMIDX_PER_LINE]
		.w[j % FPG_PRIMIDX_PER_LINE];
}

/* First pass over a leaf: its index lines and triangles lie in RAM. The
 * copy keeps the card's word0 until fill_tris() has the triangles. */
static int check_leaf(struct builder *b, const struct fpg_node *n,
		      struct fpg_hs_node *out)
{
	uint32_t i;

	if (n->nprims >= (1u << 30) ||
	    b->ntri_refs + n->nprims > HS_MAX_TRIS)
		return 0;
	out->w0 = n->word0;
	out->bits = (n->nprims << 2) | FPG_NODE_LEAF;
	b->ntri_refs += n->nprims;
	if (n->nprims > 1)
		b->nrefs += n->nprims;
	for (i = 0; i < n->nprims; ++i) {
		if (n->nprims > 1) {
			const uint64_t j = (uint64_t)n->primidx_offset + i;
			const uint64_t line = b->sc->primidx_base +
					      j / FPG_PRIMIDX_PER_LINE;

			if (line >= b->ram->nlines)
				return 0;
			extent(b->hs, EXT_IDX, line);
		}
		if (!check_tri(b, leaf_prim(b, n, i)))
			return 0;
	}
	return 1;
}

static void copy_tri(struct builder *b, uint32_t prim)
{
	const struct fpg_vertex *v = (const struct fpg_vertex *)
		&b->ram->lines[b->sc->prim_base + 3ull * prim];
	struct fpg_hs_tri *t = &b->hs->tris[prim];
	int j;

	for (j = 0; j < 3; ++j) {
		t->p[j][0] = v[j].x;
		t->p[j][1] = v[j].y;
		t->p[j][2] = v[j].z;
	}
	t->prim = prim;
	t->degenerate = (uint32_t)fpgi_is_degenerate(t->p[0], t->p[1], t->p[2]);
	t->pad = 0;
}

/* Second pass: the triangles by id and the leaves' id lists, in the order
 * the reference tests them, each array allocated once (its size is known
 * now). Ids the tree does not use stay zero and are never read. */
static int fill_tris(struct builder *b)
{
	struct fpg_host_scene *hs = b->hs;
	size_t i, at = 0;

	hs->ntris = b->max_prim == UINT64_MAX ? 0 : (size_t)b->max_prim + 1;
	/* sparse ids (never from the library) would cost more than a copy
	 * saves */
	if (hs->ntris > 2 * b->ntri_refs + 4096)
		return 0;
	hs->tris = calloc(hs->ntris ? hs->ntris : 1, sizeof(*hs->tris));
	hs->refs = malloc((b->nrefs ? b->nrefs : 1) * sizeof(*hs->refs));
	if (!hs->tris || !hs->refs)
		return 0;
	for (i = 0; i < hs->nnodes; ++i) {
		struct fpg_hs_node *out = &hs->nodes[i];
		struct fpg_node n;
		uint32_t k;

		if ((out->bits & 3u) != FPG_NODE_LEAF)
			continue;
		n.word0 = out->w0;
		n.nprims = out->bits >> 2;
		if (n.nprims == 1) {
			copy_tri(b, n.one_primitive); /* w0 stays its id */
			continue;
		}
		out->w0 = (uint32_t)at;
		for (k = 0; k < n.nprims; ++k) {
			const uint32_t prim = leaf_prim(b, &n, k);

			hs->refs[at++] = prim;
			copy_tri(b, prim);
		}
	}
	hs->nrefs = at;
	return 1;
}

static int walk(struct builder *b)
{
	const struct fpg_scene *sc = b->sc;
	struct fpg_host_scene *hs = b->hs;
	const uint64_t nodes_in_ram = b->ram->nlines - sc->node_base;

	if (!push(b, sc->root_node, nodes_in_ram, SIZE_MAX))
		return 0;
	while (b->depth) {
		const struct pending p = b->stack[--b->depth];
		struct fpg_hs_node *out;
		struct fpg_node n;
		size_t me = hs->nnodes;

		if (p.index >= p.end || hs->nnodes >= HS_MAX_NODES ||
		    !grow((void **)&hs->nodes, &b->cap_nodes, me + 1,
			  sizeof(*hs->nodes)))
			return 0;
		if (p.index == sc->root_node) {
			n = sc->root; /* the root comes from CHGSCN */
		} else {
			memcpy(&n, &b->ram->lines[sc->node_base + p.index],
			       sizeof(n));
			extent(hs, EXT_NODE, sc->node_base + p.index);
		}
		hs->nnodes++;
		if (p.parent != SIZE_MAX)
			hs->nodes[p.parent].bits |= (uint32_t)me << 2;
		out = &hs->nodes[me];
		if ((n.flags & 3u) == FPG_NODE_LEAF) {
			if (!check_leaf(b, &n, out))
				return 0;
			continue;
		}
		/* nested: [index + 1, above) below, [above, end) above */
		if (!((uint64_t)n.above_child > p.index + 1 &&
		      (uint64_t)n.above_child < p.end))
			return 0;
		out->w0 = n.word0;
		out->bits = n.flags & 3u; /* the above child is patched in */
		/* the below child is copied next, so it lands at me + 1 */
		if (!push(b, n.above_child, p.end, me) ||
		    !push(b, p.index + 1, n.above_child, SIZE_MAX))
			return 0;
	}
	return 1;
}

struct fpg_host_scene *fpg_hs_build(const struct fpg_ram *ram,
				    const struct fpg_scene *sc)
{
	struct builder b;
	struct fpg_host_scene *hs;
	int ok, k;

	if (!sc->valid || sc->node_base >= ram->nlines)
		return NULL;
	hs = calloc(1, sizeof(*hs));
	if (!hs)
		return NULL;
	for (k = 0; k < 3; ++k) {
		hs->lo[k] = UINT64_MAX;
		hs->hi[k] = 0;
		hs->bmin[k] = sc->bmin[k];
		hs->bmax[k] = sc->bmax[k];
	}
	memset(&b, 0, sizeof(b));
	b.ram = ram;
	b.sc = sc;
	b.hs = hs;
	b.max_prim = UINT64_MAX;
	ok = walk(&b) && fill_tris(&b);
	free(b.stack);
	/* nodes >= 2^30 cannot be named by bits >> 2 */
	if (!ok || hs->nnodes >= (1u << 30)) {
		fpg_hs_free(hs);
		return NULL;
	}
	return hs;
}

void fpg_hs_free(struct fpg_host_scene *hs)
{
	if (!hs)
		return;
	free(hs->nodes);
	free(hs->tris);
	free(hs->refs);
	free(hs);
}

int fpg_hs_overlaps(const struct fpg_host_scene *hs, uint64_t lo, uint64_t hi)
{
	int k;

	for (k = 0; k < 3; ++k)
		if (lo < hs->hi[k] && hs->lo[k] < hi)
			return 1;
	return 0;
}

void fpg_hsc_init(struct fpg_hs_cache *c)
{
	memset(c, 0, sizeof(*c));
	c->dirty_lo = UINT64_MAX;
}

void fpg_hsc_drop_slot(struct fpg_hs_cache *c, unsigned slot)
{
	fpg_hs_free(c->slot[slot]);
	c->slot[slot] = NULL;
	c->tried[slot] = 0;
}

void fpg_hsc_clear(struct fpg_hs_cache *c)
{
	unsigned i;

	for (i = 0; i < FPG_SCENE_SLOTS; ++i)
		fpg_hsc_drop_slot(c, i);
	c->dirty_lo = UINT64_MAX;
	c->dirty_hi = 0;
}

void fpg_hsc_prepare(struct fpg_hs_cache *c, const struct fpg_ram *ram,
		     const struct fpg_scene *scenes, uint32_t slot_mask)
{
	unsigned i;

	if (c->dirty_lo < c->dirty_hi) {
		for (i = 0; i < FPG_SCENE_SLOTS; ++i) {
			/* a scene found not well formed may be whole now */
			if (c->tried[i] && (!c->slot[i] ||
					    fpg_hs_overlaps(c->slot[i],
							    c->dirty_lo,
							    c->dirty_hi)))
				fpg_hsc_drop_slot(c, i);
		}
		c->dirty_lo = UINT64_MAX;
		c->dirty_hi = 0;
	}
	for (i = 0; i < FPG_SCENE_SLOTS; ++i) {
		if (!(slot_mask & (1u << i)))
			continue;
		/* a CHGSCN since (struct fpg_scene has no padding) */
		if (c->tried[i] && memcmp(&c->built_for[i], &scenes[i],
					  sizeof(scenes[i])))
			fpg_hsc_drop_slot(c, i);
		if (c->tried[i])
			continue;
		c->slot[i] = fpg_hs_build(ram, &scenes[i]);
		c->built_for[i] = scenes[i];
		c->tried[i] = 1;
	}
}
