/*
 * FPGRay ray-tracing accelerator, PCI device
 *
 * A thin adapter: BAR0, a read and a write DMA descriptor controller over
 * guest memory, MSI/INTx and the watchdog's clock around the card model
 * of emulator/core (all card behaviour lives there). The device is
 * specified in docs/device.md of the fpgray project.
 *
 * DMA and intersection work run on a worker thread: the big lock is taken
 * only around guest-memory accesses and interrupt updates, so a long batch
 * never stalls the vCPUs or the main loop.
 *
 * SPDX-License-Identifier: MIT
 */

#include "qemu/osdep.h"
#include "qemu/units.h"
#include "qemu/log.h"
#include "qemu/main-loop.h"
#include "qemu/module.h"
#include "qemu/rcu.h"
#include "qemu/thread.h"
#include "qemu/timer.h"
#include "qapi/error.h"
#include "hw/pci/pci.h"
#include "hw/pci/msi.h"
#include "hw/qdev-properties.h"
#include "migration/vmstate.h"
#include "qom/object.h"

#include "fpgray_core/fpgray_card.h"

#define TYPE_FPGRAY "fpgray"
OBJECT_DECLARE_SIMPLE_TYPE(FPGRayState, FPGRAY)

#define FPGRAY_WDT_TICK_MS 100
#define DESC_ID(dd) (((dd).ctrl & FPG_DESC_ID_MASK) >> FPG_DESC_ID_SHIFT)

typedef struct FPGRayDma {
    uint64_t table;
    uint32_t size;        /* entries in the ring */
    uint32_t last_ptr;    /* last index rung */
    uint32_t ctrl;
    uint32_t status;
    uint64_t err_addr;
    uint32_t completed;
    uint32_t blocks;
    uint32_t head;        /* next descriptor to run */
    uint32_t queued;      /* descriptors rung, not yet run */
    /* the write controller's descriptor being filled */
    bool busy;
    struct fpg_dma_desc cur;
    uint32_t have;        /* blocks of cur already taken from the card */
} FPGRayDma;

struct FPGRayState {
    PCIDevice pdev;
    MemoryRegion mmio;

    QemuMutex lock;       /* the card and everything below */
    QemuCond cond;        /* work for the worker */
    QemuThread worker;
    bool stopping;
    uint64_t epoch;       /* bumped by aborts and resets */

    struct fpg_card *card;
    FPGRayDma rd, wr;
    uint32_t irq_status, irq_mask;
    uint32_t irq_raise;   /* bits to signal, collected under lock */
    QEMUTimer wdt_timer;

    /* fault injection, armed by properties; a reset disarms the one-shots */
    bool hang_armed;
    bool hung;
    uint32_t drop_irqs;
    bool corrupt_armed;

    /* properties */
    uint32_t prop_functions;
    uint32_t prop_ram_mib;
    uint32_t prop_outbuf;
    uint32_t prop_threads;
    uint32_t prop_delay_us;
    bool prop_hang;
    uint32_t prop_drop_irqs;
    bool prop_corrupt;

    /* one period each: a write descriptor may wait half-filled while
     * read descriptors bring the input it needs */
    uint8_t rd_buf[FPG_DMA_PERIOD_BYTES];
    uint8_t wr_buf[FPG_DMA_PERIOD_BYTES];
};

/* ------------------------------------------------------------------ */
/* interrupts                                                          */
/* ------------------------------------------------------------------ */

/* Called with the BQL held. */
static void fpgray_update_irq(FPGRayState *s, uint32_t new_bits)
{
    PCIDevice *pdev = &s->pdev;

    s->irq_status |= new_bits;
    if (msi_enabled(pdev)) {
        if (new_bits & s->irq_mask) {
            if (s->drop_irqs) {
                s->drop_irqs--;
                return;
            }
            msi_notify(pdev, 0);
        }
        return;
    }
    if ((new_bits & s->irq_mask) && s->drop_irqs) {
        s->drop_irqs--;
        s->irq_status &= ~new_bits;
        return;
    }
    pci_set_irq(pdev, (s->irq_status & s->irq_mask) != 0);
}

/* ------------------------------------------------------------------ */
/* DMA controllers                                                     */
/* ------------------------------------------------------------------ */

