// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: sysfs attributes of /sys/class/fpgray/fpgrayN: the card's
 * registers and the driver's transfer statistics.
 */
#include <linux/device.h>
#include <linux/sysfs.h>

#include "fpgray_drv.h"

static ssize_t show_reg(struct device *dev, char *buf, u32 word)
{
	struct fpgray_card *c = dev_get_drvdata(dev);
	ssize_t n;

	down_read(&c->remove_sem);
	if (READ_ONCE(c->dead))
		n = -ENODEV;
	else
		n = sysfs_emit(buf, "0x%x\n", fpgray_rd(c, FPG_REG_OFFSET(word)));
	up_read(&c->remove_sem);
	return n;
}

#define FPGRAY_REG_ATTR(name, word)					\
static ssize_t name##_show(struct device *dev,				\
			   struct device_attribute *attr, char *buf)	\
{									\
	return show_reg(dev, buf, word);				\
}									\
static DEVICE_ATTR_RO(name)

FPGRAY_REG_ATTR(functions, FPG_REG_FUNCTIONS);
FPGRAY_REG_ATTR(resets, FPG_REG_RESETS);
FPGRAY_REG_ATTR(finished, FPG_REG_FINISHED);
FPGRAY_REG_ATTR(error, FPG_REG_ERROR);
FPGRAY_REG_ATTR(ram_lines, FPG_REG_RAM_LINES);

static ssize_t stats_show(struct device *dev, struct device_attribute *attr,
			  char *buf)
{
	struct fpgray_card *c = dev_get_drvdata(dev);
	struct fpgray_stats s;

	/* a consistent snapshot: the counters change under xfer_lock */
	if (mutex_lock_interruptible(&c->xfer_lock))
		return -EINTR;
	s = c->stats;
	mutex_unlock(&c->xfer_lock);
	return sysfs_emit(buf,
			  "transfers %llu\nblocks_in %llu\nblocks_out %llu\ntimeouts %llu\ninterrupted %llu\nerrors %llu\n",
			  s.transfers, s.blocks_in, s.blocks_out, s.timeouts,
			  s.interrupted, s.errors);
}
static DEVICE_ATTR_RO(stats);

static struct attribute *fpgray_attrs[] = {
	&dev_attr_functions.attr,
	&dev_attr_resets.attr,
	&dev_attr_finished.attr,
	&dev_attr_error.attr,
	&dev_attr_ram_lines.attr,
	&dev_attr_stats.attr,
	NULL,
};

static const struct attribute_group fpgray_group = {
	.attrs = fpgray_attrs,
};

const struct attribute_group *fpgray_groups[] = {
	&fpgray_group,
	NULL,
};
