/* SPDX-License-Identifier: MIT */
/*
 * pbrt-v3's intersection arithmetic, restated (see geometry.h and
 * shared/design/pbrt-v3-algorithms.md); the code is in geometry_impl.h.
 */
#include "geometry_impl.h"

float fpg_gamma(int n)
{
	return FPGI_GAMMA(n);
}

int fpg_bounds_intersect(const float bmin[3], const float bmax[3],
			 const struct fpg_ray *ray, float *t0, float *t1)
{
	return fpgi_bounds_intersect(bmin, bmax, ray, t0, t1);
}

int fpg_triangle_intersect(const float p0[3], const float p1[3],
			   const float p2[3], const struct fpg_ray *ray,
			   struct fpg_tri_hit *hit)
{
	return fpgi_triangle_intersect(p0, p1, p2, ray, hit);
}

int fpg_sphere_intersect(const float c[3], float radius,
			 const struct fpg_ray *ray, float *t)
{
	return fpgi_sphere_intersect(c, radius, ray, t);
}

void fpg_inner_step(const struct fpg_ray *ray, const float inv_dir[3],
		    uint32_t axis, float split, uint32_t below,
		    uint32_t above, float tmin, float tmax,
		    struct fpg_trav_step *out)
{
	fpgi_inner_step(ray, inv_dir, axis, split, below, above, tmin, tmax, out);
}