static void fpgray_dma_abort(FPGRayState *s, FPGRayDma *d)
{
    d->queued = 0;
    d->head = 0;
    d->busy = false;
    d->have = 0;
    d->status = 0;
    d->err_addr = 0;
}

/* The card reset itself (command or watchdog): abort both controllers. */
static void fpgray_card_reset_hook(void *opaque, int by_watchdog)
{
    FPGRayState *s = opaque;

    fpgray_dma_abort(s, &s->rd);
    fpgray_dma_abort(s, &s->wr);
    s->epoch++;
    s->hung = false;
    s->hang_armed = false;
    s->corrupt_armed = false;
    if (by_watchdog) {
        s->irq_raise |= FPG_IRQ_WATCHDOG;
    }
}

/*
 * Halt the controller on an error: record it, complete the head
 * descriptor with the error code (best effort: the table itself may be
 * what failed) and raise the error interrupt. Called with the lock held.
 */
static bool fpgray_guest_rw(FPGRayState *s, uint64_t addr, void *buf,
                            uint32_t len, bool write, MemTxResult *res);

static void fpgray_dma_fail(FPGRayState *s, FPGRayDma *d, uint32_t code,
                            uint64_t addr, uint32_t irq, uint32_t id)
{
    uint32_t done = cpu_to_le32(FPG_DONE_VALID | FPG_DONE_ERROR |
                                (code << FPG_DONE_ECODE_SHIFT) | id);
    uint64_t at = d->table + (uint64_t)d->head * 4;
    MemTxResult r;

    d->status = FPG_DMA_STATUS_ERROR | (code << FPG_DMA_STATUS_ECODE_SHIFT);
    d->err_addr = addr;
    d->busy = false;
    d->queued = 0;
    fpg_card_raise_error(s->card, FPG_ERR_DMA);
    s->irq_raise |= irq;
    if (code != FPG_DMA_E_TABLE && d->size) {
        fpgray_guest_rw(s, at, &done, 4, true, &r);
    }
}

static bool window_range_ok(uint64_t off, uint32_t bytes)
{
    return off < FPG_WINDOW_SIZE && bytes <= FPG_WINDOW_SIZE - off;
}

static bool desc_ok(const struct fpg_dma_desc *dd)
{
    return dd->bytes >= 16 && dd->bytes <= FPG_DMA_PERIOD_BYTES &&
           !(dd->bytes % 16) && !dd->rsvd[0] && !dd->rsvd[1];
}

/*
 * Guest-memory access for the worker: drop the device lock, take the BQL.
 * Returns false if an abort or reset happened meanwhile (the work is void).
 */
static bool fpgray_guest_rw(FPGRayState *s, uint64_t addr, void *buf,
                            uint32_t len, bool write, MemTxResult *res)
{
    /* the device lock is dropped: never hold it while taking the BQL */
    uint64_t epoch = s->epoch;

    qemu_mutex_unlock(&s->lock);
    qemu_mutex_lock_iothread();
    if (write) {
        *res = pci_dma_write(&s->pdev, addr, buf, len);
    } else {
        *res = pci_dma_read(&s->pdev, addr, buf, len);
    }
    qemu_mutex_unlock_iothread();
    qemu_mutex_lock(&s->lock);
    return epoch == s->epoch;
}

static bool fpgray_fetch_desc(FPGRayState *s, FPGRayDma *d,
                              struct fpg_dma_desc *dd)
{
    uint64_t at = d->table + offsetof(struct fpg_dma_table, desc) +
                  (uint64_t)d->head * sizeof(*dd);
    MemTxResult r;

    if (!fpgray_guest_rw(s, at, dd, sizeof(*dd), false, &r)) {
        return false;
    }
    if (r != MEMTX_OK) {
        fpgray_dma_fail(s, d, FPG_DMA_E_TABLE, at,
                        d == &s->rd ? FPG_IRQ_RD_ERROR : FPG_IRQ_WR_ERROR, 0);
        return false;
    }
    dd->src_lo = le32_to_cpu(dd->src_lo);
    dd->src_hi = le32_to_cpu(dd->src_hi);
    dd->dst_lo = le32_to_cpu(dd->dst_lo);
    dd->dst_hi = le32_to_cpu(dd->dst_hi);
    dd->bytes = le32_to_cpu(dd->bytes);
    dd->ctrl = le32_to_cpu(dd->ctrl);
    return true;
}

