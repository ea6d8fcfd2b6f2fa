// SPDX-License-Identifier: GPL-2.0
/*
 * fpgray.ko: PCI driver for the FPGRay ray-tracing accelerator.
 *
 * One character device per card (/dev/fpgray0, /dev/fpgray1, ...). The
 * card structure is reference counted: open handles keep it alive after
 * the card is removed, and every call on it then fails with -ENODEV.
 */
#include <linux/fs.h>
#include <linux/idr.h>
#include <linux/module.h>
#include <linux/slab.h>

#include "fpgray_drv.h"
#include "fpgray_alloc.h"

unsigned int fpgray_timeout_ms = 10000;
module_param_named(timeout_ms, fpgray_timeout_ms, uint, 0644);
MODULE_PARM_DESC(timeout_ms, "default transfer timeout in ms (10000)");

bool fpgray_poll;
module_param_named(poll, fpgray_poll, bool, 0444);
MODULE_PARM_DESC(poll, "poll the done words instead of using interrupts");

int fpgray_zerocopy = -1;
module_param_named(zerocopy, fpgray_zerocopy, int, 0644);
MODULE_PARM_DESC(zerocopy, "DMA straight from the caller's pinned pages (1), through coherent bounce periods (0), or by the transfer's size (-1, default: pinned from 64 KiB)");

static dev_t fpgray_devt;
static struct class *fpgray_class;
/*
 * A minor is allocated for the whole life of a card's device and cdev
 * (freed only after both are gone, so a concurrent probe never reuses a
 * name still in sysfs); fpgray_cards[] is what open() may find, and is
 * cleared first on removal.
 */
static DEFINE_IDA(fpgray_minors);
static DEFINE_MUTEX(fpgray_cards_lock);	/* fpgray_cards[] */
static struct fpgray_card *fpgray_cards[FPGRAY_MAX_CARDS];

void fpgray_card_release(struct kref *ref)
{
	kfree(container_of(ref, struct fpgray_card, ref));
}

static int fpgray_open(struct inode *inode, struct file *f)
{
	unsigned int minor = iminor(inode);
	struct fpgray_file *fp;
	struct fpgray_card *c;

	if (minor >= FPGRAY_MAX_CARDS)
		return -ENODEV;
	fp = kzalloc(sizeof(*fp), GFP_KERNEL);
	if (!fp)
		return -ENOMEM;
	mutex_lock(&fpgray_cards_lock);
	c = fpgray_cards[minor];
	if (c)
		kref_get(&c->ref);
	mutex_unlock(&fpgray_cards_lock);
	if (!c) {
		kfree(fp);
		return -ENODEV;
	}
	if (fpgray_alloc_open(c)) {
		kref_put(&c->ref, fpgray_card_release);
		kfree(fp);
		return -ENOMEM;
	}
	fp->card = c;
	spin_lock_init(&fp->cfg_lock);
	f->private_data = fp;
	return 0;
}

static int fpgray_release(struct inode *inode, struct file *f)
{
	struct fpgray_file *fp = f->private_data;

	fpgray_alloc_release(fp->card, f);
	kref_put(&fp->card->ref, fpgray_card_release);
	kfree(fp);
	return 0;
}

static const struct file_operations fpgray_fops = {
	.owner = THIS_MODULE,
	.open = fpgray_open,
	.release = fpgray_release,
	.unlocked_ioctl = fpgray_ioctl,
	.compat_ioctl = compat_ptr_ioctl,
	.llseek = noop_llseek,
};

static int fpgray_setup_irq(struct fpgray_card *c)
{
	struct pci_dev *pdev = c->pdev;
	int ret;

	if (fpgray_poll)
		return 0;
	ret = pci_alloc_irq_vectors(pdev, 1, 1, PCI_IRQ_MSI | PCI_IRQ_LEGACY);
	if (ret < 0)
		return ret;
	ret = request_irq(pci_irq_vector(pdev, 0), fpgray_irq, IRQF_SHARED,
			  FPGRAY_NAME, c);
	if (ret) {
		pci_free_irq_vectors(pdev);
		return ret;
	}
	c->use_irq = true;
	return 0;
}

