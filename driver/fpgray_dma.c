// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: transfers (thesis transfer_DMA_simul) through coherent bounce
 * periods of 1024 blocks, full duplex, scheduled by include/fpgray/schedule.h
 * exactly as the library's in-process backend does.
 *
 * Up to FPGRAY_SLOTS periods per direction are in flight at once: a batch
 * of schedule steps is posted, then the driver waits for its last
 * descriptors, then copies the results out. The card's write controller
 * waits for input by itself, so a batch never deadlocks.
 */
#include <linux/delay.h>
#include <linux/dma-mapping.h>
#include <linux/jiffies.h>
#include <linux/sched/signal.h>
#include <linux/uaccess.h>

#include "fpgray_drv.h"
#include "fpgray/schedule.h"

#define FPGRAY_POLL_SLICE_MS	100	/* a lost interrupt costs at most this */

int fpgray_dma_init(struct fpgray_card *c)
{
	struct device *dev = &c->pdev->dev;
	int i;

	c->rd_table = dmam_alloc_coherent(dev, sizeof(*c->rd_table),
					  &c->rd_table_dma, GFP_KERNEL);
	c->wr_table = dmam_alloc_coherent(dev, sizeof(*c->wr_table),
					  &c->wr_table_dma, GFP_KERNEL);
	if (!c->rd_table || !c->wr_table)
		return -ENOMEM;
	for (i = 0; i < FPGRAY_SLOTS; i++) {
		c->rd_buf[i] = dmam_alloc_coherent(dev, FPG_DMA_PERIOD_BYTES,
						   &c->rd_buf_dma[i], GFP_KERNEL);
		c->wr_buf[i] = dmam_alloc_coherent(dev, FPG_DMA_PERIOD_BYTES,
						   &c->wr_buf_dma[i], GFP_KERNEL);
		if (!c->rd_buf[i] || !c->wr_buf[i])
			return -ENOMEM;
	}
	return 0;
}

static void setup_one(struct fpgray_card *c, u32 base, dma_addr_t table)
{
	fpgray_wr(c, base + FPG_DMA_CTRL, FPG_DMA_CTRL_ABORT);
	fpgray_wr(c, base + FPG_DMA_TABLE_LO, lower_32_bits(table));
	fpgray_wr(c, base + FPG_DMA_TABLE_HI, upper_32_bits(table));
	fpgray_wr(c, base + FPG_DMA_TABLE_SIZE, FPG_DMA_TABLE_ENTRIES);
	fpgray_wr(c, base + FPG_DMA_CTRL, FPG_DMA_CTRL_ENABLE);
}

void fpgray_dma_setup_engine(struct fpgray_card *c)
{
	setup_one(c, FPG_DMA_RD_OFFSET, c->rd_table_dma);
	setup_one(c, FPG_DMA_WR_OFFSET, c->wr_table_dma);
	c->rd_next = 0;
	c->wr_next = 0;
	fpgray_wr(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS, FPG_IRQ_ALL);
	fpgray_wr(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK,
		  c->use_irq ? FPG_IRQ_ALL : 0);
}

irqreturn_t fpgray_irq(int irq, void *data)
{
	struct fpgray_card *c = data;
	u32 st = fpgray_rd(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS);

	if (!st || st == FPG_EMPTY_WORD)
		return IRQ_NONE;	/* not ours (shared INTx), or gone */
	fpgray_wr(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS, st);
	WRITE_ONCE(c->irq_seen, READ_ONCE(c->irq_seen) | st);
	wake_up(&c->wq);
	return IRQ_HANDLED;
}

/*
 * Queue one descriptor moving `bytes` between host bus address `addr` and
 * the card's window (offset 0: the window is a stream); returns its index.
 */
u32 fpgray_post_desc(struct fpgray_card *c, bool to_card, dma_addr_t addr,
		     u32 bytes)
{
	struct fpg_dma_table *t = to_card ? c->rd_table : c->wr_table;
	u32 *next = to_card ? &c->rd_next : &c->wr_next;
	u32 i = *next;
	struct fpg_dma_desc *d = &t->desc[i];

	WRITE_ONCE(t->done[i], 0);
	memset(d, 0, sizeof(*d));
	if (to_card) {
		d->src_lo = cpu_to_le32(lower_32_bits(addr));
		d->src_hi = cpu_to_le32(upper_32_bits(addr));
	} else {
		d->dst_lo = cpu_to_le32(lower_32_bits(addr));
		d->dst_hi = cpu_to_le32(upper_32_bits(addr));
	}
	d->bytes = cpu_to_le32(bytes);
	d->ctrl = cpu_to_le32((i & 0xffff) << FPG_DESC_ID_SHIFT);
	*next = (i + 1) % FPG_DMA_TABLE_ENTRIES;
	return i;
}

