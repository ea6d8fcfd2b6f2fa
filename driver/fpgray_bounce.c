// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: the bounce period source (default, zerocopy=0). Every period
 * goes through one of the card's coherent period buffers: the input is
 * copied in before the period is posted (command block first, the last
 * period padded with zero blocks), the results are copied out after its
 * batch completed, cropped to what the caller asked for.
 */
#include <linux/dma-mapping.h>
#include <linux/uaccess.h>

#include "fpgray_drv.h"
#include "fpgray/schedule.h"

static int bounce_prepare(struct fpgray_xfer *x)
{
	return 0;
}

static int bounce_post_in(struct fpgray_xfer *x, const struct fpg_period *p,
			  u32 slot, u32 *last)
{
	struct fpgray_card *c = x->c;
	const struct fpgray_transfer *t = x->t;
	const u8 __user *src = u64_to_user_ptr(t->src);
	u8 *buf = c->rd_buf[slot];
	u32 n = p->data_blocks, skip = 0;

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
	*last = fpgray_post_desc(c, true, c->rd_buf_dma[slot], FPG_DMA_PERIOD_BYTES);
	return 0;
}

static int bounce_post_out(struct fpgray_xfer *x, const struct fpg_period *p,
			   u32 slot, u32 *last)
{
	*last = fpgray_post_desc(x->c, false, x->c->wr_buf_dma[slot],
				 FPG_DMA_PERIOD_BYTES);
	return 0;
}

static int bounce_finish_out(struct fpgray_xfer *x, const struct fpg_period *p,
			     u32 slot)
{
	u8 __user *dst = u64_to_user_ptr(x->t->dst);

	if (copy_to_user(dst + p->first_block * 16, x->c->wr_buf[slot],
			 p->data_blocks * 16))
		return -EFAULT;
	return 0;
}

static void bounce_release(struct fpgray_xfer *x)
{
}

const struct fpgray_period_source fpgray_bounce_source = {
	.name = "bounce",
	.max_batch = FPGRAY_SLOTS / 2,	/* two batches in flight */
	.max_desc = 1,
	.prepare = bounce_prepare,
	.post_in = bounce_post_in,
	.post_out = bounce_post_out,
	.finish_out = bounce_finish_out,
	.release = bounce_release,
};
