/* SPDX-License-Identifier: MIT */
/*
 * The fast kdintersect (kd_fast.h). Where the time went before (perf, make
 * bench, docs/performance.md section 1): about half of the traversal's
 * cycles waited for node lines from memory, one ray at a time. So this path
 * keeps LANES rays in flight, gives each one node (or one leaf) per turn
 * and prefetches the node it goes to next before moving to the next ray:
 * the fetches of LANES rays overlap. Each ray's operations are exactly the
 * reference's (kdintersect.c, geometry_impl.h), in the same order; only the
 * ray-only terms of the watertight test (permutation, shear) are computed
 * once per ray instead of once per triangle, which is the same arithmetic
 * on the same operands.
 *
 * Built with -ffp-contract=off and without fast-math like the rest of the
 * core.
 */
#include "kd_fast.h"

#include <math.h>
#include <string.h>

#include "geometry_impl.h"

/* Rays in flight per call; more hide more latency until the lanes' state
 * no longer fits L1 (each lane's stack is about 1 KiB). */
#define LANES 8

struct todo {
	uint32_t node;
	float tmin, tmax;
};

/* A ray and the terms of the triangle test that depend on it alone. */
struct fray {
	float o[3], d[3], inv_dir[3];
	float tmax;
	int kx, ky, kz;
	float sx, sy, sz;
};

struct lane {
	const struct fpg_kd_job *job;
	const struct fpg_hs_node *nodes;
	const struct fpg_hs_tri *tris;
	struct fpg_kd_result *res;
	struct fray r;
	float tmin, tmax;
	uint32_t cur, pos, steps;
	int any;
	struct todo todo[FPG_STACK_DEPTH + 1]; /* + 1: see step() */
};

static int ray_is_finite(const struct inIntersectRay *in)
{
	return isfinite(in->ox) && isfinite(in->oy) && isfinite(in->oz) &&
	       isfinite(in->dx) && isfinite(in->dy) && isfinite(in->dz) &&
	       !isnan(in->rtmax);
}

/* fpgi_triangle_intersect's opening, ray-only terms: the same expressions
 * on the same operands give the same bits once as for every triangle. */
static void prepare_ray(struct fray *r)
{
	float dd[3];
	int i;

	for (i = 0; i < 3; ++i)
		dd[i] = fabsf(r->d[i]);
	r->kz = fpgi_max_dimension(dd[0], dd[1], dd[2]);
	r->kx = r->kz + 1;
	if (r->kx == 3)
		r->kx = 0;
	r->ky = r->kx + 1;
	if (r->ky == 3)
		r->ky = 0;
	r->sx = -r->d[r->kx] / r->d[r->kz];
	r->sy = -r->d[r->ky] / r->d[r->kz];
	r->sz = 1.f / r->d[r->kz];
}

/* fpgi_triangle_intersect with the ray's terms from prepare_ray and the
 * degeneracy test from the scene copy (it depends on the triangle alone,
 * and a degenerate triangle answers no hit whatever the ray). */