/* Ask for an interrupt when descriptor `last` is done, and ring. */
void fpgray_ring(struct fpgray_card *c, bool to_card, u32 last)
{
	struct fpg_dma_table *t = to_card ? c->rd_table : c->wr_table;

	t->desc[last].ctrl |= cpu_to_le32(FPG_DESC_IRQ);
	/* descriptors must be visible to the card before the doorbell */
	dma_wmb();
	fpgray_wr(c, (to_card ? FPG_DMA_RD_OFFSET : FPG_DMA_WR_OFFSET) +
		  FPG_DMA_LAST_PTR, last);
}

static bool is_done(struct fpgray_card *c, bool to_card, u32 i)
{
	struct fpg_dma_table *t = to_card ? c->rd_table : c->wr_table;

	return le32_to_cpu(READ_ONCE(t->done[i])) & FPG_DONE_VALID;
}

/*
 * Wait for a descriptor's done word. Interrupts wake us; the done word is
 * checked at least every FPGRAY_POLL_SLICE_MS as well, so a lost interrupt
 * only slows a transfer down.
 */
int fpgray_wait_done(struct fpgray_card *c, bool to_card, u32 i,
		     unsigned long deadline)
{
	struct fpg_dma_table *t = to_card ? c->rd_table : c->wr_table;
	u32 done;

	for (;;) {
		if (is_done(c, to_card, i))
			break;
		if (READ_ONCE(c->dead))
			return -ENODEV;
		if (signal_pending(current))
			return -EINTR;
		if (time_after(jiffies, deadline))
			return -ETIMEDOUT;
		if (c->use_irq) {
			long r = wait_event_interruptible_timeout(c->wq,
				is_done(c, to_card, i) || READ_ONCE(c->dead),
				msecs_to_jiffies(FPGRAY_POLL_SLICE_MS));
			if (r < 0)
				return -EINTR;	/* never -ERESTARTSYS */
		} else {
			usleep_range(10, 50);
		}
	}
	dma_rmb();
	done = le32_to_cpu(READ_ONCE(t->done[i]));
	return (done & FPG_DONE_ERROR) ? -EIO : 0;
}

int fpgray_reset_card(struct fpgray_card *c)
{
	u32 ack;

	fpgray_wr(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ABORT);
	fpgray_wr(c, FPG_DMA_WR_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ABORT);
	fpgray_wr(c, FPG_RST_RESET, FPG_RESET_KEY);
	ack = fpgray_rd(c, FPG_RST_RESET);
	/* thesis 4.5: wait until the card has safely reset */
	msleep(FPG_RESET_SETTLE_MS);
	fpgray_dma_setup_engine(c);
	if (ack != FPG_RESET_ACK) {
		dev_err_ratelimited(&c->pdev->dev,
				    "reset not acknowledged (0x%x)\n", ack);
		return -EIO;
	}
	return 0;
}

struct out_period {
	u64 first_block;
	u32 data_blocks;
	u32 slot;
};

/* Fill one input period: the command block first, then the units. */
static int fill_in(struct fpgray_card *c, const struct fpg_period *p,
		   u32 slot, const struct fpgray_transfer *t)
{
	u8 *buf = c->rd_buf[slot];
	u32 n = p->data_blocks, skip = 0;
	const u8 __user *src = u64_to_user_ptr(t->src);

	if (p->first_block == 0) {
		struct fpg_cmd_block cmd = {
			.command = cpu_to_le32(t->command),
			.arg = cpu_to_le32(t->arg),
		};

		memcpy(buf, &cmd, sizeof(cmd));
		skip = 1;
	} else {
		src += (p->first_block - 1) * 16;
	}
	if (n > skip && copy_from_user(buf + skip * 16, src, (n - skip) * 16))
		return -EFAULT;
	if (n < FPG_DMA_PERIOD_BLOCKS)	/* pad the last period */
		memset(buf + n * 16, 0, (FPG_DMA_PERIOD_BLOCKS - n) * 16);
	return 0;
}

