/* SPDX-License-Identifier: GPL-2.0 */
/*
 * fpgray.ko: the card's scene slots and RAM lines, handed out to open
 * files (FPGRAY_IOC_ALLOC, FPGRAY_IOC_FREE) and taken back on close.
 */
#ifndef FPGRAY_ALLOC_H
#define FPGRAY_ALLOC_H

#include <linux/fs.h>

struct fpgray_card;

/* open: the file becomes a user of the card's table (-ENOMEM) */
int fpgray_alloc_open(struct fpgray_card *c);
/* release: everything the file holds goes back */
void fpgray_alloc_release(struct fpgray_card *c, struct file *f);
long fpgray_alloc_ioctl(struct fpgray_card *c, struct file *f,
			unsigned int cmd, void __user *arg);

#endif /* FPGRAY_ALLOC_H */