/* Write the done word of the head descriptor and move on. */
static void fpgray_complete(FPGRayState *s, FPGRayDma *d,
                            const struct fpg_dma_desc *dd, uint32_t blocks)
{
    uint64_t at = d->table + (uint64_t)d->head * 4;
    uint32_t done = cpu_to_le32(FPG_DONE_VALID |
                                ((dd->ctrl & FPG_DESC_ID_MASK) >> FPG_DESC_ID_SHIFT));
    uint32_t irq = d == &s->rd ? FPG_IRQ_RD_DONE : FPG_IRQ_WR_DONE;
    MemTxResult r;

    if (s->prop_delay_us) {
        qemu_mutex_unlock(&s->lock);
        g_usleep(s->prop_delay_us);
        qemu_mutex_lock(&s->lock);
    }
    if (!fpgray_guest_rw(s, at, &done, 4, true, &r)) {
        return;
    }
    if (r != MEMTX_OK) {
        fpgray_dma_fail(s, d, FPG_DMA_E_TABLE, at,
                        d == &s->rd ? FPG_IRQ_RD_ERROR : FPG_IRQ_WR_ERROR, 0);
        return;
    }
    d->completed++;
    d->blocks += blocks;
    d->head = (d->head + 1) % d->size;
    d->queued--;
    d->busy = false;
    d->have = 0;
    if (dd->ctrl & FPG_DESC_IRQ) {
        s->irq_raise |= irq;
    }
}

/* One host-to-card descriptor. Called with the lock held. */
static bool fpgray_run_rd(FPGRayState *s)
{
    FPGRayDma *d = &s->rd;
    struct fpg_dma_desc dd;
    uint64_t src, win;
    MemTxResult r;

    if (!fpgray_fetch_desc(s, d, &dd)) {
        return true;
    }
    src = ((uint64_t)dd.src_hi << 32) | dd.src_lo;
    win = ((uint64_t)dd.dst_hi << 32) | dd.dst_lo;
    if (!desc_ok(&dd)) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: bad read descriptor %u\n",
                      d->head);
        fpgray_dma_fail(s, d, FPG_DMA_E_LENGTH, src, FPG_IRQ_RD_ERROR,
                        DESC_ID(dd));
        return true;
    }
    if (!window_range_ok(win, dd.bytes)) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: read descriptor %u targets "
                      "window offset 0x%" PRIx64 " +%u\n", d->head, win,
                      dd.bytes);
        fpgray_dma_fail(s, d, FPG_DMA_E_WINDOW, win, FPG_IRQ_RD_ERROR,
                        DESC_ID(dd));
        return true;
    }
    if (!fpgray_guest_rw(s, src, s->rd_buf, dd.bytes, false, &r)) {
        return true;
    }
    if (r != MEMTX_OK) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: read descriptor %u: host "
                      "address 0x%" PRIx64 " not readable\n", d->head, src);
        fpgray_dma_fail(s, d, FPG_DMA_E_HOST_ADDR, src, FPG_IRQ_RD_ERROR,
                        DESC_ID(dd));
        return true;
    }
    fpg_card_write(s->card, (const struct fpg_block *)s->rd_buf, dd.bytes / 16);
    fpgray_complete(s, d, &dd, dd.bytes / 16);
    return true;
}

/*
 * Fill the card-to-host descriptor at the head as far as the card has
 * results. Returns true if it made progress.
 */
