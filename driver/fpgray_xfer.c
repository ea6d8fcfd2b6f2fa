// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: one transfer (thesis transfer_DMA_simul), scheduled by
 * include/fpgray/schedule.h exactly as the library's in-process backend
 * does, over a period source (fpgray_bounce.c or fpgray_pin.c).
 *
 * This is the one place where periods are posted, rung and waited for: a
 * batch of schedule steps is posted, both doorbells are rung, the driver
 * waits for each direction's last descriptor, then the source hands the
 * results to the caller. The card's write controller waits for input by
 * itself, so a batch never deadlocks.
 */
#include <linux/delay.h>
#include <linux/jiffies.h>
#include <linux/ktime.h>

#include "fpgray_drv.h"
#include "fpgray/schedule.h"

/*
 * zerocopy=-1 (auto) pins transfers from this many bytes of input or
 * output on: below it, pinning and mapping the pages costs more than
 * copying them through the bounce periods.
 */
#define FPGRAY_PIN_MIN_BYTES	(64 * 1024)

/*
 * Card error bits that fail a transfer, as in the library's in-process
 * backend (api/src/backend.hpp, kFatalCardErrors); the others (a ray's
 * error, an unsynthesized function, an underrun) are per unit and reach
 * the caller in card_error.
 */
#define FPGRAY_FATAL_ERRORS	(FPG_ERR_BAD_COMMAND | FPG_ERR_MEM_RANGE | \
				 FPG_ERR_BAD_SCENE | FPG_ERR_OVERFLOW | \
				 FPG_ERR_WATCHDOG | FPG_ERR_DMA)

static void stats_add(struct fpgray_card *c, u64 *field, u64 n)
{
	spin_lock(&c->stats_lock);
	*field += n;
	spin_unlock(&c->stats_lock);
}

/* Descriptors between two ring positions. */
static u32 ring_used(u32 from, u32 to)
{
	return (to + FPG_DMA_TABLE_ENTRIES - from) % FPG_DMA_TABLE_ENTRIES;
}

/* A batch with nothing in flight. */
static void empty_batch(struct fpgray_batch *b)
{
	b->nrd = 0;
	b->nwr = 0;
	b->drd = 0;
	b->dwr = 0;
	b->one_irq = false;
}

/*
 * Post the next schedule steps as batch b and ring both doorbells: as many
 * steps as the source's buffers allow (max_batch periods per direction)
 * and the rings can take beside `other`, the batch still in flight (a
 * step is posted only while each ring has room for the most descriptors a
 * period may need). The read side goes first: an idle card answers reads
 * with empty words, so the command must be in before results are read.
 * One interrupt per direction and batch, on its last descriptor (but see
 * one_irq). `first`: the transfer's first batch. *more becomes false when
 * the schedule has no steps left.
 */
static int post_batch(struct fpgray_xfer *x,
		      const struct fpgray_period_source *src,
		      struct fpg_sched_iter *it, struct fpgray_batch *b,
		      const struct fpgray_batch *other, bool first, bool *more)
{
	struct fpgray_card *c = x->c;
	u32 rd0 = c->rd_next, wr0 = c->wr_next, room;
	struct fpg_period rd, wr;
	int ret;

	empty_batch(b);
	room = FPG_DMA_TABLE_ENTRIES - src->max_desc;
	while (*more && b->nrd < src->max_batch && b->nwr < src->max_batch &&
	       other->drd + ring_used(rd0, c->rd_next) <= room &&
	       other->dwr + ring_used(wr0, c->wr_next) <= room) {
		*more = fpg_sched_next(x->s, it, &rd, &wr);
		if (!*more)
			break;
		if (rd.active) {
			ret = src->post_in(x, &rd, b->base + b->nrd, &b->last_rd);
			if (ret)
				return ret;
			b->nrd++;
		}
		if (wr.active) {
			ret = src->post_out(x, &wr, b->base + b->nwr, &b->last_wr);
			if (ret)
				return ret;
			b->outs[b->nwr++] = wr;
		}
	}
	b->drd = ring_used(rd0, c->rd_next);
	b->dwr = ring_used(wr0, c->wr_next);
	/*
	 * A whole transfer in one batch (its first, and no more steps) with
	 * results: the last write period depends on the last read one, which
	 * the card completes first, so one interrupt, the write side's, is
	 * enough (finish_batch() waits for it first).
	 */
	b->one_irq = first && !*more && b->nwr;
	if (b->nrd)
		fpgray_ring(c, true, b->last_rd, !b->one_irq);
	if (b->nwr)
		fpgray_ring(c, false, b->last_wr, true);
	return 0;
}

