// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: the pinned period source (module parameter zerocopy=1). The
 * caller's pages are pinned and mapped as scatter-gather lists (contiguous
 * pages merged); each period becomes one descriptor per contiguous run.
 * Only the command block, the padding of the last input period and the
 * cropped tail of the last output period go through coherent buffers.
 * The pages are released only after the batch loop has stopped the engine
 * (fpgray_xfer.c), never while the card may still write into them.
 */
#include <linux/dma-mapping.h>
#include <linux/mm.h>
#include <linux/scatterlist.h>
#include <linux/slab.h>

#include "fpgray_drv.h"
#include "fpgray/schedule.h"

struct pinned {
	struct page **pages;
	int npages;
	struct sg_table sgt;
	bool mapped;
	enum dma_data_direction dir;
};

/* A cursor over the DMA segments of a mapped table. */
struct cursor {
	struct scatterlist *sg;
	u64 off;
};

struct pinned_xfer {
	struct pinned src, dst;
	struct cursor rc, wc;
};

static void unpin(struct fpgray_card *c, struct pinned *p)
{
	if (p->mapped)
		dma_unmap_sgtable(&c->pdev->dev, &p->sgt, p->dir, 0);
	if (p->sgt.sgl)
		sg_free_table(&p->sgt);
	if (p->npages > 0)
		unpin_user_pages_dirty_lock(p->pages, p->npages,
					    p->dir == DMA_FROM_DEVICE);
	kvfree(p->pages);
	memset(p, 0, sizeof(*p));
}

static int pin(struct fpgray_card *c, struct pinned *p, u64 uaddr, u64 bytes,
	       enum dma_data_direction dir)
{
	unsigned long first = uaddr & PAGE_MASK;
	int n = (int)((PAGE_ALIGN(uaddr + bytes) - first) >> PAGE_SHIFT);
	int got, ret;

	memset(p, 0, sizeof(*p));
	p->dir = dir;
	if (!bytes)
		return 0;
	p->pages = kvmalloc_array(n, sizeof(*p->pages), GFP_KERNEL);
	if (!p->pages)
		return -ENOMEM;
	got = pin_user_pages_fast(first, n,
				  dir == DMA_FROM_DEVICE ? FOLL_WRITE : 0, p->pages);
	if (got < 0) {
		ret = got;
		goto fail;
	}
	p->npages = got;
	if (got != n) {
		ret = -EFAULT;
		goto fail;
	}
	/* merged runs no longer than the device's segment size (DMA-API) */
	ret = sg_alloc_table_from_pages_segment(&p->sgt, p->pages, n,
						offset_in_page(uaddr), bytes,
						dma_get_max_seg_size(&c->pdev->dev),
						GFP_KERNEL);
	if (ret)
		goto fail;
	ret = dma_map_sgtable(&c->pdev->dev, &p->sgt, dir, 0);
	if (ret)
		goto fail;
	p->mapped = true;
	return 0;
fail:
	unpin(c, p);
	return ret == -ENOMEM ? ret : -EFAULT;
}

/* Up to want bytes contiguous in bus space at the cursor; advances it. */
static u32 take(struct cursor *cur, u32 want, dma_addr_t *addr)
{
	u64 left = sg_dma_len(cur->sg) - cur->off;
	u32 n = (u32)min_t(u64, want, left);

	*addr = sg_dma_address(cur->sg) + cur->off;
	cur->off += n;
	if (cur->off == sg_dma_len(cur->sg)) {
		cur->sg = sg_next(cur->sg);
		cur->off = 0;
	}
	return n;
}

/* Descriptors for `bytes` of user memory at the cursor. */
static int post_user(struct fpgray_card *c, bool to_card, struct cursor *cur,
		     u32 bytes, u32 *last)
{
	while (bytes) {
		dma_addr_t a;
		u32 n;

		/* the schedule never asks for more than was mapped */
		if (WARN_ON_ONCE(!cur->sg))
			return -EIO;
		n = take(cur, bytes, &a);
		*last = fpgray_post_desc(c, to_card, a, n);
		bytes -= n;
	}
	return 0;
}