static bool fpgray_run_wr(FPGRayState *s)
{
    FPGRayDma *d = &s->wr;
    uint64_t dst, win;
    size_t got, need;
    MemTxResult r;

    if (!d->busy) {
        if (!fpgray_fetch_desc(s, d, &d->cur)) {
            return true;
        }
        dst = ((uint64_t)d->cur.dst_hi << 32) | d->cur.dst_lo;
        win = ((uint64_t)d->cur.src_hi << 32) | d->cur.src_lo;
        if (!desc_ok(&d->cur)) {
            qemu_log_mask(LOG_GUEST_ERROR, "fpgray: bad write descriptor %u\n",
                          d->head);
            fpgray_dma_fail(s, d, FPG_DMA_E_LENGTH, dst, FPG_IRQ_WR_ERROR,
                            DESC_ID(d->cur));
            return true;
        }
        if (!window_range_ok(win, d->cur.bytes)) {
            qemu_log_mask(LOG_GUEST_ERROR, "fpgray: write descriptor %u reads "
                          "window offset 0x%" PRIx64 "\n", d->head, win);
            fpgray_dma_fail(s, d, FPG_DMA_E_WINDOW, win, FPG_IRQ_WR_ERROR,
                            DESC_ID(d->cur));
            return true;
        }
        d->busy = true;
        d->have = 0;
    }
    need = d->cur.bytes / 16;
    got = fpg_card_read(s->card, (struct fpg_block *)s->wr_buf + d->have,
                        need - d->have);
    d->have += got;
    if (d->have < need) {
        return got > 0; /* the rest waits for input */
    }
    if (s->corrupt_armed) {
        s->corrupt_armed = false;
        s->wr_buf[0] ^= 0xff;
    }
    dst = ((uint64_t)d->cur.dst_hi << 32) | d->cur.dst_lo;
    if (!fpgray_guest_rw(s, dst, s->wr_buf, d->cur.bytes, true, &r)) {
        return true;
    }
    if (r != MEMTX_OK) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: write descriptor %u: host "
                      "address 0x%" PRIx64 " not writable\n", d->head, dst);
        fpgray_dma_fail(s, d, FPG_DMA_E_HOST_ADDR, dst, FPG_IRQ_WR_ERROR,
                        DESC_ID(d->cur));
        return true;
    }
    fpgray_complete(s, d, &d->cur, need);
    return true;
}

/* Raise what the worker collected; called without the device lock. */
static void fpgray_flush_irqs(FPGRayState *s)
{
    uint32_t bits;

    qemu_mutex_lock(&s->lock);
    bits = s->irq_raise;
    s->irq_raise = 0;
    qemu_mutex_unlock(&s->lock);
    if (bits) {
        qemu_mutex_lock_iothread();
        fpgray_update_irq(s, bits);
        qemu_mutex_unlock_iothread();
    }
}

static void *fpgray_worker(void *opaque)
{
    FPGRayState *s = opaque;

    rcu_register_thread();
    qemu_mutex_lock(&s->lock);
    while (!s->stopping) {
        bool progress = false;

        if (s->hang_armed && (s->rd.queued || s->wr.queued)) {
            /* fault injection: the card hangs on its next transfer */
            s->hung = true;
            fpg_card_set_stalled(s->card, 1);
        }
        if (!s->hung) {
            bool rd_ok = s->rd.queued && !(s->rd.status & FPG_DMA_STATUS_ERROR);

            /* flow control, as the card's bus would apply it: no new input
             * while the output buffer cannot take another period and the
             * host has a write descriptor waiting to drain it */
            if (rd_ok && s->wr.queued &&
                fpg_card_read_register(s->card, FPG_REG_FINISHED) +
                FPG_DMA_PERIOD_BLOCKS > s->prop_outbuf) {
                rd_ok = false;
            }
            if (rd_ok) {
                progress |= fpgray_run_rd(s);
            }
            if (s->wr.queued && !(s->wr.status & FPG_DMA_STATUS_ERROR)) {
                progress |= fpgray_run_wr(s);
            }
        }
        if (s->irq_raise) {
            qemu_mutex_unlock(&s->lock);
            fpgray_flush_irqs(s);
            qemu_mutex_lock(&s->lock);
        }
        if (!progress && !s->stopping) {
            qemu_cond_wait(&s->cond, &s->lock);
        }
    }
    qemu_mutex_unlock(&s->lock);
    rcu_unregister_thread();
    return NULL;
}

/* ------------------------------------------------------------------ */
/* MMIO                                                                */
/* ------------------------------------------------------------------ */

static uint32_t fpgray_dma_reg_read(FPGRayDma *d, hwaddr reg)
{
    switch (reg) {
    case FPG_DMA_TABLE_LO:
        return (uint32_t)d->table;
    case FPG_DMA_TABLE_HI:
        return (uint32_t)(d->table >> 32);
    case FPG_DMA_TABLE_SIZE:
        return d->size;
    case FPG_DMA_LAST_PTR:
        return d->last_ptr;
    case FPG_DMA_CTRL:
        return d->ctrl;
    case FPG_DMA_STATUS:
        return d->status | ((d->queued || d->busy) ? FPG_DMA_STATUS_BUSY : 0);
    case FPG_DMA_ERR_ADDR_LO:
        return (uint32_t)d->err_addr;
    case FPG_DMA_ERR_ADDR_HI:
        return (uint32_t)(d->err_addr >> 32);
    case FPG_DMA_COMPLETED:
        return d->completed;
    case FPG_DMA_BLOCKS:
        return d->blocks;
    default:
        return FPG_EMPTY_WORD;
    }
}