/* Wait for batch b and hand its results to the caller. */
static int finish_batch(struct fpgray_xfer *x,
			const struct fpgray_period_source *src,
			const struct fpgray_batch *b, bool spin,
			unsigned long deadline)
{
	struct fpgray_card *c = x->c;
	u32 k;
	int ret;

	if (b->one_irq) {
		ret = fpgray_wait_done(c, false, b->last_wr, spin, deadline);
		if (ret)
			return ret;
	}
	if (b->nrd) {
		ret = fpgray_wait_done(c, true, b->last_rd, spin, deadline);
		if (ret)
			return ret;
		stats_add(c, &c->stats.blocks_in, (u64)b->nrd * FPG_DMA_PERIOD_BLOCKS);
	}
	if (b->nwr) {
		ret = fpgray_wait_done(c, false, b->last_wr, spin, deadline);
		if (ret)
			return ret;
		stats_add(c, &c->stats.blocks_out, (u64)b->nwr * FPG_DMA_PERIOD_BLOCKS);
	}
	for (k = 0; k < b->nwr; k++) {
		ret = src->finish_out(x, &b->outs[k], b->base + k);
		if (ret)
			return ret;
	}
	return 0;
}

/*
 * The batch loop: two batches in flight, so the card works on the next
 * one while the driver completes the last and posts the one after (no
 * round trip per batch in which the card idles). A batch takes what the
 * source's buffers allow and the rings have room for beside the other.
 *
 * The card's output buffer cannot overflow and the engine cannot stall:
 * every write period is posted in the step that sends the last input it
 * depends on, or later but in the order of the schedule, whose peak of
 * results held by the card fpg_sched_init() checked against the output
 * buffer; while the buffer is full the card holds input back (the read
 * side's flow control, docs/device.md section 8) until the posted write
 * descriptors drain it.
 *
 * On any failure the engine is stopped before the source releases its
 * pages: a controller still running would otherwise write into memory
 * that is no longer the transfer's.
 */
static int run_batches(struct fpgray_xfer *x,
		       const struct fpgray_period_source *src,
		       unsigned long deadline)
{
	struct fpgray_card *c = x->c;
	struct fpg_sched_iter it = { 0, 0, 0 };
	struct fpgray_batch *b = c->batch;	/* xfer_lock is held */
	bool more = true, spin;
	u32 cur = 0;
	int ret;

	empty_batch(&b[0]);
	empty_batch(&b[1]);
	b[0].base = 0;
	b[1].base = src->max_batch;
	ret = src->prepare(x);
	if (ret)
		return ret;
	ret = post_batch(x, src, &it, &b[0], &b[1], true, &more);
	if (ret)
		goto stop;
	/* a job of one batch is short: its done words are polled first */
	spin = !more;
	while (b[cur].nrd || b[cur].nwr) {
		struct fpgray_batch *next = &b[cur ^ 1];

		if (more) {
			ret = post_batch(x, src, &it, next, &b[cur], false, &more);
			if (ret)
				goto stop;
		}
		ret = finish_batch(x, src, &b[cur], spin, deadline);
		if (ret)
			goto stop;
		empty_batch(&b[cur]);
		/* the rings had no room beside b[cur]: they have now */
		if (more && !next->nrd && !next->nwr) {
			ret = post_batch(x, src, &it, next, &b[cur], false, &more);
			if (ret)
				goto stop;
		}
		cur ^= 1;
	}
	src->release(x);
	return 0;

stop:
	fpgray_dma_stop_engine(c);
	src->release(x);
	return ret;
}

