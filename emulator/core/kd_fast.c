/* SPDX-License-Identifier: MIT */
/*
 * The fast kdintersect (kd_fast.h). Each ray's operations are exactly the
 * reference's (kdintersect.c, geometry_impl.h), in the same order; what
 * changed is where the data lives and how the choices are made:
 *  - the scene copy (kd_host_scene.h): 8-byte nodes, each leaf's triangle
 *    ids side by side, no range checks (the copy is proven well formed);
 *  - the inner-node step's three cases are selects, not branches (which
 *    case a ray takes is a coin toss the branch predictor loses);
 *  - the ray-only terms of the watertight test (permutation, shear) are
 *    computed once per ray instead of once per triangle: the same
 *    expressions on the same operands, the same bits;
 *  - a leaf's triangles are tested four at a time in SIMD lanes (SSE4.1 or
 *    AVX2, chosen at run time), each lane doing the scalar operations; the
 *    tmax test and the hit are then taken in order, as the loop does.
 * Tried and dropped (docs/performance.md): several rays in flight with a
 * prefetch of each one's next node was slower on this machine's (Zen 5)
 * caches than one ray at a time.
 *
 * Built with -ffp-contract=off and without fast-math like the rest of the
 * core.
 */
#include "kd_fast.h"

#include <math.h>
#include <pthread.h>
#include <string.h>

#include "geometry_impl.h"

/* Everything below the three entry points is inlined into each of them,
 * so each is compiled for its own instruction set (see the end). */
#define KD_INLINE static inline __attribute__((always_inline))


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

/* A ray in traversal. */
struct lane {
	const struct fpg_kd_job *job;
	const struct fpg_hs_node *nodes;
	const struct fpg_hs_tri *tris;
	const uint32_t *refs;
	struct fpg_kd_result *res; /* &out while traversing, job's after */
	struct fpg_kd_result out;
	struct fray r;
	float tmin, tmax;
	uint32_t cur, pos, steps;
	int any;
	struct todo todo[FPG_STACK_DEPTH + 1]; /* + 1: see step() */
};

KD_INLINE int ray_is_finite(const struct inIntersectRay *in)
{
	return isfinite(in->ox) && isfinite(in->oy) && isfinite(in->oz) &&
	       isfinite(in->dx) && isfinite(in->dy) && isfinite(in->dz) &&
	       !isnan(in->rtmax);
}

/* fpgi_triangle_intersect's opening, ray-only terms: the same expressions
 * on the same operands give the same bits once as for every triangle. */