static inline int tri_intersect(const struct fpg_hs_tri *tri,
				const struct fray *r, struct fpg_tri_hit *hit)
{
	const int kx = r->kx, ky = r->ky, kz = r->kz;
	float p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z;
	float e0, e1, e2, det, tscaled, invdet, t;
	float maxzt, maxxt, maxyt, maxe, deltaz, deltax, deltay, deltae, deltat;

	if (tri->degenerate)
		return 0;
	p0x = tri->p[0][kx] - r->o[kx];
	p0y = tri->p[0][ky] - r->o[ky];
	p0z = tri->p[0][kz] - r->o[kz];
	p1x = tri->p[1][kx] - r->o[kx];
	p1y = tri->p[1][ky] - r->o[ky];
	p1z = tri->p[1][kz] - r->o[kz];
	p2x = tri->p[2][kx] - r->o[kx];
	p2y = tri->p[2][ky] - r->o[ky];
	p2z = tri->p[2][kz] - r->o[kz];

	p0x += r->sx * p0z;
	p0y += r->sy * p0z;
	p1x += r->sx * p1z;
	p1y += r->sy * p1z;
	p2x += r->sx * p2z;
	p2y += r->sy * p2z;

	e0 = (float)((double)p2y * (double)p1x - (double)p2x * (double)p1y);
	e1 = (float)((double)p0y * (double)p2x - (double)p0x * (double)p2y);
	e2 = (float)((double)p1y * (double)p0x - (double)p1x * (double)p0y);

	if ((e0 < 0 || e1 < 0 || e2 < 0) && (e0 > 0 || e1 > 0 || e2 > 0))
		return 0;
	det = e0 + e1 + e2;
	if (det == 0)
		return 0;

	p0z *= r->sz;
	p1z *= r->sz;
	p2z *= r->sz;
	tscaled = e0 * p0z + e1 * p1z + e2 * p2z;
	if (det < 0 && (tscaled >= 0 || tscaled < r->tmax * det))
		return 0;
	else if (det > 0 && (tscaled <= 0 || tscaled > r->tmax * det))
		return 0;

	invdet = 1 / det;
	hit->b0 = e0 * invdet;
	hit->b1 = e1 * invdet;
	hit->b2 = e2 * invdet;
	t = tscaled * invdet;

	maxzt = fpgi_max_component(fabsf(p0z), fabsf(p1z), fabsf(p2z));
	deltaz = fpgi_gamma3 * maxzt;
	maxxt = fpgi_max_component(fabsf(p0x), fabsf(p1x), fabsf(p2x));
	maxyt = fpgi_max_component(fabsf(p0y), fabsf(p1y), fabsf(p2y));
	deltax = fpgi_gamma5 * (maxxt + maxzt);
	deltay = fpgi_gamma5 * (maxyt + maxzt);
	deltae = 2 * (fpgi_gamma2 * maxxt * maxyt + deltay * maxxt +
		      deltax * maxyt);
	maxe = fpgi_max_component(fabsf(e0), fabsf(e1), fabsf(e2));
	deltat = 3 * (fpgi_gamma3 * maxe * maxzt + deltae * maxzt +
		      deltaz * maxe) * fabsf(invdet);
	if (t <= deltat)
		return 0;
	hit->t = t;
	return 1;
}

/* kdintersect.c's test_triangle over the copy: no range to check. */
static inline int test_tri(struct lane *l, const struct fpg_hs_tri *tri)
{
	struct fpg_tri_hit hit;

	if (!tri_intersect(tri, &l->r, &hit))
		return 0;
	if (isnan(hit.t))
		return 0;
	l->r.tmax = hit.t;
	l->res->hit = 1;
	l->res->t = hit.t;
	l->res->prim = tri->prim;
	l->res->b1 = hit.b1;
	l->res->b2 = hit.b2;
	return 1;
}

static void finish(struct lane *l)
{
	struct fpg_kd_result *res = l->res;

	res->steps = l->steps;
	if (res->error) {
		res->hit = 0;
		res->t = l->job->in->rtmax;
		res->prim = 0;
		res->b1 = res->b2 = 0;
	}
}

/* The reference's checks and box test; 1 if the ray needs a traversal. */
static int start(struct lane *l, const struct fpg_kd_job *job)
{
	const struct inIntersectRay *in = job->in;
	struct fpg_kd_result *res = job->res;
	struct fpg_ray ray;

	l->job = job;
	l->res = res;
	memset(res, 0, sizeof(*res));
	res->t = in->rtmax;
	if (!ray_is_finite(in)) {
		res->error = FPG_RAYERR_BAD_RAY;
		return 0;
	}
	if (in->dx == 0 && in->dy == 0 && in->dz == 0) {
		res->error = FPG_RAYERR_ZERO_DIR;
		return 0;
	}
	ray.o[0] = in->ox; ray.o[1] = in->oy; ray.o[2] = in->oz;
	ray.d[0] = in->dx; ray.d[1] = in->dy; ray.d[2] = in->dz;
	ray.tmax = in->rtmax;
	if (!fpgi_bounds_intersect(job->hs->bmin, job->hs->bmax, &ray,
				   &l->tmin, &l->tmax))
		return 0;
	memcpy(l->r.o, ray.o, sizeof(ray.o));
	memcpy(l->r.d, ray.d, sizeof(ray.d));
	l->r.tmax = ray.tmax;
	l->r.inv_dir[0] = 1 / ray.d[0];
	l->r.inv_dir[1] = 1 / ray.d[1];
	l->r.inv_dir[2] = 1 / ray.d[2];
	prepare_ray(&l->r);
	l->nodes = job->hs->nodes;
	l->tris = job->hs->tris;
	l->any = job->mode == FPG_KD_ANY;
	l->cur = 0;
	l->pos = 0;
	l->steps = 0;
	return 1;
}