static void fpgray_dma_reg_write(FPGRayState *s, FPGRayDma *d, hwaddr reg,
                                 uint32_t val)
{
    bool idle = !d->queued && !d->busy;
    uint32_t last, more;

    switch (reg) {
    case FPG_DMA_TABLE_LO:
    case FPG_DMA_TABLE_HI:
    case FPG_DMA_TABLE_SIZE:
        if (!idle) {
            qemu_log_mask(LOG_GUEST_ERROR,
                          "fpgray: DMA table changed while busy: ignored\n");
            return;
        }
        if (reg == FPG_DMA_TABLE_LO) {
            d->table = (d->table & ~0xffffffffull) | (val & ~63u);
        } else if (reg == FPG_DMA_TABLE_HI) {
            d->table = (d->table & 0xffffffffull) | ((uint64_t)val << 32);
        } else if (val >= 1 && val <= FPG_DMA_TABLE_ENTRIES) {
            d->size = val;
            d->head = 0;
        } else {
            qemu_log_mask(LOG_GUEST_ERROR, "fpgray: DMA table size %u\n", val);
        }
        return;
    case FPG_DMA_CTRL:
        if (val & FPG_DMA_CTRL_ABORT) {
            fpgray_dma_abort(s, d);
            s->epoch++;
        }
        d->ctrl = val & FPG_DMA_CTRL_ENABLE;
        return;
    case FPG_DMA_LAST_PTR:
        if (!(d->ctrl & FPG_DMA_CTRL_ENABLE) || !d->size || val >= d->size ||
            (d->status & FPG_DMA_STATUS_ERROR)) {
            qemu_log_mask(LOG_GUEST_ERROR, "fpgray: doorbell %u ignored "
                          "(disabled, halted or out of the ring)\n", val);
            return;
        }
        /* queue everything after the last queued descriptor up to val */
        last = d->queued ? (d->head + d->queued - 1) % d->size
                         : (d->head + d->size - 1) % d->size;
        more = (val + d->size - last) % d->size;
        if (!more) {
            more = d->queued ? 0 : d->size;
        }
        if (d->queued + more > d->size) {
            fpgray_dma_fail(s, d, FPG_DMA_E_TABLE, d->table,
                            d == &s->rd ? FPG_IRQ_RD_ERROR : FPG_IRQ_WR_ERROR, 0);
            return;
        }
        d->queued += more;
        d->last_ptr = val;
        qemu_cond_signal(&s->cond);
        return;
    default:
        return;
    }
}

static uint64_t fpgray_mmio_read(void *opaque, hwaddr addr, unsigned size)
{
    FPGRayState *s = opaque;
    uint32_t val;

    qemu_mutex_lock(&s->lock);
    if (addr >= FPG_DMA_RD_OFFSET && addr < FPG_DMA_RD_OFFSET + 0x100) {
        val = fpgray_dma_reg_read(&s->rd, addr - FPG_DMA_RD_OFFSET);
    } else if (addr >= FPG_DMA_WR_OFFSET && addr < FPG_DMA_WR_OFFSET + 0x100) {
        val = fpgray_dma_reg_read(&s->wr, addr - FPG_DMA_WR_OFFSET);
    } else if (addr == FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS) {
        val = s->irq_status;
    } else if (addr == FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK) {
        val = s->irq_mask;
    } else {
        val = fpg_card_mmio_read(s->card, (uint32_t)addr);
    }
    qemu_mutex_unlock(&s->lock);
    return val;
}