static int pinned_prepare(struct fpgray_xfer *x)
{
	struct fpgray_card *c = x->c;
	const struct fpgray_transfer *t = x->t;
	struct fpg_cmd_block *cmd = c->rd_buf[0];
	struct pinned_xfer *px;
	int ret;

	px = kzalloc(sizeof(*px), GFP_KERNEL);
	if (!px)
		return -ENOMEM;
	ret = pin(c, &px->src, t->src, (x->s->in_blocks - 1) * 16, DMA_TO_DEVICE);
	if (ret)
		goto err_free;
	ret = pin(c, &px->dst, t->dst, x->s->out_blocks * 16, DMA_FROM_DEVICE);
	if (ret)
		goto err_src;
	px->rc.sg = px->src.sgt.sgl;
	px->wc.sg = px->dst.sgt.sgl;
	/* coherent helpers: the command block, zero padding */
	memset(cmd, 0, sizeof(*cmd));
	cmd->command = cpu_to_le32(t->command);
	cmd->arg = cpu_to_le32(t->arg);
	memset(c->rd_buf[1], 0, FPG_DMA_PERIOD_BYTES);
	x->priv = px;
	return 0;

err_src:
	unpin(c, &px->src);
err_free:
	kfree(px);
	return ret;
}

static int pinned_post_in(struct fpgray_xfer *x, const struct fpg_period *p,
			  u32 slot, u32 *last)
{
	struct fpgray_card *c = x->c;
	struct pinned_xfer *px = x->priv;
	u32 data = p->data_blocks;
	int ret;

	if (p->first_block == 0) {
		*last = fpgray_post_desc(c, true, c->rd_buf_dma[0], 16);
		data--;
	}
	ret = post_user(c, true, &px->rc, data * 16, last);
	if (ret)
		return ret;
	if (p->data_blocks < FPG_DMA_PERIOD_BLOCKS)
		*last = fpgray_post_desc(c, true, c->rd_buf_dma[1],
					 (FPG_DMA_PERIOD_BLOCKS - p->data_blocks) * 16);
	return 0;
}

static int pinned_post_out(struct fpgray_xfer *x, const struct fpg_period *p,
			   u32 slot, u32 *last)
{
	struct fpgray_card *c = x->c;
	struct pinned_xfer *px = x->priv;
	int ret;

	ret = post_user(c, false, &px->wc, p->data_blocks * 16, last);
	if (ret)
		return ret;
	/* the cropped tail lands in a scratch buffer */
	if (p->data_blocks < FPG_DMA_PERIOD_BLOCKS)
		*last = fpgray_post_desc(c, false, c->wr_buf_dma[0],
					 (FPG_DMA_PERIOD_BLOCKS - p->data_blocks) * 16);
	return 0;
}

/* the card wrote the results straight into the caller's pages */
static int pinned_finish_out(struct fpgray_xfer *x, const struct fpg_period *p,
			     u32 slot)
{
	return 0;
}

static void pinned_release(struct fpgray_xfer *x)
{
	struct pinned_xfer *px = x->priv;

	if (!px)
		return;
	unpin(x->c, &px->dst);
	unpin(x->c, &px->src);
	kfree(px);
	x->priv = NULL;
}

/*
 * A period takes at most one descriptor per page it touches, plus the
 * command or padding one.
 */
#define PIN_MAX_DESC_PER_PERIOD	((FPG_DMA_PERIOD_BYTES / PAGE_SIZE) + 2)

const struct fpgray_period_source fpgray_pinned_source = {
	.name = "pinned",
	.max_batch = FPGRAY_MAX_BATCH,	/* the rings bound it */
	.max_desc = PIN_MAX_DESC_PER_PERIOD,
	.prepare = pinned_prepare,
	.post_in = pinned_post_in,
	.post_out = pinned_post_out,
	.finish_out = pinned_finish_out,
	.release = pinned_release,
};