static int run_schedule(struct fpgray_card *c, const struct fpg_sched *s,
			const struct fpgray_transfer *t, unsigned long deadline)
{
	u8 __user *dst = u64_to_user_ptr(t->dst);
	struct fpg_sched_iter it = { 0, 0, 0 };
	struct out_period outs[FPGRAY_SLOTS];
	struct fpg_period rd, wr;
	bool more = true;
	u32 slots;
	int ret;

	/*
	 * Input in flight never exceeds what the output buffer can hold: a
	 * batch may be read in completely before its writes start, on top of
	 * at most one period its predecessor left for the next batch.
	 */
	slots = min_t(u32, FPGRAY_SLOTS, c->outbuf_blocks / FPG_DMA_PERIOD_BLOCKS);
	slots = slots > 1 ? slots - 1 : 1;
	while (more) {
		u32 nrd = 0, nwr = 0, last_rd = 0, last_wr = 0, k;

		/* a batch: as many steps as there are free slots */
		while (nrd < slots && nwr < slots) {
			more = fpg_sched_next(s, &it, &rd, &wr);
			if (!more)
				break;
			if (rd.active) {
				ret = fill_in(c, &rd, nrd, t);
				if (ret)
					return ret;
				last_rd = fpgray_post_desc(c, true, c->rd_buf_dma[nrd],
							   FPG_DMA_PERIOD_BYTES);
				nrd++;
			}
			if (wr.active) {
				outs[nwr].first_block = wr.first_block;
				outs[nwr].data_blocks = wr.data_blocks;
				outs[nwr].slot = nwr;
				last_wr = fpgray_post_desc(c, false, c->wr_buf_dma[nwr],
							   FPG_DMA_PERIOD_BYTES);
				nwr++;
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
				return ret;
			c->stats.blocks_in += (u64)nrd * FPG_DMA_PERIOD_BLOCKS;
		}
		if (nwr) {
			ret = fpgray_wait_done(c, false, last_wr, deadline);
			if (ret)
				return ret;
			c->stats.blocks_out += (u64)nwr * FPG_DMA_PERIOD_BLOCKS;
		}
		/* the results, cropped to what the caller asked for */
		for (k = 0; k < nwr; k++) {
			if (copy_to_user(dst + outs[k].first_block * 16,
					 c->wr_buf[outs[k].slot],
					 outs[k].data_blocks * 16))
				return -EFAULT;
		}
	}
	return 0;
}

/*
 * Run one transfer; called with xfer_lock held. The arguments were
 * validated by the caller. On a timeout, a signal or a fault the transfer
 * is stopped safely: both controllers are aborted and the card reset, so
 * it is idle and usable when this returns.
 */
int fpgray_transfer(struct fpgray_card *c, struct fpgray_transfer *t)
{
	unsigned long deadline = jiffies + msecs_to_jiffies(t->timeout_ms ?
						t->timeout_ms : fpgray_timeout_ms);
	u32 before, after;
	struct fpg_sched s;
	int ret;

	if (fpg_sched_init(&s, t->command, t->read_pattern, t->write_pattern,
			   t->offset, c->outbuf_blocks) != FPG_SCHED_OK)
		return -EINVAL;
	before = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_ERROR));
	WRITE_ONCE(c->irq_seen, 0);
	c->stats.transfers++;
	if (fpgray_zerocopy)
		ret = fpgray_run_pinned(c, &s, t, deadline);
	else
		ret = run_schedule(c, &s, t, deadline);
	after = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_ERROR));
	t->card_error = after & ~before;

	if (ret == -ENODEV)
		return ret;	/* removed: leave the hardware alone */
	if (ret) {
		if (ret == -ETIMEDOUT) {
			c->stats.timeouts++;
			dev_warn_ratelimited(&c->pdev->dev,
					     "transfer timed out: resetting the card\n");
		} else if (ret == -EINTR) {
			c->stats.interrupted++;
		} else {
			c->stats.errors++;
		}
		fpgray_reset_card(c);
		return ret;
	}
	if (t->card_error & (FPG_ERR_OVERFLOW | FPG_ERR_DMA | FPG_ERR_WATCHDOG)) {
		c->stats.errors++;
		fpgray_wr(c, FPG_REG_OFFSET(FPG_REG_ERROR), t->card_error);
		return -EIO;
	}
	return 0;
}