static void fpgray_free_irq(struct fpgray_card *c)
{
	if (!c->use_irq)
		return;
	fpgray_wr(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK, 0);
	free_irq(pci_irq_vector(c->pdev, 0), c);
	pci_free_irq_vectors(c->pdev);
	c->use_irq = false;
}

static int fpgray_probe(struct pci_dev *pdev, const struct pci_device_id *id)
{
	struct fpgray_card *c;
	u32 magic, version;
	int ret;

	c = kzalloc(sizeof(*c), GFP_KERNEL);
	if (!c)
		return -ENOMEM;
	kref_init(&c->ref);
	mutex_init(&c->xfer_lock);
	init_rwsem(&c->remove_sem);
	spin_lock_init(&c->stats_lock);
	init_waitqueue_head(&c->wq);
	c->pdev = pdev;
	c->minor = -1;

	ret = pcim_enable_device(pdev);
	if (ret)
		goto err_free;
	ret = pcim_iomap_regions(pdev, BIT(FPG_BAR), FPGRAY_NAME);
	if (ret)
		goto err_free;
	c->bar = pcim_iomap_table(pdev)[FPG_BAR];
	ret = dma_set_mask_and_coherent(&pdev->dev, DMA_BIT_MASK(64));
	if (ret)
		ret = dma_set_mask_and_coherent(&pdev->dev, DMA_BIT_MASK(32));
	if (ret)
		goto err_free;
	pci_set_master(pdev);

	magic = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_ID));
	version = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_VERSION));
	if (magic != FPG_ID_MAGIC || (version >> 16) != FPG_VERSION_MAJOR) {
		dev_err(&pdev->dev, "not an FPGRay v%u card (id 0x%x, version 0x%x)\n",
			FPG_VERSION_MAJOR, magic, version);
		ret = -ENODEV;
		goto err_free;
	}
	c->outbuf_blocks = fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_OUTBUF_SIZE));

	ret = fpgray_dma_init(c);
	if (ret)
		goto err_free;
	ret = fpgray_setup_irq(c);
	if (ret)
		goto err_free;
	ret = ida_alloc_max(&fpgray_minors, FPGRAY_MAX_CARDS - 1, GFP_KERNEL);
	if (ret < 0)
		goto err_irq;
	c->minor = ret;

	/* from here on the card may DMA: every error path stops it again */
	fpgray_dma_setup_engine(c);
	/*
	 * A card its previous driver left mid-transfer (removed with a command
	 * half sent) would take our first command block as units: reset it.
	 */
	if (fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_STATUS)) &
	    (FPG_STATUS_ACTIVE | FPG_STATUS_PENDING | FPG_STATUS_STALLED) ||
	    fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_FINISHED))) {
		dev_info(&pdev->dev, "card busy from before: resetting it\n");
		fpgray_reset_card(c);
	}
	c->cdev = cdev_alloc();
	if (!c->cdev) {
		ret = -ENOMEM;
		goto err_engine;
	}
	c->cdev->owner = THIS_MODULE;
	c->cdev->ops = &fpgray_fops;
	ret = cdev_add(c->cdev, MKDEV(MAJOR(fpgray_devt), c->minor), 1);
	if (ret) {
		kobject_put(&c->cdev->kobj);
		goto err_engine;
	}
	c->dev = device_create_with_groups(fpgray_class, &pdev->dev,
					   MKDEV(MAJOR(fpgray_devt), c->minor), c,
					   fpgray_groups, "fpgray%d", c->minor);
	if (IS_ERR(c->dev)) {
		ret = PTR_ERR(c->dev);
		goto err_cdev;
	}
	pci_set_drvdata(pdev, c);
	mutex_lock(&fpgray_cards_lock);
	fpgray_cards[c->minor] = c;
	mutex_unlock(&fpgray_cards_lock);
	dev_info(&pdev->dev,
		 "fpgray%d: FPGRay v%u.%u at %s, functions 0x%x, %u MiB RAM, %s\n",
		 c->minor, version >> 16, version & 0xffff, pci_name(pdev),
		 fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_FUNCTIONS)),
		 fpgray_rd(c, FPG_REG_OFFSET(FPG_REG_RAM_LINES)) / (1024 * 1024 / 16),
		 c->use_irq ? (pdev->msi_enabled ? "MSI" : "INTx") : "polling");
	return 0;

