/* SPDX-License-Identifier: MIT */
/*
 * The tag array of one kdcachedfetcher (thesis 4.7.6): N entries tagged by
 * memory index + scene id, clock replacement exactly as Figure 4.15 shows,
 * flushed completely on CHGSCN. Data is not stored: the cycle model needs
 * only whether an index is present.
 */
#ifndef FPGRAY_TIMING_CACHE_H
#define FPGRAY_TIMING_CACHE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

struct fpg_clock_cache {
	uint32_t n;        /* entries; 0 = no cache (every lookup misses) */
	uint32_t hand;     /* the clock pointer */
	uint64_t *tag;     /* per entry: key + 1, 0 = empty */
	uint8_t *ref;      /* per entry: the access bit */
	int32_t *next;     /* hash chain through entries */
	int32_t *head;     /* hash buckets */
	uint32_t mask;     /* buckets - 1 */
};

/* 0 on success, -1 if memory is short. */
int fpg_clock_init(struct fpg_clock_cache *c, uint32_t entries);
void fpg_clock_free(struct fpg_clock_cache *c);
/* Delete every tag and reset the clock (CHGSCN). */
void fpg_clock_flush(struct fpg_clock_cache *c);
/* The hash bucket of a key (the tag array's software stand-in for the
 * hardware's parallel compare). */
static inline uint32_t fpg_clock_bucket(const struct fpg_clock_cache *c,
					uint64_t key)
{
	uint64_t h = key * 0x9e3779b97f4a7c15ull;

	return (uint32_t)(h >> 32) & c->mask;
}

/* A read: 1 and the entry's bit set if present, else 0. Inline: the
 * cycle model looks up every request. */
static inline int fpg_clock_lookup(struct fpg_clock_cache *c, uint64_t key)
{
	int32_t e;

	if (!c->n)
		return 0;
	for (e = c->head[fpg_clock_bucket(c, key)]; e >= 0; e = c->next[e])
		if (c->tag[e] == key + 1) {
			c->ref[e] = 1;
			return 1;
		}
	return 0;
}
/* Insert fetched data (key not present): the clock walk of Figure 4.15.
 * Returns the entry used. */
uint32_t fpg_clock_insert(struct fpg_clock_cache *c, uint64_t key);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_TIMING_CACHE_H */
