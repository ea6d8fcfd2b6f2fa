/* SPDX-License-Identifier: MIT */
/*
 * kdintersect's arithmetic: pbrt-v3's Bounds3::IntersectP, the k-d tree
 * inner-node step and the watertight Triangle::Intersect (with e0, e1, e2
 * always in double, as the card computes them), and a sphere test.
 *
 * Built with -ffp-contract=off and without fast-math: the operation order
 * below is pbrt's and must stay so for results to be bit-reproducible.
 */
#ifndef FPGRAY_GEOMETRY_H
#define FPGRAY_GEOMETRY_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

struct fpg_ray {
	float o[3];
	float d[3];
	float tmax;
};

struct fpg_tri_hit {
	float t;
	float b0, b1, b2;
};

/* gamma(n) = n*eps / (1 - n*eps), eps = 2^-24, evaluated in float. */
float fpg_gamma(int n);

/* Ray against box [bmin, bmax] on [0, ray->tmax]; on a hit the parametric
 * range is returned in *t0, *t1. */
int fpg_bounds_intersect(const float bmin[3], const float bmax[3],
			 const struct fpg_ray *ray, float *t0, float *t1);

/* pbrt-v3 Triangle::Intersect up to and including the delta-t test, plus
 * its degenerate-triangle test. Returns 1 on a hit with t in (0, tmax]. */
int fpg_triangle_intersect(const float p0[3], const float p1[3],
			   const float p2[3], const struct fpg_ray *ray,
			   struct fpg_tri_hit *hit);

/* Full sphere (pbrt-v3 Sphere::Intersect without partial spheres); the
 * quadratic is solved in double. Returns 1 on a hit with t in (0, tmax]. */
int fpg_sphere_intersect(const float c[3], float radius,
			 const struct fpg_ray *ray, float *t);

/* One inner-node step of the traversal (pbrt-v3 KdTreeAccel::Intersect,
 * interior branch). Children are given as node indices; the result is the
 * node to visit next with its range, and the node to push (or 0). */
struct fpg_trav_step {
	uint32_t next;
	float next_tmin, next_tmax;
	int pushed;      /* the other child is pushed with [push_tmin, push_tmax] */
	uint32_t push;
	float push_tmin, push_tmax;
};

void fpg_inner_step(const struct fpg_ray *ray, const float inv_dir[3],
		    uint32_t axis, float split, uint32_t below,
		    uint32_t above, float tmin, float tmax,
		    struct fpg_trav_step *out);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_GEOMETRY_H */