err_cdev:
	cdev_del(c->cdev);
err_engine:
	/* the rings and buffers are freed by devres after we return */
	fpgray_dma_stop_engine(c);
	ida_free(&fpgray_minors, c->minor);
err_irq:
	fpgray_free_irq(c);
err_free:
	kref_put(&c->ref, fpgray_card_release);
	return ret;
}

static void fpgray_remove(struct pci_dev *pdev)
{
	struct fpgray_card *c = pci_get_drvdata(pdev);

	/* no new opens; running calls see "dead" and stop */
	mutex_lock(&fpgray_cards_lock);
	fpgray_cards[c->minor] = NULL;
	mutex_unlock(&fpgray_cards_lock);
	WRITE_ONCE(c->dead, true);
	wake_up_all(&c->wq);

	/*
	 * The class device first: device_destroy() waits for sysfs readers,
	 * which never take remove_sem, so this cannot deadlock against them.
	 */
	device_destroy(fpgray_class, MKDEV(MAJOR(fpgray_devt), c->minor));
	cdev_del(c->cdev);
	down_write(&c->remove_sem);	/* every ioctl on the card has left */
	fpgray_dma_stop_engine(c);
	fpgray_free_irq(c);
	c->bar = NULL;
	up_write(&c->remove_sem);
	ida_free(&fpgray_minors, c->minor);
	dev_info(&pdev->dev, "fpgray%d removed\n", c->minor);
	kref_put(&c->ref, fpgray_card_release);
}

static const struct pci_device_id fpgray_ids[] = {
	{ PCI_DEVICE(FPG_PCI_VENDOR_ID, FPG_PCI_DEVICE_ID) },
	{ }
};
MODULE_DEVICE_TABLE(pci, fpgray_ids);

static struct pci_driver fpgray_driver = {
	.name = FPGRAY_NAME,
	.id_table = fpgray_ids,
	.probe = fpgray_probe,
	.remove = fpgray_remove,
};

static int __init fpgray_init(void)
{
	int ret;

	ret = alloc_chrdev_region(&fpgray_devt, 0, FPGRAY_MAX_CARDS, FPGRAY_NAME);
	if (ret)
		return ret;
	fpgray_class = class_create(THIS_MODULE, FPGRAY_NAME);
	if (IS_ERR(fpgray_class)) {
		ret = PTR_ERR(fpgray_class);
		goto err_region;
	}
	ret = pci_register_driver(&fpgray_driver);
	if (ret)
		goto err_class;
	return 0;

err_class:
	class_destroy(fpgray_class);
err_region:
	unregister_chrdev_region(fpgray_devt, FPGRAY_MAX_CARDS);
	return ret;
}

static void __exit fpgray_exit(void)
{
	pci_unregister_driver(&fpgray_driver);
	class_destroy(fpgray_class);
	unregister_chrdev_region(fpgray_devt, FPGRAY_MAX_CARDS);
	ida_destroy(&fpgray_minors);
}

module_init(fpgray_init);
module_exit(fpgray_exit);

MODULE_DESCRIPTION("FPGRay ray-tracing accelerator");
MODULE_AUTHOR("fpgray maintainers");
MODULE_LICENSE("GPL");
