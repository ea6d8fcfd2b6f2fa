// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: the ioctls of include/fpgray/ioctl.h. Everything from user
 * space is checked here before the card sees it.
 */
#include <linux/fs.h>
#include <linux/uaccess.h>

#include "fpgray_drv.h"
#include "fpgray/schedule.h"

/* Arguments of a transfer: reserved fields, schedule, user buffers. */
static int check_transfer(struct fpgray_card *c, const struct fpgray_transfer *t)
{
	struct fpg_sched s;
	u64 in_bytes, out_bytes;

	if (t->flags || t->rsvd[0] || t->rsvd[1] || t->card_error)
		return -EINVAL;
	if (fpg_sched_init(&s, t->command, t->read_pattern, t->write_pattern,
			   t->offset, c->outbuf_blocks) != FPG_SCHED_OK)
		return -EINVAL;
	in_bytes = (s.in_blocks - 1) * 16;
	out_bytes = s.out_blocks * 16;
	/* buffers are arrays of 16-byte blocks */
	if ((in_bytes && (t->src & 15)) || (out_bytes && (t->dst & 15)))
		return -EINVAL;
	if ((in_bytes && !t->src) || (out_bytes && !t->dst))
		return -EFAULT;
	if (in_bytes && !access_ok(u64_to_user_ptr(t->src), in_bytes))
		return -EFAULT;
	if (out_bytes && !access_ok(u64_to_user_ptr(t->dst), out_bytes))
		return -EFAULT;
	return 0;
}

static int lock_card(struct fpgray_card *c, struct file *f)
{
	if (f->f_flags & O_NONBLOCK)
		return mutex_trylock(&c->xfer_lock) ? 0 : -EBUSY;
	return mutex_lock_interruptible(&c->xfer_lock) ? -EINTR : 0;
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
	if (r.rsvd || r.word < FPG_REG_WORD_BASE || r.word > FPG_REG_LAST)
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
	fp->cfg = t;
	fp->configured = true;
	return 0;
}

static long ioctl_run(struct fpgray_file *fp, struct file *f)
{
	struct fpgray_transfer t = fp->cfg;

	if (!fp->configured)
		return -EINVAL;
	/* the buffers may have been unmapped since CONFIGURE */
	if (check_transfer(fp->card, &t))
		return -EFAULT;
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
	default:
		ret = -ENOTTY;
		break;
	}
	up_read(&c->remove_sem);
	return ret;
}
