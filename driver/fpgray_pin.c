// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: the zero-copy transfer path (module parameter zerocopy=1).
 * The caller's pages are pinned and mapped as scatter-gather lists
 * (contiguous pages merged); each DMA period becomes one descriptor per
 * contiguous run. Only the command block, the padding of the last input
 * period and the cropped tail of the last output period go through the
 * coherent buffers. Periods, order and batching are those of the bounce
 * path (fpgray_dma.c).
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
	ret = sg_alloc_table_from_pages(&p->sgt, p->pages, n, offset_in_page(uaddr),
					bytes, GFP_KERNEL);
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

/* A cursor over the DMA segments of a mapped table. */
struct cursor {
	struct scatterlist *sg;
	u64 off;
};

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
static void post_user(struct fpgray_card *c, bool to_card, struct cursor *cur,
		      u32 bytes, u32 *last, u32 *count)
{
	while (bytes) {
		dma_addr_t a;
		u32 n = take(cur, bytes, &a);

		*last = fpgray_post_desc(c, to_card, a, n);
		(*count)++;
		bytes -= n;
	}
}

/*
 * Descriptors each side may use in a batch: a period takes at most one per
 * page it touches plus the command or padding one.
 */
#define PIN_MAX_DESC_PER_PERIOD	((FPG_DMA_PERIOD_BYTES / PAGE_SIZE) + 2)

int fpgray_run_pinned(struct fpgray_card *c, const struct fpg_sched *s,
		      const struct fpgray_transfer *t, unsigned long deadline)
{
	struct fpg_sched_iter it = { 0, 0, 0 };
	u64 in_bytes = (s->in_blocks - 1) * 16, out_bytes = s->out_blocks * 16;
	struct pinned src, dst;
	struct cursor rc, wc;
	struct fpg_period rd, wr;
	struct fpg_cmd_block *cmd = c->rd_buf[0];
	dma_addr_t zeros = c->rd_buf_dma[1], scratch = c->wr_buf_dma[0];
	bool more = true;
	u32 slots;
	int ret;

	ret = pin(c, &src, t->src, in_bytes, DMA_TO_DEVICE);
	if (ret)
		return ret;
	ret = pin(c, &dst, t->dst, out_bytes, DMA_FROM_DEVICE);
	if (ret) {
		unpin(c, &src);
		return ret;
	}
	memset(c->rd_buf[1], 0, FPG_DMA_PERIOD_BYTES);
	memset(cmd, 0, sizeof(*cmd));
	cmd->command = cpu_to_le32(t->command);
	cmd->arg = cpu_to_le32(t->arg);
	rc.sg = src.sgt.sgl;
	rc.off = 0;
	wc.sg = dst.sgt.sgl;
	wc.off = 0;

	slots = min_t(u32, FPG_DMA_TABLE_ENTRIES / PIN_MAX_DESC_PER_PERIOD,
		      c->outbuf_blocks / FPG_DMA_PERIOD_BLOCKS);
	slots = slots > 1 ? slots - 1 : 1;
	while (more) {
		u32 nrd = 0, nwr = 0, drd = 0, dwr = 0, last_rd = 0, last_wr = 0;

		while (nrd < slots && nwr < slots) {
			more = fpg_sched_next(s, &it, &rd, &wr);
			if (!more)
				break;
			if (rd.active) {
				u32 data = rd.data_blocks;

				if (rd.first_block == 0) {
					last_rd = fpgray_post_desc(c, true, c->rd_buf_dma[0], 16);
					drd++;
					data--;
				}
				post_user(c, true, &rc, data * 16, &last_rd, &drd);
				if (rd.data_blocks < FPG_DMA_PERIOD_BLOCKS) {
					u32 pad = FPG_DMA_PERIOD_BLOCKS - rd.data_blocks;

					last_rd = fpgray_post_desc(c, true, zeros, pad * 16);
					drd++;
				}
				nrd++;
			}
			if (wr.active) {
				post_user(c, false, &wc, wr.data_blocks * 16, &last_wr,
					  &dwr);
				if (wr.data_blocks < FPG_DMA_PERIOD_BLOCKS) {
					u32 crop = FPG_DMA_PERIOD_BLOCKS - wr.data_blocks;

					last_wr = fpgray_post_desc(c, false, scratch, crop * 16);
					dwr++;
				}
				nwr++;
			}
		}
		if (!drd && !dwr)
			break;
		if (drd)
			fpgray_ring(c, true, last_rd);
		if (dwr)
			fpgray_ring(c, false, last_wr);
		if (drd) {
			ret = fpgray_wait_done(c, true, last_rd, deadline);
			if (ret)
				break;
			c->stats.blocks_in += (u64)nrd * FPG_DMA_PERIOD_BLOCKS;
		}
		if (dwr) {
			ret = fpgray_wait_done(c, false, last_wr, deadline);
			if (ret)
				break;
			c->stats.blocks_out += (u64)nwr * FPG_DMA_PERIOD_BLOCKS;
		}
	}
	unpin(c, &dst);
	unpin(c, &src);
	return ret;
}