KD_INLINE void prepare_ray(struct fray *r)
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
KD_INLINE int tri_intersect(const struct fpg_hs_tri *tri,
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
KD_INLINE int test_tri(struct lane *l, const struct fpg_hs_tri *tri)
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

/*
 * Four triangles at once: the part of tri_intersect that does not depend
 * on the ray's tmax, in four lanes doing exactly the scalar operations
 * (GCC vector types: one IEEE operation per lane, no contraction; SSE4.1
 * or AVX2 registers in the copies compiled for them). The tmax test and
 * the hit itself stay scalar and in order in leaf(), since a hit lowers
 * tmax for the triangles after it.
 */
typedef float v4f __attribute__((vector_size(16)));
typedef int32_t v4i __attribute__((vector_size(16)));
typedef double v4d __attribute__((vector_size(32)));

struct tri4 {
	v4i ok;          /* every test but the tmax one passed */
	v4f det, tscaled, b1, b2, t;
};

KD_INLINE v4f v4_abs(v4f x)
{
	return (v4f)((v4i)x & 0x7fffffff);
}

/* fpgi_maxf lane by lane: (a < b) ? b : a */
KD_INLINE v4f v4_max(v4f a, v4f b)
{
	const v4i m = a < b;

	return (v4f)(((v4i)b & m) | ((v4i)a & ~m));
}

KD_INLINE v4f v4_max3(v4f x, v4f y, v4f z)
{
	return v4_max(x, v4_max(y, z));
}

/* The triangles ids[0..m) of tris; lanes past m repeat the first (their
 * answers are not used). */
KD_INLINE void tri4_test(const struct fpg_hs_tri *tris, const uint32_t *ids,
			 unsigned m, const struct fray *r, struct tri4 *o)
{
	const struct fpg_hs_tri *tri = &tris[ids[0]];
	const struct fpg_hs_tri *t1 = &tris[ids[m > 1 ? 1 : 0]];
	const struct fpg_hs_tri *t2 = &tris[ids[m > 2 ? 2 : 0]];
	const struct fpg_hs_tri *t3 = &tris[ids[m > 3 ? 3 : 0]];
	const int kx = r->kx, ky = r->ky, kz = r->kz;
	const v4f zero = { 0, 0, 0, 0 };
	v4f p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z;
	v4f e0, e1, e2, det, tscaled, invdet;
	v4f maxzt, maxxt, maxyt, maxe, deltaz, deltax, deltay, deltae, deltat;
	v4i ok;

#define LANES4(v, k) \
	((v4f){ tri->p[v][k], t1->p[v][k], t2->p[v][k], t3->p[v][k] } - r->o[k])
	p0x = LANES4(0, kx);
	p0y = LANES4(0, ky);
	p0z = LANES4(0, kz);
	p1x = LANES4(1, kx);
	p1y = LANES4(1, ky);
	p1z = LANES4(1, kz);
	p2x = LANES4(2, kx);
	p2y = LANES4(2, ky);
	p2z = LANES4(2, kz);
#undef LANES4
	ok = (v4i){ (int32_t)tri->degenerate, (int32_t)t1->degenerate,
		    (int32_t)t2->degenerate, (int32_t)t3->degenerate } == 0;

	p0x += r->sx * p0z;
	p0y += r->sy * p0z;
	p1x += r->sx * p1z;
	p1y += r->sy * p1z;
	p2x += r->sx * p2z;
	p2y += r->sy * p2z;

	{
		const v4d d0x = __builtin_convertvector(p0x, v4d);
		const v4d d0y = __builtin_convertvector(p0y, v4d);
		const v4d d1x = __builtin_convertvector(p1x, v4d);
		const v4d d1y = __builtin_convertvector(p1y, v4d);
		const v4d d2x = __builtin_convertvector(p2x, v4d);
		const v4d d2y = __builtin_convertvector(p2y, v4d);

		e0 = __builtin_convertvector(d2y * d1x - d2x * d1y, v4f);
		e1 = __builtin_convertvector(d0y * d2x - d0x * d2y, v4f);
		e2 = __builtin_convertvector(d1y * d0x - d1x * d0y, v4f);
	}
	ok &= ~(((e0 < zero) | (e1 < zero) | (e2 < zero)) &
		((e0 > zero) | (e1 > zero) | (e2 > zero)));
	det = e0 + e1 + e2;
	ok &= ~(det == zero);

	p0z *= r->sz;
	p1z *= r->sz;
	p2z *= r->sz;
	tscaled = e0 * p0z + e1 * p1z + e2 * p2z;
	ok &= ~((det < zero) & (tscaled >= zero));
	ok &= ~((det > zero) & (tscaled <= zero));

	invdet = 1 / det;
	o->b1 = e1 * invdet;
	o->b2 = e2 * invdet;
	o->t = tscaled * invdet;

	maxzt = v4_max3(v4_abs(p0z), v4_abs(p1z), v4_abs(p2z));
	deltaz = fpgi_gamma3 * maxzt;
	maxxt = v4_max3(v4_abs(p0x), v4_abs(p1x), v4_abs(p2x));
	maxyt = v4_max3(v4_abs(p0y), v4_abs(p1y), v4_abs(p2y));
	deltax = fpgi_gamma5 * (maxxt + maxzt);
	deltay = fpgi_gamma5 * (maxyt + maxzt);
	deltae = 2 * (fpgi_gamma2 * maxxt * maxyt + deltay * maxxt +
		      deltax * maxyt);
	maxe = v4_max3(v4_abs(e0), v4_abs(e1), v4_abs(e2));
	deltat = 3 * (fpgi_gamma3 * maxe * maxzt + deltae * maxzt +
		      deltaz * maxe) * v4_abs(invdet);
	/* the scalar code's "t <= deltat: no hit", then "isnan(t): no hit" */
	ok &= ~(o->t <= deltat);
	ok &= o->t == o->t;
	o->ok = ok;
	o->det = det;
	o->tscaled = tscaled;
}

/* tri_intersect's tmax test for lane k of a group, with today's tmax. */
KD_INLINE int tri4_in_range(const struct tri4 *o, unsigned k, float tmax)
{
	const float det = o->det[k], tscaled = o->tscaled[k];

	if (det < 0 && tscaled < tmax * det)
		return 0;
	if (det > 0 && tscaled > tmax * det)
		return 0;
	return 1;
}

KD_INLINE void finish(struct lane *l)
{
	struct fpg_kd_result *res = l->job->res;

	*res = l->out;
	res->steps = l->steps;
	if (res->error) {
		res->hit = 0;
		res->t = l->job->in->rtmax;
		res->prim = 0;
		res->b1 = res->b2 = 0;
	}
}

/* The reference's checks and box test; 1 if the ray needs a traversal. */
KD_INLINE int start(struct lane *l, const struct fpg_kd_job *job)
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
	l->refs = job->hs->refs;
	l->any = job->mode == FPG_KD_ANY;
	/* the traversal writes a local copy: no store through job->res can
	 * then alias the ray's state, which stays in registers */
	l->out = *res;
	l->res = &l->out;
	l->cur = 0;
	l->pos = 0;
	l->steps = 0;
	return 1;
}

