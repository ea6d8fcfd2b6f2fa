/* SPDX-License-Identifier: MIT */
#include "functions.h"

#include <math.h>
#include <string.h>

#include "geometry.h"

static int load_ray(const struct inIntersectRay *in, struct fpg_ray *ray)
{
	ray->o[0] = in->ox; ray->o[1] = in->oy; ray->o[2] = in->oz;
	ray->d[0] = in->dx; ray->d[1] = in->dy; ray->d[2] = in->dz;
	ray->tmax = in->rtmax;
	if (!isfinite(in->ox) || !isfinite(in->oy) || !isfinite(in->oz) ||
	    !isfinite(in->dx) || !isfinite(in->dy) || !isfinite(in->dz) ||
	    isnan(in->rtmax))
		return 0;
	return in->dx != 0 || in->dy != 0 || in->dz != 0;
}

int fpg_fn_trav(const struct fpg_block *in, struct fpg_block *out)
{
	struct fpg_trav_in u;
	struct fpg_trav_out r;
	struct fpg_trav_step st;
	struct fpg_ray ray;
	float split, inv_dir[3];
	int ok;

	memcpy(&u, in, sizeof(u));
	ok = load_ray(&u.ray, &ray) && u.node_flags < FPG_NODE_LEAF &&
	     u.node_index != UINT32_MAX && !isnan(u.tmin) && !isnan(u.tmax);
	memset(&r, 0, sizeof(r));
	if (ok) {
		memcpy(&split, &u.node_word0, sizeof(split));
		inv_dir[0] = 1 / ray.d[0];
		inv_dir[1] = 1 / ray.d[1];
		inv_dir[2] = 1 / ray.d[2];
		fpg_inner_step(&ray, inv_dir, u.node_flags, split,
			       u.node_index + 1, u.node_word2, u.tmin, u.tmax,
			       &st);
		r.next_node = st.next;
		r.next_tmin = st.next_tmin;
		r.next_tmax = st.next_tmax;
		r.push_node = st.pushed ? st.push : 0;
	}
	memset(out, 0, sizeof(*out));
	memcpy(out, &r, sizeof(r));
	return !ok;
}

int fpg_fn_intertri(const struct fpg_block *in, struct fpg_block *out,
		    int with_barycentrics)
{
	struct fpg_intertri_in u;
	struct fpg_hit_bary res;
	struct fpg_tri_hit hit;
	struct fpg_ray ray;
	float p[3][3];
	int i, ok;

	memcpy(&u, in, sizeof(u));
	ok = load_ray(&u.ray, &ray);
	for (i = 0; i < 3; ++i) {
		memcpy(p[i], &u.v[i], sizeof(p[i]));
		if (!isfinite(p[i][0]) || !isfinite(p[i][1]) ||
		    !isfinite(p[i][2]))
			ok = 0;
	}
	memset(&res, 0, sizeof(res));
	res.hit.rayid = u.ray.rayid;
	res.hit.rtmax = u.ray.rtmax;
	res.hit.primitiveid = u.current_valid ? u.current_id : 0;
	res.hit.intersected = u.current_valid ? 1 : 0;
	if (ok && fpg_triangle_intersect(p[0], p[1], p[2], &ray, &hit)) {
		/* the candidate wins over the current nearest */
		res.hit.rtmax = hit.t;
		res.hit.primitiveid = u.candidate_id;
		res.hit.intersected = 1;
		res.b1 = hit.b1;
		res.b2 = hit.b2;
	}
	if (!ok)
		res.error = FPG_RAYERR_BAD_RAY;
	memset(out, 0, with_barycentrics ? 32 : 16);
	memcpy(out, &res, with_barycentrics ? sizeof(res) : sizeof(res.hit));
	return !ok;
}

int fpg_fn_inters(const struct fpg_block *in, struct fpg_block *out)
{
	struct fpg_inters_in u;
	struct outIntersectRay r;
	struct fpg_ray ray;
	float c[3], t;
	int ok;

	memcpy(&u, in, sizeof(u));
	ok = load_ray(&u.ray, &ray) && isfinite(u.cx) && isfinite(u.cy) &&
	     isfinite(u.cz) && isfinite(u.radius);
	r.rayid = u.ray.rayid;
	r.rtmax = u.ray.rtmax;
	r.primitiveid = 0;
	r.intersected = 0;
	c[0] = u.cx; c[1] = u.cy; c[2] = u.cz;
	if (ok && fpg_sphere_intersect(c, u.radius, &ray, &t)) {
		r.rtmax = t;
		r.primitiveid = u.sphere_id;
		r.intersected = 1;
	}
	memcpy(out, &r, sizeof(r));
	return !ok;
}
