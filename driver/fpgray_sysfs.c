// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: sysfs attributes of /sys/class/fpgray/fpgrayN: the card's
 * registers, the driver's transfer statistics and, on a timed card, the
 * card's own statistics in timing/.
 */
#include <linux/device.h>
#include <linux/spinlock.h>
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

/*
 * timing/: the statistics of a timed card (hw.h FPG_REG_TM_*, thesis
 * 5.3.1-5.3.2, docs/driver.md). The cycle counts exist on every timed
 * design, the rest on the thesis' "s" designs only; an untimed card has
 * none of them.
 */

/* CYCLES_HI is latched by the read of CYCLES_LO: one reader at a time */
static DEFINE_SPINLOCK(fpgray_cycles_latch);

static ssize_t show_tm(struct device *dev, char *buf, u32 word, bool centi)
{
	struct fpgray_card *c = dev_get_drvdata(dev);
	u32 v;

	if (READ_ONCE(c->dead))
		return -ENODEV;
	v = fpgray_rd(c, FPG_REG_OFFSET(word));
	if (centi)	/* 1/100 cycle or 1/100 percent */
		return sysfs_emit(buf, "%u.%02u\n", v / 100, v % 100);
	return sysfs_emit(buf, "%u\n", v);
}

#define FPGRAY_TM_ATTR(name, word, centi)				\
static ssize_t name##_show(struct device *dev,				\
			   struct device_attribute *attr, char *buf)	\
{									\
	return show_tm(dev, buf, word, centi);				\
}									\
static DEVICE_ATTR_RO(name)

FPGRAY_TM_ATTR(last_transfer_cycles, FPG_REG_TM_LAST_CYCLES, false);
FPGRAY_TM_ATTR(last_kdintersect_cycles, FPG_REG_TM_LAST_KD, false);
FPGRAY_TM_ATTR(raw_latency, FPG_REG_TM_RAW_AVG, true);
FPGRAY_TM_ATTR(output_latency, FPG_REG_TM_OUT_AVG, true);
FPGRAY_TM_ATTR(cache_latency, FPG_REG_TM_CACHE_LAT, true);
FPGRAY_TM_ATTR(ram_latency, FPG_REG_TM_RAM_LAT, true);
FPGRAY_TM_ATTR(hit_rate, FPG_REG_TM_HIT_AVG, true);
FPGRAY_TM_ATTR(max_in_flight, FPG_REG_TM_IN_FLIGHT, false);
FPGRAY_TM_ATTR(newray_stalls, FPG_REG_TM_NEWRAY_STALLS, false);
FPGRAY_TM_ATTR(stack_stalls, FPG_REG_TM_STACK_STALLS, false);
FPGRAY_TM_ATTR(fetch_stalls, FPG_REG_TM_FETCH_STALLS, false);
FPGRAY_TM_ATTR(overflows, FPG_REG_TM_OVERFLOWS, false);

static ssize_t design_show(struct device *dev, struct device_attribute *attr,
			   char *buf)
{
	struct fpgray_card *c = dev_get_drvdata(dev);
	u32 st;

	if (READ_ONCE(c->dead))
		return -ENODEV;
	st = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_TM_STATUS));
	return sysfs_emit(buf, "traversal %u\nintersect %u\nstatistics %u\n",
			  (st >> FPG_TM_STATUS_TRAV_SHIFT) & 0xff,
			  (st >> FPG_TM_STATUS_ISECT_SHIFT) & 0xff,
			  !!(st & FPG_TM_STATUS_STATS));
}
static DEVICE_ATTR_RO(design);

static ssize_t cycles_show(struct device *dev, struct device_attribute *attr,
			   char *buf)
{
	struct fpgray_card *c = dev_get_drvdata(dev);
	u64 v;

	if (READ_ONCE(c->dead))
		return -ENODEV;
	spin_lock(&fpgray_cycles_latch);
	v = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_TM_CYCLES_LO));
	v |= (u64)fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_TM_CYCLES_HI)) << 32;
	spin_unlock(&fpgray_cycles_latch);
	return sysfs_emit(buf, "%llu\n", v);
}
static DEVICE_ATTR_RO(cycles);

/* one line per fetcher: kind (nf, nfp, pif, pf), instance, hit rate in % */
static ssize_t fetchers_show(struct device *dev, struct device_attribute *attr,
			     char *buf)
{
	static const char * const kinds[] = { "nf", "nfp", "pif", "pf" };
	struct fpgray_card *c = dev_get_drvdata(dev);
	u32 n, i, w, kind, rate;
	ssize_t len = 0;

	if (READ_ONCE(c->dead))
		return -ENODEV;
	n = min_t(u32, fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_TM_FETCHERS)), 64);
	for (i = 0; i < n; i++) {
		w = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_TM_FETCHER + i));
		kind = w >> FPG_TM_FETCHER_KIND_SHIFT;
		rate = w & FPG_TM_FETCHER_RATE_MASK;
		len += sysfs_emit_at(buf, len, "%s %u %u.%02u\n",
				     kind < ARRAY_SIZE(kinds) ? kinds[kind] : "?",
				     (w >> FPG_TM_FETCHER_INST_SHIFT) & 0xff,
				     rate / 100, rate % 100);
	}
	return len;
}
static DEVICE_ATTR_RO(fetchers);

static struct attribute *fpgray_timing_attrs[] = {
	&dev_attr_design.attr,
	&dev_attr_cycles.attr,
	&dev_attr_last_transfer_cycles.attr,
	&dev_attr_last_kdintersect_cycles.attr,
	&dev_attr_raw_latency.attr,
	&dev_attr_output_latency.attr,
	&dev_attr_cache_latency.attr,
	&dev_attr_ram_latency.attr,
	&dev_attr_hit_rate.attr,
	&dev_attr_max_in_flight.attr,
	&dev_attr_newray_stalls.attr,
	&dev_attr_stack_stalls.attr,
	&dev_attr_fetch_stalls.attr,
	&dev_attr_overflows.attr,
	&dev_attr_fetchers.attr,
	NULL,
};

/*
 * The card's design is fixed (synthesized): read once, when the device is
 * created (the BAR is mapped and the card identified by then).
 */
static umode_t fpgray_timing_visible(struct kobject *kobj,
				     struct attribute *attr, int n)
{
	struct fpgray_card *c = dev_get_drvdata(kobj_to_dev(kobj));
	u32 st = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_TM_STATUS));

	if (st == FPG_EMPTY_WORD || !(st & FPG_TM_STATUS_TIMED))
		return 0;
	if (attr == &dev_attr_design.attr || attr == &dev_attr_cycles.attr ||
	    attr == &dev_attr_last_transfer_cycles.attr ||
	    st & FPG_TM_STATUS_STATS)
		return attr->mode;
	return 0;
}

static const struct attribute_group fpgray_timing_group = {
	.name = "timing",
	.attrs = fpgray_timing_attrs,
	.is_visible = fpgray_timing_visible,
};

const struct attribute_group *fpgray_groups[] = {
	&fpgray_group,
	&fpgray_timing_group,
	NULL,
};