/* The leaf branch of the reference loop; 1 if the ray is done. */
KD_INLINE int leaf(struct lane *l, struct fpg_hs_node node)
{
	const uint32_t n = node.bits >> 2;
	uint32_t i;

	if (n == 1) {
		++l->steps;
		if (test_tri(l, &l->tris[node.w0]) && l->any)
			return 1;
	} else {
		const uint32_t *ids = &l->refs[node.w0];

		/* the reference's loop, its tests four triangles at a time */
		for (i = 0; i < n; i += 4) {
			const unsigned m = n - i < 4 ? n - i : 4;
			struct tri4 o;
			unsigned k;

			tri4_test(l->tris, &ids[i], m, &l->r, &o);
			for (k = 0; k < m; ++k) {
				if (++l->steps > FPG_MAX_STEPS_PER_RAY) {
					l->res->error = FPG_RAYERR_STEPS;
					break;
				}
				if (!o.ok[k] ||
				    !tri4_in_range(&o, k, l->r.tmax))
					continue;
				l->r.tmax = o.t[k];
				l->res->hit = 1;
				l->res->t = o.t[k];
				l->res->prim = ids[i + k];
				l->res->b1 = o.b1[k];
				l->res->b2 = o.b2[k];
				if (l->any)
					break;
			}
			if (l->res->error || (l->any && l->res->hit))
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
KD_INLINE int step(struct lane *l)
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
		/* a pushed node is visited later: its line can come now */
		__builtin_prefetch(&l->nodes[second]);
		l->todo[l->pos].node = second;
		l->todo[l->pos].tmin = tplane;
		l->todo[l->pos].tmax = l->tmax;
		l->pos += (uint32_t)both;
		l->cur = only_second ? second : first;
		l->tmax = both ? tplane : l->tmax;
	} else if (leaf(l, node)) {
		return 1;
	}
	return 0;
}

KD_INLINE void run(const struct fpg_kd_job *jobs, size_t n)
{
	struct lane l;
	size_t i;

	for (i = 0; i < n; ++i) {
		if (!start(&l, &jobs[i]))
			continue;
		while (!step(&l))
			;
		finish(&l);
	}
}

/* One copy of run() per instruction set, the best one chosen at run time. */
#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx2")))
static void run_avx2(const struct fpg_kd_job *jobs, size_t n)
{
	run(jobs, n);
}

__attribute__((target("sse4.1")))
static void run_sse41(const struct fpg_kd_job *jobs, size_t n)
{
	run(jobs, n);
}
#endif

static void run_generic(const struct fpg_kd_job *jobs, size_t n)
{
	run(jobs, n);
}

typedef void (*run_fn)(const struct fpg_kd_job *jobs, size_t n);

static const char *pick(run_fn *fn)
{
#if defined(__x86_64__) || defined(__i386__)
	__builtin_cpu_init();
	if (__builtin_cpu_supports("avx2")) {
		*fn = run_avx2;
		return "avx2";
	}
	if (__builtin_cpu_supports("sse4.1")) {
		*fn = run_sse41;
		return "sse4.1";
	}
#endif
	*fn = run_generic;
	return "generic";
}

static pthread_once_t picked = PTHREAD_ONCE_INIT;
static run_fn best_fn;
static const char *best_isa;

static void pick_best(void)
{
	best_isa = pick(&best_fn);
}

void fpg_kd_fast_run(const struct fpg_kd_job *jobs, size_t n)
{
	/* once per process: worker threads call this at the same time */
	pthread_once(&picked, pick_best);
	best_fn(jobs, n);
}

const char *fpg_kd_fast_isa(void)
{
	pthread_once(&picked, pick_best);
	return best_isa;
}

int fpg_kd_fast_run_isa(const char *isa, const struct fpg_kd_job *jobs,
			size_t n)
{
	run_fn fn = NULL;

	if (!strcmp(isa, "generic"))
		fn = run_generic;
#if defined(__x86_64__) || defined(__i386__)
	pthread_once(&picked, pick_best); /* __builtin_cpu_init() done */
	if (!strcmp(isa, "sse4.1") && __builtin_cpu_supports("sse4.1"))
		fn = run_sse41;
	if (!strcmp(isa, "avx2") && __builtin_cpu_supports("avx2"))
		fn = run_avx2;
#endif
	if (!fn)
		return -1;
	fn(jobs, n);
	return 0;
}