/* The source of a transfer: module parameter zerocopy, -1 by its size. */
static const struct fpgray_period_source *pick_source(const struct fpg_sched *s)
{
	int zc = READ_ONCE(fpgray_zerocopy);

	if (zc < 0)
		zc = max(s->in_blocks, s->out_blocks) * 16 >= FPGRAY_PIN_MIN_BYTES;
	return zc ? &fpgray_pinned_source : &fpgray_bounce_source;
}

/*
 * After a transfer the card must be idle with nothing left in its output
 * buffer, or the next caller (maybe another process) would receive this
 * one's results. The registers may trail the last done word a little (a
 * card that updates them after its DMA), so a card that looks busy is
 * given FPGRAY_SETTLE_US to settle before it is declared not idle.
 */
#define FPGRAY_SETTLE_US	20000

static bool card_idle(struct fpgray_card *c, u32 *st, u32 *left)
{
	*st = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_STATUS));
	*left = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_FINISHED));
	return !(*st & (FPG_STATUS_ACTIVE | FPG_STATUS_PENDING | FPG_STATUS_STALLED)) &&
	       !*left;
}

static int check_idle(struct fpgray_card *c)
{
	ktime_t end = ktime_add_us(ktime_get(), FPGRAY_SETTLE_US);
	u32 st, left;

	while (!card_idle(c, &st, &left)) {
		if (ktime_after(ktime_get(), end)) {
			dev_warn_ratelimited(&c->pdev->dev,
					     "card not idle after a transfer (status 0x%x, %u blocks left): resetting it\n",
					     st, left);
			return -EIO;
		}
		usleep_range(100, 200);
	}
	return 0;
}

/*
 * Run one transfer; called with xfer_lock held. The arguments were
 * validated by the caller. On a timeout, a signal, a fault or a card that
 * is not idle afterwards the card is reset, so it is idle and usable when
 * this returns; after a fatal card error it is idle and its error bits are
 * cleared, so the next error is seen again.
 */
int fpgray_transfer(struct fpgray_card *c, struct fpgray_transfer *t)
{
	unsigned long deadline = jiffies + msecs_to_jiffies(t->timeout_ms ?
						t->timeout_ms : fpgray_timeout_ms);
	struct fpgray_xfer x = { .c = c, .t = t };
	u32 before, after;
	struct fpg_sched s;
	bool reset;
	int ret;

	if (fpg_sched_init(&s, t->command, t->read_pattern, t->write_pattern,
			   t->offset, c->outbuf_blocks) != FPG_SCHED_OK)
		return -EINVAL;
	x.s = &s;
	/* a fatal bit still set from before would hide this transfer's */
	before = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_ERROR));
	if (before & FPGRAY_FATAL_ERRORS)
		fpgray_wr(c, FPG_REG_OFFSET(FPG_REG_ERROR),
			  before & FPGRAY_FATAL_ERRORS);
	before &= ~FPGRAY_FATAL_ERRORS;
	WRITE_ONCE(c->irq_seen, 0);
	stats_add(c, &c->stats.transfers, 1);

	ret = run_batches(&x, pick_source(&s), deadline);
	if (ret == -ENODEV)
		return ret;	/* removed: the engine is stopped, that is all */
	after = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_ERROR));
	t->card_error = after & ~before;
	reset = ret != 0;
	if (!ret) {
		ret = check_idle(c);
		reset = ret != 0;
	}
	if (!ret && (t->card_error & FPGRAY_FATAL_ERRORS)) {
		fpgray_wr(c, FPG_REG_OFFSET(FPG_REG_ERROR),
			  t->card_error & FPGRAY_FATAL_ERRORS);
		ret = -EIO;
	}
	if (!ret)
		return 0;
	if (ret == -ETIMEDOUT) {
		stats_add(c, &c->stats.timeouts, 1);
		dev_warn_ratelimited(&c->pdev->dev,
				     "transfer timed out: resetting the card\n");
	} else if (ret == -EINTR) {
		stats_add(c, &c->stats.interrupted, 1);
	} else {
		stats_add(c, &c->stats.errors, 1);
	}
	if (reset)
		fpgray_reset_card(c);
	return ret;
}
