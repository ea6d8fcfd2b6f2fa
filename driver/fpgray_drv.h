/* SPDX-License-Identifier: GPL-2.0 */
/*
 * fpgray.ko: driver for the FPGRay ray-tracing accelerator (PCI
 * 1172:f9a7). Internal declarations shared by the driver's files.
 */
#ifndef FPGRAY_DRV_H
#define FPGRAY_DRV_H

#include <linux/cdev.h>
#include <linux/device.h>
#include <linux/kref.h>
#include <linux/mutex.h>
#include <linux/pci.h>
#include <linux/rwsem.h>
#include <linux/spinlock.h>
#include <linux/wait.h>

#include "fpgray/hw.h"
#include "fpgray/ioctl.h"
#include "fpgray/schedule.h"

#define FPGRAY_NAME		"fpgray"
#define FPGRAY_MAX_CARDS	16
#define FPGRAY_SLOTS		32	/* bounce periods per direction: two batches */
#define FPGRAY_MAX_BATCH	64	/* periods per direction and batch */

struct fpgray_stats {
	u64 transfers;
	u64 blocks_in;
	u64 blocks_out;
	u64 timeouts;
	u64 interrupted;
	u64 errors;
};

/* Schedule steps posted and rung together, completed together. */
struct fpgray_batch {
	u32 nrd, nwr;			/* periods per direction */
	u32 drd, dwr;			/* descriptors per direction */
	u32 last_rd, last_wr;		/* their last descriptors */
	u32 base;			/* first slot of the source's buffers */
	bool one_irq;			/* only the write side interrupts */
	struct fpg_period outs[FPGRAY_MAX_BATCH];
};

struct fpgray_card {
	struct kref ref;
	struct pci_dev *pdev;
	void __iomem *bar;
	int minor;
	struct cdev *cdev;
	struct device *dev;		/* the /dev/fpgrayN class device */

	/*
	 * ioctls: read; remove(): write, after the class device (and so
	 * every sysfs attribute) is gone. sysfs never takes it: device_destroy()
	 * waits for running show()s, which would deadlock against a writer.
	 */
	struct rw_semaphore remove_sem;
	struct mutex xfer_lock;		/* one transfer at a time, in order */
	wait_queue_head_t wq;		/* interrupt or removal */
	bool dead;			/* removed: every call fails -ENODEV */
	bool use_irq;
	u32 irq_seen;			/* IRQ_STATUS bits since the last wait */

	/* coherent DMA memory */
	struct fpg_dma_table *rd_table, *wr_table;
	dma_addr_t rd_table_dma, wr_table_dma;
	void *rd_buf[FPGRAY_SLOTS], *wr_buf[FPGRAY_SLOTS];
	dma_addr_t rd_buf_dma[FPGRAY_SLOTS], wr_buf_dma[FPGRAY_SLOTS];
	u32 rd_next, wr_next;		/* next descriptor index */

	/* the transfer loop's two batches in flight (under xfer_lock) */
	struct fpgray_batch batch[2];

	u32 outbuf_blocks;
	spinlock_t stats_lock;		/* sysfs reads never wait for a transfer */
	struct fpgray_stats stats;	/* under stats_lock */
};

/* per open handle: the thesis' two-step configure/run */
struct fpgray_file {
	struct fpgray_card *card;
	spinlock_t cfg_lock;		/* CONFIGURE and RUN from two threads */
	bool configured;
	struct fpgray_transfer cfg;
};

static inline u32 fpgray_rd(struct fpgray_card *c, u32 off)
{
	return ioread32(c->bar + off);
}

static inline void fpgray_wr(struct fpgray_card *c, u32 off, u32 val)
{
	iowrite32(val, c->bar + off);
}

/* fpgray_dma.c: the DMA engine (rings, doorbells, completion, reset) */
int fpgray_dma_init(struct fpgray_card *c);
void fpgray_dma_setup_engine(struct fpgray_card *c);
void fpgray_dma_stop_engine(struct fpgray_card *c);
int fpgray_reset_card(struct fpgray_card *c);
u32 fpgray_post_desc(struct fpgray_card *c, bool to_card, dma_addr_t addr,
		     u32 bytes);
void fpgray_ring(struct fpgray_card *c, bool to_card, u32 last, bool irq);
int fpgray_wait_done(struct fpgray_card *c, bool to_card, u32 i, bool spin,
		     unsigned long deadline);
irqreturn_t fpgray_irq(int irq, void *data);

/*
 * A period source: where the pages of a transfer's DMA periods come from.
 * fpgray_xfer.c runs the one batch loop (post, ring, wait) over either.
 */
struct fpgray_xfer;

struct fpgray_period_source {
	const char *name;
	u32 max_batch;		/* periods per direction and batch (slots) */
	u32 max_desc;		/* descriptors a period may need */
	/* before the first period: pin and map, or nothing */
	int (*prepare)(struct fpgray_xfer *x);
	/* descriptors of one period; return the index of the last one */
	int (*post_in)(struct fpgray_xfer *x, const struct fpg_period *p,
		       u32 slot, u32 *last);
	int (*post_out)(struct fpgray_xfer *x, const struct fpg_period *p,
			u32 slot, u32 *last);
	/* after its batch completed: the period's results to the caller */
	int (*finish_out)(struct fpgray_xfer *x, const struct fpg_period *p,
			  u32 slot);
	/* after the engine is stopped: unmap and unpin */
	void (*release)(struct fpgray_xfer *x);
};

struct fpgray_xfer {
	struct fpgray_card *c;
	const struct fpg_sched *s;
	const struct fpgray_transfer *t;
	void *priv;			/* the source's state */
};

extern const struct fpgray_period_source fpgray_bounce_source;
extern const struct fpgray_period_source fpgray_pinned_source;

/* fpgray_xfer.c: one transfer, whatever the source */
int fpgray_transfer(struct fpgray_card *c, struct fpgray_transfer *t);

long fpgray_ioctl(struct file *f, unsigned int cmd, unsigned long arg);
extern const struct attribute_group *fpgray_groups[];

void fpgray_card_release(struct kref *ref);

extern unsigned int fpgray_timeout_ms;
extern bool fpgray_poll;
extern int fpgray_zerocopy;

#endif /* FPGRAY_DRV_H */