static void fpgray_mmio_write(void *opaque, hwaddr addr, uint64_t val,
                              unsigned size)
{
    FPGRayState *s = opaque;
    uint32_t raise;

    qemu_mutex_lock(&s->lock);
    if (addr >= FPG_DMA_RD_OFFSET && addr < FPG_DMA_RD_OFFSET + 0x100) {
        fpgray_dma_reg_write(s, &s->rd, addr - FPG_DMA_RD_OFFSET, val);
    } else if (addr >= FPG_DMA_WR_OFFSET && addr < FPG_DMA_WR_OFFSET + 0x100) {
        fpgray_dma_reg_write(s, &s->wr, addr - FPG_DMA_WR_OFFSET, val);
    } else if (addr == FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS) {
        s->irq_status &= ~(uint32_t)val;
    } else if (addr == FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK) {
        s->irq_mask = val & FPG_IRQ_ALL;
    } else {
        fpg_card_mmio_write(s->card, (uint32_t)addr, val);
    }
    raise = s->irq_raise;
    s->irq_raise = 0;
    qemu_mutex_unlock(&s->lock);
    fpgray_update_irq(s, raise); /* BQL held: we are in an MMIO handler */
}

static const MemoryRegionOps fpgray_mmio_ops = {
    .read = fpgray_mmio_read,
    .write = fpgray_mmio_write,
    .endianness = DEVICE_LITTLE_ENDIAN,
    .valid = {
        .min_access_size = 4,
        .max_access_size = 4,
        .unaligned = false,
    },
    .impl = {
        .min_access_size = 4,
        .max_access_size = 4,
    },
};

/* ------------------------------------------------------------------ */
/* watchdog clock                                                      */
/* ------------------------------------------------------------------ */

static void fpgray_wdt_tick(void *opaque)
{
    FPGRayState *s = opaque;
    int64_t now = qemu_clock_get_ns(QEMU_CLOCK_VIRTUAL);
    uint32_t raise;

    qemu_mutex_lock(&s->lock);
    fpg_card_tick(s->card, (uint64_t)now);
    raise = s->irq_raise;
    s->irq_raise = 0;
    qemu_mutex_unlock(&s->lock);
    fpgray_update_irq(s, raise);
    timer_mod(&s->wdt_timer, qemu_clock_get_ms(QEMU_CLOCK_VIRTUAL) +
              FPGRAY_WDT_TICK_MS);
}

/* ------------------------------------------------------------------ */
/* QOM                                                                 */
/* ------------------------------------------------------------------ */

static void fpgray_arm_faults(FPGRayState *s)
{
    s->hang_armed = s->prop_hang;
    s->hung = false;
    s->drop_irqs = s->prop_drop_irqs;
    s->corrupt_armed = s->prop_corrupt;
}

static void fpgray_realize(PCIDevice *pdev, Error **errp)
{
    FPGRayState *s = FPGRAY(pdev);
    struct fpg_card_config cfg;

    fpg_card_config_default(&cfg);
    cfg.functions = s->prop_functions;
    cfg.ram_lines = (uint64_t)s->prop_ram_mib * MiB / 16;
    cfg.outbuf_blocks = s->prop_outbuf;
    cfg.threads = s->prop_threads;
    if (s->prop_ram_mib < 1 || s->prop_ram_mib > 65535) {
        error_setg(errp, "fpgray: ram-mib must be 1 .. 65535");
        return;
    }
    s->card = fpg_card_new(&cfg, (uint64_t)qemu_clock_get_ns(QEMU_CLOCK_VIRTUAL));
    if (!s->card) {
        error_setg(errp, "fpgray: functions, outbuf (16 .. 2^24 blocks) or "
                   "threads (1 .. 256) out of range, or out of memory");
        return;
    }
    fpg_card_set_reset_hook(s->card, fpgray_card_reset_hook, s);

    pci_config_set_interrupt_pin(pdev->config, 1);
    if (msi_init(pdev, 0, 1, true, false, errp)) {
        fpg_card_free(s->card);
        s->card = NULL;
        return;
    }
    fpgray_arm_faults(s);
    qemu_mutex_init(&s->lock);
    qemu_cond_init(&s->cond);
    qemu_thread_create(&s->worker, "fpgray", fpgray_worker, s,
                       QEMU_THREAD_JOINABLE);
    timer_init_ms(&s->wdt_timer, QEMU_CLOCK_VIRTUAL, fpgray_wdt_tick, s);
    timer_mod(&s->wdt_timer, qemu_clock_get_ms(QEMU_CLOCK_VIRTUAL) +
              FPGRAY_WDT_TICK_MS);
    memory_region_init_io(&s->mmio, OBJECT(s), &fpgray_mmio_ops, s,
                          "fpgray-mmio", FPG_BAR_SIZE);
    pci_register_bar(pdev, FPG_BAR, PCI_BASE_ADDRESS_SPACE_MEMORY, &s->mmio);
}

