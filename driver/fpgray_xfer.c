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

#define FPGRAY_MAX_BATCH	24	/* bounds the stack of run_batches() */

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

/*
 * The batch loop. On any failure the engine is stopped before the source
 * releases its pages: a controller still running would otherwise write
 * into memory that is no longer the transfer's.
 */
static int run_batches(struct fpgray_xfer *x,
		       const struct fpgray_period_source *src,
		       unsigned long deadline)
{
	struct fpgray_card *c = x->c;
	struct fpg_sched_iter it = { 0, 0, 0 };
	struct fpg_period outs[FPGRAY_MAX_BATCH];
	struct fpg_period rd, wr;
	bool more = true;
	u32 slots;
	int ret;

	/*
	 * Input in flight never exceeds what the output buffer can hold: a
	 * batch may be read in completely before its writes start, on top of
	 * at most one period its predecessor left for the next batch.
	 */
	slots = min3(src->max_batch, (u32)FPGRAY_MAX_BATCH,
		     c->outbuf_blocks / FPG_DMA_PERIOD_BLOCKS);
	slots = slots > 1 ? slots - 1 : 1;
	ret = src->prepare(x);
	if (ret)
		return ret;
	while (more) {
		u32 nrd = 0, nwr = 0, last_rd = 0, last_wr = 0, k;

		/* a batch: as many steps as there are free slots */
		while (nrd < slots && nwr < slots) {
			more = fpg_sched_next(x->s, &it, &rd, &wr);
			if (!more)
				break;
			if (rd.active) {
				ret = src->post_in(x, &rd, nrd, &last_rd);
				if (ret)
					goto stop;
				nrd++;
			}
			if (wr.active) {
				ret = src->post_out(x, &wr, nwr, &last_wr);
				if (ret)
					goto stop;
				outs[nwr++] = wr;
			}
		}
		if (!nrd && !nwr)
			break;
		/*
		 * One interrupt per direction and batch, on its last one. The
		 * read side goes first: an idle card answers reads with empty
		 * words, so the command must be in before results are read.
		 */
		if (nrd)
			fpgray_ring(c, true, last_rd);
		if (nwr)
			fpgray_ring(c, false, last_wr);
		if (nrd) {
			ret = fpgray_wait_done(c, true, last_rd, deadline);
			if (ret)
				goto stop;
			stats_add(c, &c->stats.blocks_in, (u64)nrd * FPG_DMA_PERIOD_BLOCKS);
		}
		if (nwr) {
			ret = fpgray_wait_done(c, false, last_wr, deadline);
			if (ret)
				goto stop;
			stats_add(c, &c->stats.blocks_out, (u64)nwr * FPG_DMA_PERIOD_BLOCKS);
		}
		for (k = 0; k < nwr; k++) {
			ret = src->finish_out(x, &outs[k], k);
			if (ret)
				goto stop;
		}
	}
	src->release(x);
	return 0;

stop:
	fpgray_dma_stop_engine(c);
	src->release(x);
	return ret;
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

	ret = run_batches(&x, fpgray_zerocopy ? &fpgray_pinned_source :
			  &fpgray_bounce_source, deadline);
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
