// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: the ioctls of include/fpgray/ioctl.h. Everything from user
 * space is checked here before the card sees it.
 */
#include <linux/fs.h>
#include <linux/uaccess.h>

#include "fpgray_drv.h"
#include "fpgray_alloc.h"
#include "fpgray/schedule.h"

/*
 * Blocks per unit of the opcodes the card knows (include/fpgray/hw.h). A
 * write pattern smaller than the opcode's would leave results on the card
 * for the next caller; a larger one would read empty words.
 */
static const struct {
	u8 op, in, out;
} fpgray_patterns[] = {
	{ FPG_OP_NOP, FPG_NOP_IN, FPG_NOP_OUT },
	{ FPG_OP_INV, FPG_INV_IN, FPG_INV_OUT },
	{ FPG_OP_LOAD, FPG_LOAD_IN, FPG_LOAD_OUT },
	{ FPG_OP_STORE, FPG_STORE_IN, FPG_STORE_OUT },
	{ FPG_OP_CHGSCN, FPG_CHGSCN_IN, FPG_CHGSCN_OUT },
	{ FPG_OP_KDINT, FPG_KDINT_IN, FPG_KDINT_OUT },
	{ FPG_OP_KDINTB, FPG_KDINTB_IN, FPG_KDINTB_OUT },
	{ FPG_OP_KDOCC, FPG_KDOCC_IN, FPG_KDOCC_OUT },
	{ FPG_OP_TRAV, FPG_TRAV_IN, FPG_TRAV_OUT },
	{ FPG_OP_INTERTRI, FPG_INTERTRI_IN, FPG_INTERTRI_OUT },
	{ FPG_OP_INTERTRIB, FPG_INTERTRIB_IN, FPG_INTERTRIB_OUT },
	{ FPG_OP_INTERS, FPG_INTERS_IN, FPG_INTERS_OUT },
};

/*
 * A known opcode must use its own patterns. An unknown one is the card's
 * to refuse (FPG_ERR_BAD_COMMAND fails the transfer with -EIO), so new
 * operations need no driver change.
 */
static bool patterns_fit(const struct fpgray_transfer *t)
{
	u32 op = FPG_CMD_OPCODE(t->command);
	int i;

	for (i = 0; i < ARRAY_SIZE(fpgray_patterns); i++)
		if (fpgray_patterns[i].op == op)
			return t->read_pattern == fpgray_patterns[i].in &&
			       t->write_pattern == fpgray_patterns[i].out;
	return true;
}

/* Does a 64-bit user pointer or size survive this kernel's unsigned long? */
static bool fits_ulong(u64 v)
{
	return v == (unsigned long)v;
}

/*
 * Arguments of a transfer: reserved fields, schedule, user buffers.
 * card_error is an output: whatever it holds on input is ignored.
 */
static int check_transfer(struct fpgray_card *c, const struct fpgray_transfer *t)
{
	struct fpg_sched s;
	u64 in_bytes, out_bytes;

	if (t->flags || t->rsvd[0] || t->rsvd[1])
		return -EINVAL;
	if (fpg_sched_init(&s, t->command, t->read_pattern, t->write_pattern,
			   t->offset, c->outbuf_blocks) != FPG_SCHED_OK)
		return -EINVAL;
	if (!patterns_fit(t))
		return -EINVAL;
	in_bytes = (s.in_blocks - 1) * 16;
	out_bytes = s.out_blocks * 16;
	/* 32-bit kernels: sizes beyond 4 GiB cannot be user buffers */
	if (!fits_ulong(in_bytes) || !fits_ulong(out_bytes))
		return -EINVAL;
	/* buffers are arrays of 16-byte blocks */
	if ((in_bytes && (t->src & 15)) || (out_bytes && (t->dst & 15)))
		return -EINVAL;
	if ((in_bytes && !t->src) || (out_bytes && !t->dst))
		return -EFAULT;
	if (!fits_ulong(t->src) || !fits_ulong(t->dst))
		return -EFAULT;
	/*
	 * Only the range is checked here; whether the memory is mapped is
	 * found when it is copied or pinned (-EFAULT then).
	 */
	if (in_bytes && !access_ok(u64_to_user_ptr(t->src), in_bytes))
		return -EFAULT;
	if (out_bytes && !access_ok(u64_to_user_ptr(t->dst), out_bytes))
		return -EFAULT;
	return 0;
}

/*
 * Take the card for a transfer or a reset. Nothing has happened yet if
 * the wait is interrupted, so the call may be restarted. A card removed
 * while we waited is not touched.
 */
static int lock_card(struct fpgray_card *c, struct file *f)
{
	if (f->f_flags & O_NONBLOCK) {
		if (!mutex_trylock(&c->xfer_lock))
			return -EBUSY;
	} else if (mutex_lock_interruptible(&c->xfer_lock)) {
		return -ERESTARTSYS;
	}
	if (READ_ONCE(c->dead)) {
		mutex_unlock(&c->xfer_lock);
		return -ENODEV;
	}
	return 0;
}

