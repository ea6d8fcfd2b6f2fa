/* SPDX-License-Identifier: MIT */
/*
 * kdcachedfetcher's tag array with the clock algorithm (thesis 4.7.6,
 * Figure 4.15). The hardware compares all tags at once; a hash chain gives
 * the same answer in software in constant time.
 */
#include "timing_cache.h"

#include <stdlib.h>
#include <string.h>

int fpg_clock_init(struct fpg_clock_cache *c, uint32_t entries)
{
	uint32_t buckets = 1;

	memset(c, 0, sizeof(*c));
	c->n = entries;
	if (!entries)
		return 0;
	while (buckets < 2 * entries)
		buckets <<= 1;
	c->mask = buckets - 1;
	c->tag = calloc(entries, sizeof(*c->tag));
	c->ref = calloc(entries, sizeof(*c->ref));
	c->next = malloc(entries * sizeof(*c->next));
	c->head = malloc(buckets * sizeof(*c->head));
	if (!c->tag || !c->ref || !c->next || !c->head) {
		fpg_clock_free(c);
		return -1;
	}
	fpg_clock_flush(c);
	return 0;
}

void fpg_clock_free(struct fpg_clock_cache *c)
{
	free(c->tag);
	free(c->ref);
	free(c->next);
	free(c->head);
	memset(c, 0, sizeof(*c));
}

void fpg_clock_flush(struct fpg_clock_cache *c)
{
	if (!c->n)
		return;
	memset(c->tag, 0, c->n * sizeof(*c->tag));
	memset(c->ref, 0, c->n * sizeof(*c->ref));
	memset(c->head, 0xff, (c->mask + 1) * sizeof(*c->head));
	c->hand = 0;
}

static void unlink_entry(struct fpg_clock_cache *c, uint32_t e)
{
	int32_t *p = &c->head[fpg_clock_bucket(c, c->tag[e] - 1)];

	while (*p >= 0 && *p != (int32_t)e)
		p = &c->next[*p];
	if (*p == (int32_t)e)
		*p = c->next[e];
}

/* the pointer to the next entry, round the ring (a compare, not a
 * division: the walk runs once per step) */
static void advance(struct fpg_clock_cache *c)
{
	if (++c->hand == c->n)
		c->hand = 0;
}

uint32_t fpg_clock_insert(struct fpg_clock_cache *c, uint64_t key)
{
	uint32_t e;
	int32_t *h;

	if (!c->n)
		return 0;
	/* walk from the pointer to the next entry whose bit is 0, clearing
	 * the bits of 1 on the way (Figure 4.15 (1b), (2b)) */
	while (c->ref[c->hand]) {
		c->ref[c->hand] = 0;
		advance(c);
	}
	e = c->hand;
	if (c->tag[e])
		unlink_entry(c, e);
	c->tag[e] = key + 1;
	h = &c->head[fpg_clock_bucket(c, key)];
	c->next[e] = *h;
	*h = (int32_t)e;
	/* the new entry's bit is set, the pointer moves on ((1c), (2c)) */
	c->ref[e] = 1;
	advance(c);
	return e;
}
