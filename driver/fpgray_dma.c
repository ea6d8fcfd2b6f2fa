// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: the card's DMA engine. Two descriptor rings in coherent
 * memory (host to card, card to host), a doorbell per ring, done words the
 * card writes back, one interrupt for everything. The transfer loop that
 * drives them is in fpgray_xfer.c; where a period's pages come from is in
 * fpgray_bounce.c and fpgray_pin.c.
 */
#include <linux/delay.h>
#include <linux/dma-mapping.h>
#include <linux/jiffies.h>
#include <linux/ktime.h>
#include <linux/sched/signal.h>

#include "fpgray_drv.h"

#define FPGRAY_POLL_SLICE_MS	100	/* a lost interrupt costs at most this */
#define FPGRAY_QUIESCE_US	100000	/* an aborted controller idles within */
#define FPGRAY_SPIN_US		50	/* a short job's done words are polled */

/* interrupt causes that end a transfer at once: the engine has halted */
#define FPGRAY_IRQ_FAILED	(FPG_IRQ_RD_ERROR | FPG_IRQ_WR_ERROR | \
				 FPG_IRQ_WATCHDOG)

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

/*
 * Abort both controllers (which also disables them) and wait until
 * neither is busy: from then on the card touches no host memory, so the
 * caller may unmap, unpin or free what the rings pointed at. A card that
 * is gone reads all ones; there is nothing to wait for then.
 */
static void quiesce(struct fpgray_card *c)
{
	static const u32 base[] = { FPG_DMA_RD_OFFSET, FPG_DMA_WR_OFFSET };
	ktime_t end;
	int i;

	for (i = 0; i < ARRAY_SIZE(base); i++)
		fpgray_wr(c, base[i] + FPG_DMA_CTRL, FPG_DMA_CTRL_ABORT);
	end = ktime_add_us(ktime_get(), FPGRAY_QUIESCE_US);
	for (i = 0; i < ARRAY_SIZE(base); i++) {
		for (;;) {
			u32 st = fpgray_rd(c, base[i] + FPG_DMA_STATUS);

			if (st == FPG_EMPTY_WORD || !(st & FPG_DMA_STATUS_BUSY))
				break;
			if (ktime_after(ktime_get(), end)) {
				dev_err_ratelimited(&c->pdev->dev,
						    "DMA controller %d still busy after abort\n",
						    i);
				break;
			}
			usleep_range(10, 20);
		}
	}
}

/* Stop the engine for good (removal, a failed probe): no DMA, no IRQ. */
void fpgray_dma_stop_engine(struct fpgray_card *c)
{
	fpgray_wr(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK, 0);
	quiesce(c);
	fpgray_wr(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS, FPG_IRQ_ALL);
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

/* Ring, asking (`irq`) for an interrupt when descriptor `last` is done. */
void fpgray_ring(struct fpgray_card *c, bool to_card, u32 last, bool irq)
{
	struct fpg_dma_table *t = to_card ? c->rd_table : c->wr_table;

	if (irq)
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

static bool irq_failed(struct fpgray_card *c)
{
	return READ_ONCE(c->irq_seen) & FPGRAY_IRQ_FAILED;
}

/*
 * Has the engine halted? A descriptor error stops a controller before the
 * batch's last descriptor, whose done word would then never come: the
 * error interrupt says so at once, the status registers on every poll
 * (lost interrupts, poll=1).
 */
static int engine_error(struct fpgray_card *c)
{
	u32 rd, wr;

	if (irq_failed(c))
		return -EIO;
	rd = fpgray_rd(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS);
	wr = fpgray_rd(c, FPG_DMA_WR_OFFSET + FPG_DMA_STATUS);
	if ((rd | wr) & FPG_DMA_STATUS_ERROR) {
		dev_err_ratelimited(&c->pdev->dev,
				    "DMA halted: read status 0x%x, write status 0x%x\n",
				    rd, wr);
		return -EIO;
	}
	return 0;
}

/*
 * Poll a descriptor's done word for up to FPGRAY_SPIN_US: a short job is
 * done sooner than a sleep and the wake-up by its interrupt take (the
 * scheduler both ways; under emulation a halted and kicked vCPU as well).
 */
static void spin_done(struct fpgray_card *c, bool to_card, u32 i)
{
	ktime_t end = ktime_add_us(ktime_get(), FPGRAY_SPIN_US);

	while (!is_done(c, to_card, i) && !READ_ONCE(c->dead) && !irq_failed(c) &&
	       !need_resched() && !signal_pending(current) &&
	       ktime_before(ktime_get(), end))
		cpu_relax();
}

/*
 * Wait for a descriptor's done word; with `spin`, poll it for a moment
 * first (a short job). Interrupts wake us; the done word and the engine's
 * status are checked at least every FPGRAY_POLL_SLICE_MS as well, so a
 * lost interrupt only slows a transfer down.
 */
int fpgray_wait_done(struct fpgray_card *c, bool to_card, u32 i, bool spin,
		     unsigned long deadline)
{
	struct fpg_dma_table *t = to_card ? c->rd_table : c->wr_table;
	u32 done;
	int ret;

	if (spin)
		spin_done(c, to_card, i);
	for (;;) {
		if (is_done(c, to_card, i))
			break;
		if (READ_ONCE(c->dead))
			return -ENODEV;
		ret = engine_error(c);
		if (ret)
			return ret;
		/* the transfer has started: a restart would repeat it */
		if (signal_pending(current))
			return -EINTR;
		if (time_after(jiffies, deadline))
			return -ETIMEDOUT;
		if (c->use_irq) {
			long r = wait_event_interruptible_timeout(c->wq,
				is_done(c, to_card, i) || READ_ONCE(c->dead) ||
				irq_failed(c),
				msecs_to_jiffies(FPGRAY_POLL_SLICE_MS));
			if (r < 0)
				return -EINTR;
		} else {
			usleep_range(10, 50);
		}
	}
	dma_rmb();
	done = le32_to_cpu(READ_ONCE(t->done[i]));
	return (done & FPG_DONE_ERROR) ? -EIO : 0;
}

/*
 * Reset the card (thesis 4.5): the engine is stopped first, so nothing is
 * in flight when the card forgets its state; then acknowledge, settle, and
 * set the rings up again.
 */
int fpgray_reset_card(struct fpgray_card *c)
{
	u32 ack;

	quiesce(c);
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