static long do_transfer(struct fpgray_card *c, struct file *f,
			struct fpgray_transfer *t)
{
	long ret = lock_card(c, f);

	if (ret)
		return ret;
	ret = fpgray_transfer(c, t);
	mutex_unlock(&c->xfer_lock);
	return ret;
}

static long ioctl_info(struct fpgray_card *c, void __user *arg)
{
	struct fpgray_info in = {
		.abi_version = FPGRAY_ABI_VERSION,
		.hw_version = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_VERSION)),
		.functions = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_FUNCTIONS)),
		.ram_lines = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_RAM_LINES)),
		.outbuf_blocks = c->outbuf_blocks,
		.max_units = FPG_CMD_MAX_UNITS,
		.period_blocks = FPG_DMA_PERIOD_BLOCKS,
		.resets = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_RESETS)),
	};

	return copy_to_user(arg, &in, sizeof(in)) ? -EFAULT : 0;
}

static long ioctl_read_reg(struct fpgray_card *c, void __user *arg)
{
	struct fpgray_reg r;

	if (copy_from_user(&r, arg, sizeof(r)))
		return -EFAULT;
	/*
	 * FPGRayIF's registers and the timing block after them (an untimed
	 * card answers the empty word there)
	 */
	if (r.rsvd || r.word < FPG_REG_WORD_BASE || r.word > FPG_REG_TM_LAST)
		return -EINVAL;
	/* no lock: register reads work while a transfer runs */
	r.value = fpgray_rd(c, FPG_REG_OFFSET(r.word));
	return copy_to_user(arg, &r, sizeof(r)) ? -EFAULT : 0;
}

static long ioctl_transfer(struct fpgray_card *c, struct file *f,
			   void __user *arg)
{
	struct fpgray_transfer t;
	long ret;

	if (copy_from_user(&t, arg, sizeof(t)))
		return -EFAULT;
	ret = check_transfer(c, &t);
	if (ret)
		return ret;
	t.card_error = 0;
	ret = do_transfer(c, f, &t);
	if (copy_to_user(&((struct fpgray_transfer __user *)arg)->card_error,
			 &t.card_error, sizeof(t.card_error)))
		return ret ? ret : -EFAULT;
	return ret;
}

static long ioctl_configure(struct fpgray_file *fp, void __user *arg)
{
	struct fpgray_transfer t;
	long ret;

	if (copy_from_user(&t, arg, sizeof(t)))
		return -EFAULT;
	ret = check_transfer(fp->card, &t);
	if (ret)
		return ret;
	t.card_error = 0;
	spin_lock(&fp->cfg_lock);
	fp->cfg = t;
	fp->configured = true;
	spin_unlock(&fp->cfg_lock);
	return 0;
}

static long ioctl_run(struct fpgray_file *fp, struct file *f)
{
	struct fpgray_transfer t;
	bool configured;

	/* one whole configuration, never half of two */
	spin_lock(&fp->cfg_lock);
	configured = fp->configured;
	t = fp->cfg;
	spin_unlock(&fp->cfg_lock);
	if (!configured)
		return -EINVAL;
	/*
	 * CONFIGURE checked the arguments; memory unmapped since then is
	 * found when the transfer copies or pins it.
	 */
	return do_transfer(fp->card, f, &t);
}

static long ioctl_reset(struct fpgray_card *c, struct file *f)
{
	long ret = lock_card(c, f);

	if (ret)
		return ret;
	ret = fpgray_reset_card(c);
	mutex_unlock(&c->xfer_lock);
	return ret;
}

long fpgray_ioctl(struct file *f, unsigned int cmd, unsigned long arg)
{
	struct fpgray_file *fp = f->private_data;
	struct fpgray_card *c = fp->card;
	void __user *uarg = (void __user *)arg;
	long ret;

	down_read(&c->remove_sem);
	if (READ_ONCE(c->dead)) {
		up_read(&c->remove_sem);
		return -ENODEV;
	}
	switch (cmd) {
	case FPGRAY_IOC_INFO:
		ret = ioctl_info(c, uarg);
		break;
	case FPGRAY_IOC_READ_REG:
		ret = ioctl_read_reg(c, uarg);
		break;
	case FPGRAY_IOC_TRANSFER:
		ret = ioctl_transfer(c, f, uarg);
		break;
	case FPGRAY_IOC_CONFIGURE:
		ret = ioctl_configure(fp, uarg);
		break;
	case FPGRAY_IOC_RUN:
		ret = ioctl_run(fp, f);
		break;
	case FPGRAY_IOC_RESET:
		ret = ioctl_reset(c, f);
		break;
	case FPGRAY_IOC_ALLOC:
	case FPGRAY_IOC_FREE:
		ret = fpgray_alloc_ioctl(c, f, cmd, uarg);
		break;
	default:
		ret = -ENOTTY;
		break;
	}
	up_read(&c->remove_sem);
	return ret;
}