static void fpgray_exit(PCIDevice *pdev)
{
    FPGRayState *s = FPGRAY(pdev);

    qemu_mutex_lock(&s->lock);
    s->stopping = true;
    s->epoch++;
    qemu_cond_signal(&s->cond);
    qemu_mutex_unlock(&s->lock);
    /* the worker may wait for the BQL we hold: let it finish */
    qemu_mutex_unlock_iothread();
    qemu_thread_join(&s->worker);
    qemu_mutex_lock_iothread();
    timer_del(&s->wdt_timer);
    fpg_card_free(s->card);
    s->card = NULL;
    qemu_cond_destroy(&s->cond);
    qemu_mutex_destroy(&s->lock);
    msi_uninit(pdev);
}

static void fpgray_reset(DeviceState *dev)
{
    FPGRayState *s = FPGRAY(dev);

    qemu_mutex_lock(&s->lock);
    s->rd.ctrl = s->wr.ctrl = 0;
    s->rd.size = s->wr.size = 0;
    s->rd.table = s->wr.table = 0;
    s->irq_status = 0;
    s->irq_mask = 0;
    s->irq_raise = 0;
    /* a machine reset is a power cycle of the card */
    fpg_card_power_cycle(s->card);
    s->irq_raise = 0;
    fpgray_arm_faults(s);
    qemu_mutex_unlock(&s->lock);
}

static Property fpgray_properties[] = {
    DEFINE_PROP_UINT32("functions", FPGRayState, prop_functions, FPG_FN_ALL),
    DEFINE_PROP_UINT32("ram-mib", FPGRayState, prop_ram_mib, 256),
    DEFINE_PROP_UINT32("outbuf", FPGRayState, prop_outbuf,
                       FPG_OUTBUF_BLOCKS_DEFAULT),
    DEFINE_PROP_UINT32("threads", FPGRayState, prop_threads, 1),
    DEFINE_PROP_UINT32("fault-delay-us", FPGRayState, prop_delay_us, 0),
    DEFINE_PROP_BOOL("fault-hang", FPGRayState, prop_hang, false),
    DEFINE_PROP_UINT32("fault-drop-irqs", FPGRayState, prop_drop_irqs, 0),
    DEFINE_PROP_BOOL("fault-corrupt", FPGRayState, prop_corrupt, false),
    DEFINE_PROP_END_OF_LIST(),
};

static const VMStateDescription vmstate_fpgray = {
    .name = TYPE_FPGRAY,
    .unmigratable = 1, /* card RAM and in-flight rays live in the model */
};

static void fpgray_class_init(ObjectClass *klass, void *data)
{
    DeviceClass *dc = DEVICE_CLASS(klass);
    PCIDeviceClass *k = PCI_DEVICE_CLASS(klass);

    k->realize = fpgray_realize;
    k->exit = fpgray_exit;
    k->vendor_id = FPG_PCI_VENDOR_ID;
    k->device_id = FPG_PCI_DEVICE_ID;
    k->subsystem_vendor_id = FPG_PCI_SUBVENDOR_ID;
    k->subsystem_id = FPG_PCI_SUBDEVICE_ID;
    k->revision = FPG_PCI_REVISION;
    k->class_id = FPG_PCI_CLASS >> 8;
    dc->desc = "FPGRay ray-tracing accelerator";
    dc->reset = fpgray_reset;
    dc->vmsd = &vmstate_fpgray;
    device_class_set_props(dc, fpgray_properties);
    set_bit(DEVICE_CATEGORY_MISC, dc->categories);
}

static void fpgray_register_types(void)
{
    static InterfaceInfo interfaces[] = {
        { INTERFACE_CONVENTIONAL_PCI_DEVICE },
        { },
    };
    static const TypeInfo fpgray_info = {
        .name          = TYPE_FPGRAY,
        .parent        = TYPE_PCI_DEVICE,
        .instance_size = sizeof(FPGRayState),
        .class_init    = fpgray_class_init,
        .interfaces    = interfaces,
    };

    type_register_static(&fpgray_info);
}

type_init(fpgray_register_types)
