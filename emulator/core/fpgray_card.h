/* SPDX-License-Identifier: MIT */
/*
 * The FPGRay card in software: FPGRayIF (command state machine, output
 * buffer with resorting, reserved registers), the resetter with its
 * watchdog, card RAM, kdintersect and the optional functions.
 *
 * One struct fpg_card is one card. There are no globals; time is injected
 * with fpg_card_tick(); results depend only on the blocks written. A card is
 * not locked internally: its user (the QEMU device, the library's
 * in-process backend) serializes calls on one card.
 *
 * The host side talks to the card exactly as over PCIe: it writes blocks
 * into the input stream (what the read DMA does), reads blocks from the
 * output stream (what the write DMA does), and accesses 32-bit registers at
 * their BAR0 offsets (include/fpgray/hw.h).
 */
#ifndef FPGRAY_CARD_H
#define FPGRAY_CARD_H

#include <stddef.h>
#include <stdint.h>

#include "fpgray/hw.h"

#ifdef __cplusplus
extern "C" {
#endif

struct fpg_card;

struct fpg_card_config {
	uint32_t functions;      /* synthesized FPG_FN_* (GENkdINT, GENTRAV, ...) */
	uint64_t ram_lines;      /* card RAM in 16-byte lines, 2 .. 2^32 */
	uint32_t outbuf_blocks;  /* output buffer entries, 16 .. 2^24 */
	uint32_t wdt_timeout_ms; /* watchdog timeout */
	unsigned threads;        /* threads for kdintersect batches (>= 1) */
	/* The card's clock: "" = untimed (the default, today's speed), or a
	 * design spec for the cycle model (emulator/core/timing_design.h,
	 * docs/timing.md): "2Is", "custom,traversal=4,cache=256,...". */
	char design[160];
	/* kdintersect's implementation, the same answers either way:
	 * FPG_KD_PATH_FAST (the default: emulator/core/kd_fast.h) or
	 * FPG_KD_PATH_REFERENCE (kdintersect.c alone, the oracle). A timed
	 * card traces the reference path whatever this says. */
	unsigned kd_path;
};

#define FPG_KD_PATH_FAST      0u
#define FPG_KD_PATH_REFERENCE 1u

/* Completion order of the rays in flight (a test hook: the resorting must
 * give request order whatever the order of completion). */
enum fpg_completion_order {
	FPG_COMPLETE_IN_ORDER = 0,
	FPG_COMPLETE_REVERSE = 1,
	FPG_COMPLETE_SHUFFLED = 2,
};

/* Defaults: every function synthesized, 256 MiB RAM, 8192-entry output
 * buffer, 10 s watchdog, one thread. */
void fpg_card_config_default(struct fpg_card_config *cfg);

/* NULL if the configuration is out of range or memory is short. */
struct fpg_card *fpg_card_new(const struct fpg_card_config *cfg,
			      uint64_t now_ns);
void fpg_card_free(struct fpg_card *card);
const struct fpg_card_config *fpg_card_get_config(const struct fpg_card *card);

/*
 * Input stream (host -> card). Returns the number of blocks taken: n, or
 * fewer only while the card is stalled (fault injection).
 */
size_t fpg_card_write(struct fpg_card *card, const struct fpg_block *src,
		      size_t n);

/*
 * Output stream (card -> host). Fills up to n blocks in request order and
 * returns how many. When nothing is owed (no command active, no result
 * waiting) it answers the empty word. It returns fewer than n only when the
 * next block depends on input not yet written (a real card would hold the
 * read), or while the card is stalled; it never blocks.
 */
size_t fpg_card_read(struct fpg_card *card, struct fpg_block *dst, size_t n);

/* 32-bit register and PIO window access at BAR0 byte offsets. Offsets the
 * card does not decode read as the empty word and ignore writes. */
uint32_t fpg_card_mmio_read(struct fpg_card *card, uint32_t offset);
void fpg_card_mmio_write(struct fpg_card *card, uint32_t offset,
			 uint32_t value);

/* Convenience: register by the thesis' word address (131072, ...). */
uint32_t fpg_card_read_register(struct fpg_card *card, uint32_t word);

/* Power-on state: a reset that also clears the reset counter, the
 * acknowledge and the watchdog enable (a machine reset in QEMU). */
void fpg_card_power_cycle(struct fpg_card *card);

/* Advance card time (watchdog). Time never goes backwards. */
void fpg_card_tick(struct fpg_card *card, uint64_t now_ns);

/* Set one or more sticky error bits from outside the core (the DMA engine
 * of the QEMU device reports FPG_ERR_DMA through here). */
void fpg_card_raise_error(struct fpg_card *card, uint32_t bits);

/* Fault injection and test hooks. */
void fpg_card_set_stalled(struct fpg_card *card, int stalled);
void fpg_card_set_completion(struct fpg_card *card,
			     enum fpg_completion_order order, uint32_t seed,
			     int manual);
/* In manual completion mode: finish up to max rays in flight, in the
 * configured order. Returns how many finished. */
size_t fpg_card_complete(struct fpg_card *card, size_t max);
/* Rays received but not finished yet. */
size_t fpg_card_in_flight(const struct fpg_card *card);

/* Optional observer: called after the card performs a reset (command or
 * watchdog), e.g. so a DMA engine around the card can abort. */
typedef void (*fpg_reset_hook)(void *opaque, int by_watchdog);
void fpg_card_set_reset_hook(struct fpg_card *card, fpg_reset_hook hook,
			     void *opaque);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_CARD_H */