/* The leaf branch of the reference loop; 1 if the ray is done. */
static int leaf(struct lane *l, struct fpg_hs_node node)
{
	const uint32_t n = node.bits >> 2;
	const struct fpg_hs_tri *tri = &l->tris[node.w0];
	uint32_t i;

	if (n == 1) {
		++l->steps;
		if (test_tri(l, tri) && l->any)
			return 1;
	} else {
		for (i = 0; i < n; ++i) {
			if (++l->steps > FPG_MAX_STEPS_PER_RAY) {
				l->res->error = FPG_RAYERR_STEPS;
				break;
			}
			if (test_tri(l, &tri[i]) && l->any)
				break;
		}
	}
	if (l->res->error || (l->any && l->res->hit))
		return 1;
	if (l->pos == 0)
		return 1;
	--l->pos;
	l->cur = l->todo[l->pos].node;
	l->tmin = l->todo[l->pos].tmin;
	l->tmax = l->todo[l->pos].tmax;
	return 0;
}

/* One turn: one node of the reference loop; 1 if the ray is done. */
static int step(struct lane *l)
{
	struct fpg_hs_node node;

	if (!l->any && l->r.tmax < l->tmin)
		return 1;
	if (++l->steps > FPG_MAX_STEPS_PER_RAY) {
		l->res->error = FPG_RAYERR_STEPS;
		return 1;
	}
	node = l->nodes[l->cur];
	if ((node.bits & 3u) != FPG_NODE_LEAF) {
		const uint32_t axis = node.bits & 3u;
		const uint32_t below = l->cur + 1, above = node.bits >> 2;
		const float o = l->r.o[axis];
		float split, tplane;
		int below_first, only_first, only_second, both;
		uint32_t first, second;

		memcpy(&split, &node.w0, sizeof(split));
		tplane = (split - o) * l->r.inv_dir[axis];
		below_first = (o < split) || (o == split && l->r.d[axis] <= 0);
		first = below_first ? below : above;
		second = below_first ? above : below;
		/* the reference's three cases (fpgi_inner_step) as selects
		 * rather than branches: which one a ray takes is a coin toss
		 * the branch predictor loses; the stack entry is written
		 * always (todo has a spare entry) and counted only if pushed */
		only_first = tplane > l->tmax || tplane <= 0;
		only_second = !only_first && tplane < l->tmin;
		both = !only_first && !only_second;
		if (both && l->pos == FPG_STACK_DEPTH) {
			l->res->error = FPG_RAYERR_STACK;
			return 1;
		}
		l->todo[l->pos].node = second;
		l->todo[l->pos].tmin = tplane;
		l->todo[l->pos].tmax = l->tmax;
		l->pos += (uint32_t)both;
		l->cur = only_second ? second : first;
		l->tmax = both ? tplane : l->tmax;
	} else if (leaf(l, node)) {
		return 1;
	}
	__builtin_prefetch(&l->nodes[l->cur]);
	return 0;
}

/* Start the next job that needs a traversal in lane l (the others are
 * answered by start() itself); 0 if none is left. */
static int refill(struct lane *l, const struct fpg_kd_job *jobs, size_t n,
		  size_t *next)
{
	while (*next < n)
		if (start(l, &jobs[(*next)++]))
			return 1;
	return 0;
}

void fpg_kd_fast_run(const struct fpg_kd_job *jobs, size_t n)
{
	struct lane lanes[LANES];
	struct lane *active[LANES];
	size_t next = 0;
	unsigned nactive = 0, i;

	while (nactive < LANES && refill(&lanes[nactive], jobs, n, &next)) {
		active[nactive] = &lanes[nactive];
		++nactive;
	}
	while (nactive) {
		for (i = 0; i < nactive;) {
			struct lane *l = active[i];

			if (!step(l)) {
				++i;
				continue;
			}
			finish(l);
			if (refill(l, jobs, n, &next))
				++i;
			else
				active[i] = active[--nactive];
		}
	}
}

const char *fpg_kd_fast_isa(void)
{
	return "generic";
}
