/* SPDX-License-Identifier: MIT */
/*
 * The traversal of pbrt-v3 KdTreeAccel::Intersect / IntersectP over the
 * card-RAM layout of include/fpgray/hw.h.
 *
 * Inside kdintersect the nearest primitive is tracked as id + 1 so that 0
 * means "no hit", as on the card (thesis 4.7.3); the result carries the
 * 0-based id again.
 */
#include "kdintersect.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geometry_impl.h"

struct todo {
	uint32_t node;
	float tmin, tmax;
};

int fpg_ram_vertex(const struct fpg_ram *ram, uint64_t line, float v[3])
{
	const struct fpg_vertex *p;

	if (line >= ram->nlines)
		return 0;
	p = (const struct fpg_vertex *)&ram->lines[line];
	v[0] = p->x;
	v[1] = p->y;
	v[2] = p->z;
	return 1;
}

static int fetch_node(const struct fpg_ram *ram, const struct fpg_scene *sc,
		      uint32_t index, struct fpg_node *node)
{
	uint64_t line = (uint64_t)sc->node_base + index;

	if (index == sc->root_node) {
		*node = sc->root;
		return 1;
	}
	if (line >= ram->nlines)
		return 0;
	memcpy(node, &ram->lines[line], sizeof(*node));
	return 1;
}

static int ray_is_finite(const struct inIntersectRay *in)
{
	return isfinite(in->ox) && isfinite(in->oy) && isfinite(in->oz) &&
	       isfinite(in->dx) && isfinite(in->dy) && isfinite(in->dz) &&
	       !isnan(in->rtmax);
}

/* Test one triangle; updates ray->tmax and the result on a nearer hit. */
static int test_triangle(const struct fpg_ram *ram,
			 const struct fpg_scene *sc, uint32_t prim,
			 struct fpg_ray *ray, struct fpg_kd_result *res)
{
	uint64_t line = (uint64_t)sc->prim_base + 3ull * prim;
	float p0[3], p1[3], p2[3];
	struct fpg_tri_hit hit;

	if (!fpg_ram_vertex(ram, line, p0) ||
	    !fpg_ram_vertex(ram, line + 1, p1) ||
	    !fpg_ram_vertex(ram, line + 2, p2)) {
		res->error = FPG_RAYERR_PRIM_RANGE;
		return 0;
	}
	if (!fpgi_triangle_intersect(p0, p1, p2, ray, &hit))
		return 0;
	/* non-finite vertices in card RAM (a compiled scene has none) can
	 * make pbrt's arithmetic answer t = NaN: that is no hit (fuzz_card) */
	if (isnan(hit.t))
		return 0;
	/* GeometricPrimitive::Intersect sets ray.tMax to the hit */
	ray->tmax = hit.t;
	res->hit = 1;
	res->t = hit.t;
	res->prim = prim;
	res->b1 = hit.b1;
	res->b2 = hit.b2;
	return 1;
}

/* The trace hook: a no-op (removed by the compiler) on the untimed path,
 * where tr is the constant NULL. */
static void trace_op(struct fpg_kd_trace *tr, unsigned kind, uint32_t count,
		     uint32_t index)
{
	struct fpg_kd_op *op;

	if (tr->n == tr->cap) {
		size_t cap = tr->cap ? 2 * tr->cap : 64;
		struct fpg_kd_op *ops;

		if (tr->oom)
			return;
		ops = realloc(tr->ops, cap * sizeof(*ops));
		if (!ops) {
			tr->oom = 1;
			return;
		}
		tr->ops = ops;
		tr->cap = cap;
	}
	op = &tr->ops[tr->n++];
	op->kind = (uint8_t)kind;
	op->rsvd = 0;
	op->count = (uint16_t)(count > 0xffffu ? 0xffffu : count);
	op->index = index;
}

#define TRACE(kind, count, index) \
	do { if (tr) trace_op(tr, kind, count, index); } while (0)

void fpg_kd_trace_free(struct fpg_kd_trace *trace)
{
	free(trace->ops);
	memset(trace, 0, sizeof(*trace));
}

static inline __attribute__((always_inline)) void
kd_intersect(const struct fpg_ram *ram, const struct fpg_scene *sc,
	     const struct inIntersectRay *in, enum fpg_kd_mode mode,
	     struct fpg_kd_result *res, struct fpg_kd_trace *tr)
{
	struct todo todo[FPG_STACK_DEPTH];
	struct fpg_ray ray;
	struct fpg_node node;
	float inv_dir[3], tmin, tmax;
	uint32_t cur, pos = 0, steps = 0;

	memset(res, 0, sizeof(*res));
	res->t = in->rtmax;

	if (!sc || !sc->valid) {
		res->error = FPG_RAYERR_NO_SCENE;
		return;
	}
	if (!ray_is_finite(in)) {
		res->error = FPG_RAYERR_BAD_RAY;
		return;
	}
	if (in->dx == 0 && in->dy == 0 && in->dz == 0) {
		res->error = FPG_RAYERR_ZERO_DIR;
		return;
	}

	ray.o[0] = in->ox; ray.o[1] = in->oy; ray.o[2] = in->oz;
	ray.d[0] = in->dx; ray.d[1] = in->dy; ray.d[2] = in->dz;
	ray.tmax = in->rtmax;

