/* SPDX-License-Identifier: MIT */
/*
 * The bodies of geometry.h's functions as static inline code, so that
 * kdintersect's inner loop can inline them (geometry.c exports the same
 * code for everyone else). Include only from the core's .c files, which
 * are built with -ffp-contract=off: pbrt's operation order must hold.
 */
#ifndef FPGRAY_GEOMETRY_IMPL_H
#define FPGRAY_GEOMETRY_IMPL_H

#include <float.h>
#include <math.h>

#include "geometry.h"

/* gamma(n) for the n the algorithms use, folded at compile time: the
 * constant expressions are evaluated in float exactly as at run time. */
#define FPGI_EPS (FLT_EPSILON * 0.5f)
#define FPGI_GAMMA(n) (((float)(n) * FPGI_EPS) / (1 - (float)(n) * FPGI_EPS))
static const float fpgi_gamma2 = FPGI_GAMMA(2);
static const float fpgi_gamma3 = FPGI_GAMMA(3);
static const float fpgi_gamma5 = FPGI_GAMMA(5);

static inline float fpgi_maxf(float a, float b)
{
	/* std::max(a, b) */
	return (a < b) ? b : a;
}

/* pbrt's MaxComponent: std::max(x, std::max(y, z)) */
static inline float fpgi_max_component(float x, float y, float z)
{
	return fpgi_maxf(x, fpgi_maxf(y, z));
}

static inline int fpgi_bounds_intersect(const float bmin[3], const float bmax[3],
			 const struct fpg_ray *ray, float *hit0, float *hit1)
{
	const float grow = 1 + 2 * fpgi_gamma3;
	float t0 = 0, t1 = ray->tmax;
	int i;

	for (i = 0; i < 3; ++i) {
		float inv = 1 / ray->d[i];
		float tnear = (bmin[i] - ray->o[i]) * inv;
		float tfar = (bmax[i] - ray->o[i]) * inv;

		if (tnear > tfar) {
			float tmp = tnear;

			tnear = tfar;
			tfar = tmp;
		}
		tfar *= grow;
		/* the ternaries make a NaN slab leave the range unchanged */
		t0 = tnear > t0 ? tnear : t0;
		t1 = tfar < t1 ? tfar : t1;
		if (t0 > t1)
			return 0;
	}
	*hit0 = t0;
	*hit1 = t1;
	return 1;
}

/* pbrt-v3 Cross(): products and differences in double, result in float. */
static inline void fpgi_cross(const float a[3], const float b[3], float out[3])
{
	double ax = a[0], ay = a[1], az = a[2];
	double bx = b[0], by = b[1], bz = b[2];

	out[0] = (float)((ay * bz) - (az * by));
	out[1] = (float)((az * bx) - (ax * bz));
	out[2] = (float)((ax * by) - (ay * bx));
}

static inline float fpgi_length_squared(const float v[3])
{
	return v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
}

static inline int fpgi_max_dimension(float x, float y, float z)
{
	return (x > y) ? ((x > z) ? 0 : 2) : ((y > z) ? 1 : 2);
}

static inline int fpgi_is_degenerate(const float p0[3], const float p1[3],
			 const float p2[3])
{
	/* pbrt computes dpdu, dpdv from the default uvs (0,0), (1,0), (1,1)
	 * and only then falls back to the geometric normal. */
	float dp02[3], dp12[3], dpdu[3], dpdv[3], c[3], e20[3], e10[3];
	int i;

	for (i = 0; i < 3; ++i) {
		dp02[i] = p0[i] - p2[i];
		dp12[i] = p1[i] - p2[i];
	}
	for (i = 0; i < 3; ++i) {
		/* duv02 = (-1, -1), duv12 = (0, -1), determinant 1 */
		dpdu[i] = ((-1.0f) * dp02[i] - (-1.0f) * dp12[i]) * 1.0f;
		dpdv[i] = ((-0.0f) * dp02[i] + (-1.0f) * dp12[i]) * 1.0f;
	}
	fpgi_cross(dpdu, dpdv, c);
	if (fpgi_length_squared(c) != 0)
		return 0;
	for (i = 0; i < 3; ++i) {
		e20[i] = p2[i] - p0[i];
		e10[i] = p1[i] - p0[i];
	}
	fpgi_cross(e20, e10, c);
	return fpgi_length_squared(c) == 0;
}

static inline int fpgi_triangle_intersect(const float p0[3], const float p1[3],
			   const float p2[3], const struct fpg_ray *ray,
			   struct fpg_tri_hit *hit)
{
	float a0[3], a1[3], a2[3], dd[3];
	float p0t[3], p1t[3], p2t[3], d[3];
	float sx, sy, sz, e0, e1, e2, det, tscaled, invdet, t;
	float maxzt, maxxt, maxyt, maxe, deltaz, deltax, deltay, deltae, deltat;
	int kx, ky, kz, i;

	for (i = 0; i < 3; ++i) {
		a0[i] = p0[i] - ray->o[i];
		a1[i] = p1[i] - ray->o[i];
		a2[i] = p2[i] - ray->o[i];
		dd[i] = fabsf(ray->d[i]);
	}
	kz = fpgi_max_dimension(dd[0], dd[1], dd[2]);
	kx = kz + 1;
	if (kx == 3)
		kx = 0;
	ky = kx + 1;
	if (ky == 3)
		ky = 0;

	d[0] = ray->d[kx]; d[1] = ray->d[ky]; d[2] = ray->d[kz];
	p0t[0] = a0[kx]; p0t[1] = a0[ky]; p0t[2] = a0[kz];
	p1t[0] = a1[kx]; p1t[1] = a1[ky]; p1t[2] = a1[kz];
	p2t[0] = a2[kx]; p2t[1] = a2[ky]; p2t[2] = a2[kz];

