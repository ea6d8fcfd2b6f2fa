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

	/*
	 * No lock: remove() destroys this device, which waits for running
	 * show()s, before it tears the card down; the BAR is mapped here.
	 */
	if (READ_ONCE(c->dead))
		return -ENODEV;
	return sysfs_emit(buf, "0x%x\n", fpgray_rd(c, FPG_REG_OFFSET(word)));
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

	/* a consistent snapshot that never waits for a transfer */
	spin_lock(&c->stats_lock);
	s = c->stats;
	spin_unlock(&c->stats_lock);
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