	if (!fpgi_bounds_intersect(sc->bmin, sc->bmax, &ray, &tmin, &tmax))
		return;

	inv_dir[0] = 1 / ray.d[0];
	inv_dir[1] = 1 / ray.d[1];
	inv_dir[2] = 1 / ray.d[2];

	cur = sc->root_node;
	for (;;) {
		if (mode == FPG_KD_NEAREST && ray.tmax < tmin)
			break;
		if (++steps > FPG_MAX_STEPS_PER_RAY) {
			res->error = FPG_RAYERR_STEPS;
			break;
		}
		if (!fetch_node(ram, sc, cur, &node)) {
			res->error = FPG_RAYERR_NODE_RANGE;
			break;
		}
		if ((node.flags & 3u) != FPG_NODE_LEAF) {
			struct fpg_trav_step st;

			TRACE(FPG_KDOP_INNER, 0, cur);
			fpgi_inner_step(&ray, inv_dir, node.flags & 3u,
				       node.split, cur + 1, node.above_child,
				       tmin, tmax, &st);
			if (st.pushed) {
				if (pos == FPG_STACK_DEPTH) {
					res->error = FPG_RAYERR_STACK;
					break;
				}
				todo[pos].node = st.push;
				todo[pos].tmin = st.push_tmin;
				todo[pos].tmax = st.push_tmax;
				++pos;
			}
			cur = st.next;
			tmin = st.next_tmin;
			tmax = st.next_tmax;
			continue;
		}

		/* leaf */
		TRACE(FPG_KDOP_LEAF, node.nprims, cur);
		if (node.nprims == 1) {
			++steps;
			TRACE(FPG_KDOP_TRI, 1, node.one_primitive);
			if (test_triangle(ram, sc, node.one_primitive, &ray,
					  res) && mode == FPG_KD_ANY)
				break;
		} else {
			uint32_t i;

			for (i = 0; i < node.nprims; ++i) {
				uint64_t j = (uint64_t)node.primidx_offset + i;
				uint64_t line = sc->primidx_base +
						j / FPG_PRIMIDX_PER_LINE;
				uint32_t prim;

				if (++steps > FPG_MAX_STEPS_PER_RAY) {
					res->error = FPG_RAYERR_STEPS;
					break;
				}
				if (line >= ram->nlines) {
					res->error = FPG_RAYERR_INDEX_RANGE;
					break;
				}
				prim = ram->lines[line].w[j % FPG_PRIMIDX_PER_LINE];
				if (tr && (i == 0 ||
					   j % FPG_PRIMIDX_PER_LINE == 0)) {
					uint32_t left = FPG_PRIMIDX_PER_LINE -
						(uint32_t)(j % FPG_PRIMIDX_PER_LINE);

					if (left > node.nprims - i)
						left = node.nprims - i;
					TRACE(FPG_KDOP_IDX, left,
					      (uint32_t)(line - sc->primidx_base));
				}
				TRACE(FPG_KDOP_TRI, 1, prim);
				if (test_triangle(ram, sc, prim, &ray, res) &&
				    mode == FPG_KD_ANY)
					break;
				if (res->error)
					break;
			}
		}
		if (res->error || (mode == FPG_KD_ANY && res->hit))
			break;
		if (pos == 0)
			break;
		--pos;
		cur = todo[pos].node;
		tmin = todo[pos].tmin;
		tmax = todo[pos].tmax;
		/* pbrt ends here if the ray's hit is nearer than the node: the
		 * card's kdcompare/kdleaf finish the ray instead of fetching */
		if (!(mode == FPG_KD_NEAREST && ray.tmax < tmin))
			TRACE(FPG_KDOP_POP, 0, cur);
	}

	res->steps = steps;
	if (res->error) {
		/* an aborted ray reports no hit: its result is not trustworthy */
		res->hit = 0;
		res->t = in->rtmax;
		res->prim = 0;
		res->b1 = res->b2 = 0;
	}
}

void fpg_scene_from_chgscn(struct fpg_scene *sc, const struct fpg_chgscn *u)
{
	memset(sc, 0, sizeof(*sc));
	memcpy(sc->bmin, u->world_min, sizeof(sc->bmin));
	memcpy(sc->bmax, u->world_max, sizeof(sc->bmax));
	sc->root_node = u->root_node;
	sc->root.word0 = u->root_word0;
	sc->root.flags = u->root_flags;
	sc->root.word2 = u->root_word2;
	sc->node_base = u->node_base;
	sc->prim_base = u->prim_base;
	sc->primidx_base = u->primidx_base;
	sc->valid = 1;
}

void fpg_kd_intersect(const struct fpg_ram *ram, const struct fpg_scene *sc,
		      const struct inIntersectRay *in, enum fpg_kd_mode mode,
		      struct fpg_kd_result *res)
{
	kd_intersect(ram, sc, in, mode, res, NULL);
}

void fpg_kd_intersect_traced(const struct fpg_ram *ram,
			     const struct fpg_scene *sc,
			     const struct inIntersectRay *in,
			     enum fpg_kd_mode mode, struct fpg_kd_result *res,
			     struct fpg_kd_trace *trace)
{
	trace->n = 0;
	trace->oom = 0;
	kd_intersect(ram, sc, in, mode, res, trace);
}