	sx = -d[0] / d[2];
	sy = -d[1] / d[2];
	sz = 1.f / d[2];
	p0t[0] += sx * p0t[2];
	p0t[1] += sy * p0t[2];
	p1t[0] += sx * p1t[2];
	p1t[1] += sy * p1t[2];
	p2t[0] += sx * p2t[2];
	p2t[1] += sy * p2t[2];

	/* The card always evaluates the edge functions in double. */
	e0 = (float)((double)p2t[1] * (double)p1t[0] -
		     (double)p2t[0] * (double)p1t[1]);
	e1 = (float)((double)p0t[1] * (double)p2t[0] -
		     (double)p0t[0] * (double)p2t[1]);
	e2 = (float)((double)p1t[1] * (double)p0t[0] -
		     (double)p1t[0] * (double)p0t[1]);

	if ((e0 < 0 || e1 < 0 || e2 < 0) && (e0 > 0 || e1 > 0 || e2 > 0))
		return 0;
	det = e0 + e1 + e2;
	if (det == 0)
		return 0;

	p0t[2] *= sz;
	p1t[2] *= sz;
	p2t[2] *= sz;
	tscaled = e0 * p0t[2] + e1 * p1t[2] + e2 * p2t[2];
	if (det < 0 && (tscaled >= 0 || tscaled < ray->tmax * det))
		return 0;
	else if (det > 0 && (tscaled <= 0 || tscaled > ray->tmax * det))
		return 0;

	invdet = 1 / det;
	hit->b0 = e0 * invdet;
	hit->b1 = e1 * invdet;
	hit->b2 = e2 * invdet;
	t = tscaled * invdet;

	maxzt = fpgi_max_component(fabsf(p0t[2]), fabsf(p1t[2]), fabsf(p2t[2]));
	deltaz = fpgi_gamma3 * maxzt;
	maxxt = fpgi_max_component(fabsf(p0t[0]), fabsf(p1t[0]), fabsf(p2t[0]));
	maxyt = fpgi_max_component(fabsf(p0t[1]), fabsf(p1t[1]), fabsf(p2t[1]));
	deltax = fpgi_gamma5 * (maxxt + maxzt);
	deltay = fpgi_gamma5 * (maxyt + maxzt);
	deltae = 2 * (fpgi_gamma2 * maxxt * maxyt + deltay * maxxt +
		      deltax * maxyt);
	maxe = fpgi_max_component(fabsf(e0), fabsf(e1), fabsf(e2));
	deltat = 3 * (fpgi_gamma3 * maxe * maxzt + deltae * maxzt +
		      deltaz * maxe) * fabsf(invdet);
	if (t <= deltat)
		return 0;

	if (fpgi_is_degenerate(p0, p1, p2))
		return 0;

	hit->t = t;
	return 1;
}

static inline int fpgi_sphere_intersect(const float c[3], float radius,
			 const struct fpg_ray *ray, float *thit)
{
	double ox = (double)ray->o[0] - c[0];
	double oy = (double)ray->o[1] - c[1];
	double oz = (double)ray->o[2] - c[2];
	double dx = ray->d[0], dy = ray->d[1], dz = ray->d[2];
	double a = dx * dx + dy * dy + dz * dz;
	double b = 2 * (dx * ox + dy * oy + dz * oz);
	double cc = ox * ox + oy * oy + oz * oz - (double)radius * radius;
	double discrim = b * b - 4 * a * cc;
	double root, q, t0, t1, t;

	if (!(radius > 0) || a == 0 || discrim < 0)
		return 0;
	root = sqrt(discrim);
	/* pbrt's Quadratic(): the numerically stable form */
	q = (b < 0) ? -0.5 * (b - root) : -0.5 * (b + root);
	if (q == 0)
		return 0;
	t0 = q / a;
	t1 = cc / q;
	if (t0 > t1) {
		double tmp = t0;

		t0 = t1;
		t1 = tmp;
	}
	if (t0 > ray->tmax || t1 <= 0)
		return 0;
	t = t0;
	if (t <= 0) {
		t = t1;
		if (t > ray->tmax)
			return 0;
	}
	*thit = (float)t;
	return *thit > 0 && *thit <= ray->tmax;
}

static inline void fpgi_inner_step(const struct fpg_ray *ray, const float inv_dir[3],
		    uint32_t axis, float split, uint32_t below,
		    uint32_t above, float tmin, float tmax,
		    struct fpg_trav_step *out)
{
	float tplane = (split - ray->o[axis]) * inv_dir[axis];
	int below_first = (ray->o[axis] < split) ||
			  (ray->o[axis] == split && ray->d[axis] <= 0);
	uint32_t first = below_first ? below : above;
	uint32_t second = below_first ? above : below;

	out->pushed = 0;
	out->push = 0;
	out->push_tmin = 0;
	out->push_tmax = 0;
	if (tplane > tmax || tplane <= 0) {
		out->next = first;
		out->next_tmin = tmin;
		out->next_tmax = tmax;
	} else if (tplane < tmin) {
		out->next = second;
		out->next_tmin = tmin;
		out->next_tmax = tmax;
	} else {
		out->next = first;
		out->next_tmin = tmin;
		out->next_tmax = tplane;
		out->pushed = 1;
		out->push = second;
		out->push_tmin = tplane;
		out->push_tmax = tmax;
	}
}

#endif /* FPGRAY_GEOMETRY_IMPL_H */
