/*
 * FPGRay ray-tracing accelerator, PCI device
 *
 * A thin adapter: BAR0, a read and a write DMA descriptor controller over
 * guest memory, MSI/INTx and the watchdog's clock around the card model
 * of emulator/core (all card behaviour lives there). The device is
 * specified in docs/device.md of the fpgray project.
 *
 * Threads and locks. Only the worker thread runs the card model: DMA,
 * intersection and the application of register writes. Nothing that holds
 * the BQL (MMIO, the watchdog timer, reset, unrealize) ever waits for it:
 *
 *   card_lock  held by the worker while it uses the card, which may be
 *              seconds (a guest-chosen batch of rays). BQL holders only
 *              ever try it (a PIO load while the worker is idle).
 *   BQL        the worker takes it, after card_lock, only where QEMU needs
 *              it: an interrupt, a controller error, a DMA target that is
 *              not plain RAM (MMIO dispatch).
 *   lock       short: controller registers, the epoch, the queue of card
 *              register writes and the register snapshot; held by the
 *              worker across each copy to or from guest RAM (one period
 *              at most). Taken last.
 *
 * MMIO reads of card registers answer from a snapshot the worker publishes
 * after each step; writes to card registers are queued for the worker and
 * their visible effect (W1C, watchdog enable, the reset) applied to the
 * snapshot at once. ABORT, a DMA error, a card reset, a machine reset and
 * unplug bump the controller's epoch under the BQL and the lock; the
 * worker checks the epoch under the lock before every guest access and
 * every change of the controller's state, and holds it through each copy
 * of guest RAM (fpgray_guest_rw), so once they return no stale access is
 * in progress or can begin: work begun before them is dropped.
 *
 * The fuzzing build (CONFIG_FUZZ, QEMU's generic-fuzz) has no worker
 * thread: generic-fuzz runs each input in a forked child, which inherits
 * no threads, and runs the main loop after each of its commands, expecting
 * a device's work to be done by then. The worker's loop runs there in a
 * bottom half of the main loop, under the BQL, with the same locks taken
 * in the same order (the BQL is already held where the thread would take
 * it): one code path for both, deterministic for the fuzzer, and the DMA
 * reads reach generic-fuzz's DMA hook.
 *
 * SPDX-License-Identifier: MIT
 */

#include "qemu/osdep.h"
#include "qemu/units.h"
#include "qemu/cutils.h"
#include "qemu/log.h"
#include "qemu/main-loop.h"
#include "qemu/module.h"
#include "qemu/rcu.h"
#include "qemu/thread.h"
#include "qemu/timer.h"
#include "qapi/error.h"
#include "block/aio.h"
#include "hw/pci/pci.h"
#include "hw/pci/msi.h"
#include "hw/qdev-properties.h"
#include "migration/vmstate.h"
#include "qom/object.h"

#include "fpgray_core/fpgray_card.h"
#include "fpgray_core/timing_design.h"

#define TYPE_FPGRAY "fpgray"
OBJECT_DECLARE_SIMPLE_TYPE(FPGRayState, FPGRAY)

#define FPGRAY_WDT_TICK_MS 100
/* queued card register writes and PIO blocks while the worker is busy */
#define FPGRAY_OPS 4096
/* input fed to the card between two checks for an abort: at first (one
 * ray), and the time one piece may take before the pieces get smaller */
#define FPGRAY_FEED_BLOCKS 2
#define FPGRAY_PIECE_NS (10 * 1000 * 1000)
/* fault-delay-us above this is refused: nobody waits for hours */
#define FPGRAY_MAX_DELAY_US (10 * 1000 * 1000)
#define FPGRAY_NREGS (FPG_REG_LAST - FPG_REG_WORD_BASE + 1)
#define REG_IDX(word) ((word) - FPG_REG_WORD_BASE)
/* the timing registers (design=, docs/timing.md): a block of their own */
#define FPGRAY_NTM (FPG_REG_TM_LAST - FPG_REG_TM_BASE + 1)
#define TM_IDX(word) ((word) - FPG_REG_TM_BASE)
#define DESC_ID(dd) (((dd).ctrl & FPG_DESC_ID_MASK) >> FPG_DESC_ID_SHIFT)
/* ctrl bits 15..1 are reserved */
#define FPG_DESC_CTRL_RSVD (~(FPG_DESC_ID_MASK | FPG_DESC_IRQ))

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
    uint32_t queued;      /* descriptors rung, not yet completed */
    uint64_t epoch;       /* bumped by aborts, errors, resets (BQL held) */
    /* the write controller's descriptor being filled */
    bool busy;
    struct fpg_dma_desc cur;
    uint32_t have;        /* blocks of cur already taken from the card */
} FPGRayDma;

/* A card register write, a PIO block or an error bit, for the worker. */
typedef enum FPGRayOpKind {
    FPGRAY_OP_MMIO,   /* fpg_card_mmio_write(offset, value) */
    FPGRAY_OP_PIO,    /* a block stored through the data window */
    FPGRAY_OP_RAISE,  /* fpg_card_raise_error(value): the DMA engine's */
} FPGRayOpKind;

typedef struct FPGRayOp {
    FPGRayOpKind kind;
    uint32_t offset, value;
    struct fpg_block block;
} FPGRayOp;

/* The card registers as the guest sees them (published by the worker). */
typedef struct FPGRaySnap {
    uint32_t reg[FPGRAY_NREGS];
    uint32_t tm[FPGRAY_NTM];
    uint32_t wdt_ctrl;
} FPGRaySnap;

struct FPGRayState {
    PCIDevice pdev;
    MemoryRegion mmio;

    QemuMutex card_lock;  /* the card model */
    QemuMutex lock;       /* everything below unless noted */
    QemuCond cond;        /* work for the worker; an abort during a delay */
    QemuThread worker;
    bool stopping;        /* unplugged (BQL held) */
    bool kicked;          /* fpgray_kick() since the worker's round began */

    struct fpg_card *card;
    uint32_t wdt_timeout_ms;
    bool timed;           /* design= given: the card has its clock */
    FPGRayDma rd, wr;
    uint32_t irq_status, irq_mask;
    QEMUTimer wdt_timer;

    /* card register writes for the worker, in order */
    FPGRayOp ops[FPGRAY_OPS];
    uint32_t ops_head, ops_n;
    uint64_t ops_gen;     /* bumped by every guest write to card state */
    uint32_t ops_dropped; /* queue full: reported as ERROR.OVERFLOW */
    uint32_t pend_resets; /* commanded resets not yet applied to the card */
    bool pend_power;      /* machine reset not yet applied */
    bool tick_pending;
    uint64_t tick_ns;

    FPGRaySnap snap;
    uint32_t rays_hi_latch;
    uint32_t tm_cycles_hi_latch;
    bool reset_ack;
    /* PIO staging of the data window (section 2 of the data sheet) */
    struct fpg_block pio_in, pio_out;
    bool pio_out_valid;

    /* fault injection, armed by properties; a reset disarms the one-shots */
    bool hang_armed;
    bool hung;
    uint32_t drop_irqs;
    bool corrupt_armed;

    /* worker only */
    bool applying_reset;  /* the reset hook is for a reset we applied */
    uint64_t applied_gen; /* the guest's card writes the card reflects */
    uint32_t feed_blocks;

    /* properties */
    uint32_t prop_functions;
    uint32_t prop_ram_mib;
    uint32_t prop_outbuf;
    uint32_t prop_threads;
    uint32_t prop_delay_us;
    uint32_t prop_idle_delay_us; /* x-idle-delay-us, a debug property */
    bool prop_hang;
    uint32_t prop_drop_irqs;
    bool prop_corrupt;
    char *prop_design;    /* the card's clock: NULL or "" = untimed */

    /* worker only: one period each; a write descriptor may wait
     * half-filled while read descriptors bring the input it needs */
    uint8_t rd_buf[FPG_DMA_PERIOD_BYTES];
    uint8_t wr_buf[FPG_DMA_PERIOD_BYTES];

#ifdef CONFIG_FUZZ
    QEMUBH *work_bh;      /* the worker's loop, in the main loop */
#endif
};

/*
 * True while this thread is in the device with its lock (and the BQL)
 * held: in an MMIO handler, or the worker in an enter()ed section, where
 * it reaches guest memory that is not plain RAM. An access of a card's BAR
 * from there is DMA re-entering a device (a descriptor table, a data
 * buffer or a done word aimed at a BAR): the lock is not recursive and the
 * BQL is held, so it would freeze the VM. It is refused instead: it reads
 * all ones and writes nothing (docs/device.md, section 11).
 */
static __thread bool fpgray_inside;

static void fpgray_start_worker(FPGRayState *s);
static void fpgray_kick(FPGRayState *s);
static void fpgray_push_op(FPGRayState *s, const FPGRayOp *op);
static void fpgray_reap(void *opaque);
static void fpgray_publish(FPGRayState *s, bool finish);
static void fpgray_apply_ops(FPGRayState *s);
static void fpgray_sync(FPGRayState *s);

/* ------------------------------------------------------------------ */
/* interrupts                                                          */
/* ------------------------------------------------------------------ */

/* Called with the BQL and the lock held. */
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

static bool is_rd(FPGRayState *s, FPGRayDma *d)
{
    return d == &s->rd;
}

static uint64_t done_addr(FPGRayDma *d, uint32_t i)
{
    return d->table + offsetof(struct fpg_dma_table, done) + (uint64_t)i * 4;
}

static uint64_t desc_addr(FPGRayDma *d, uint32_t i)
{
    return d->table + offsetof(struct fpg_dma_table, desc) +
           (uint64_t)i * sizeof(struct fpg_dma_desc);
}

static void write_done(FPGRayState *s, FPGRayDma *d, uint32_t i, uint32_t w)
{
    uint32_t le = cpu_to_le32(w);

    pci_dma_write(&s->pdev, done_addr(d, i), &le, 4);
}

/*
 * Drop everything queued. With `report`, every dropped descriptor gets its
 * done word with the code ABORTED, so a driver waiting on any of them
 * learns at once. Called with the BQL and the lock held; bumps the epoch,
 * which voids the worker's work in progress.
 */
static void fpgray_dma_abort(FPGRayState *s, FPGRayDma *d, bool report)
{
    uint32_t k;

    if (report && d->size && !(d->status & FPG_DMA_STATUS_ERROR)) {
        for (k = 0; k < d->queued && k < d->size; k++) {
            uint32_t i = (d->head + k) % d->size;
            uint32_t ctrl = 0;

            if (k == 0 && d->busy) {
                ctrl = d->cur.ctrl;
            } else if (pci_dma_read(&s->pdev, desc_addr(d, i) +
                                    offsetof(struct fpg_dma_desc, ctrl),
                                    &ctrl, 4) != MEMTX_OK) {
                break;
            } else {
                ctrl = le32_to_cpu(ctrl);
            }
            write_done(s, d, i, FPG_DONE_VALID | FPG_DONE_ERROR |
                       (FPG_DMA_E_ABORTED << FPG_DONE_ECODE_SHIFT) |
                       ((ctrl & FPG_DESC_ID_MASK) >> FPG_DESC_ID_SHIFT));
        }
    }
    d->queued = 0;
    d->head = 0;
    d->busy = false;
    d->have = 0;
    d->status = 0;
    d->err_addr = 0;
    d->epoch++;
    fpgray_kick(s);
}

/*
 * Halt the controller on an error: record it, complete the head descriptor
 * with the error code (unless the table itself is what failed) and raise
 * the error interrupt. Called with the BQL and the lock held; what the
 * worker was doing on this controller is void.
 */
static void fpgray_dma_fail(FPGRayState *s, FPGRayDma *d, uint32_t code,
                            uint64_t addr, uint32_t id, bool report)
{
    FPGRayOp op = { .kind = FPGRAY_OP_RAISE, .value = FPG_ERR_DMA };

    d->status = FPG_DMA_STATUS_ERROR | (code << FPG_DMA_STATUS_ECODE_SHIFT);
    d->err_addr = addr;
    d->busy = false;
    d->queued = 0;
    d->epoch++;
    /* FPGRayIF's ERROR.DMA: visible at once, the card gets it in order */
    s->snap.reg[REG_IDX(FPG_REG_ERROR)] |= FPG_ERR_DMA;
    fpgray_push_op(s, &op);
    if (report) {
        write_done(s, d, d->head, FPG_DONE_VALID | FPG_DONE_ERROR |
                   (code << FPG_DONE_ECODE_SHIFT) | id);
    }
    fpgray_update_irq(s, is_rd(s, d) ? FPG_IRQ_RD_ERROR : FPG_IRQ_WR_ERROR);
}

/*
 * The worker takes the BQL where QEMU needs it. In the fuzzing build the
 * worker's loop runs in the main loop, which holds it already.
 */
static void fpgray_bql_lock(void)
{
#ifdef CONFIG_FUZZ
    assert(qemu_mutex_iothread_locked());
#else
    qemu_mutex_lock_iothread();
#endif
}

static void fpgray_bql_unlock(void)
{
#ifndef CONFIG_FUZZ
    qemu_mutex_unlock_iothread();
#endif
}

/*
 * The worker enters a section where it may touch guest memory: BQL, then
 * lock. False (and nothing held) if an abort, error, reset or unplug
 * happened on the controller since `epoch`: the work is void and must not
 * touch the guest.
 */
static bool fpgray_enter(FPGRayState *s, FPGRayDma *d, uint64_t epoch)
{
    fpgray_bql_lock();
    qemu_mutex_lock(&s->lock);
    if (s->stopping || d->epoch != epoch) {
        qemu_mutex_unlock(&s->lock);
        fpgray_bql_unlock();
        return false;
    }
    fpgray_inside = true;
    return true;
}

static void fpgray_leave(FPGRayState *s)
{
    fpgray_inside = false;
    qemu_mutex_unlock(&s->lock);
    fpgray_bql_unlock();
}

static bool fpgray_stale(FPGRayState *s, FPGRayDma *d, uint64_t epoch)
{
    bool stale;

    qemu_mutex_lock(&s->lock);
    stale = s->stopping || d->epoch != epoch || s->pend_resets ||
            s->pend_power;
    qemu_mutex_unlock(&s->lock);
    return stale;
}

/* Has the work of `epoch` on d become void? With the lock held. */
static bool fpgray_void(FPGRayState *s, FPGRayDma *d, uint64_t epoch)
{
    return s->stopping || d->epoch != epoch;
}

/*
 * Copy between buf and guest memory at addr if the whole range is plain
 * guest RAM; false (nothing moved) if it is anything else. With the lock
 * held and the epoch checked: the copy needs neither the BQL nor any other
 * lock, and the region cache references the flatview and the RAM region,
 * so no memory transaction can pull the pages away during the copy.
 */
static bool fpgray_ram_rw(FPGRayState *s, uint64_t addr, void *buf,
                          uint32_t len, bool to_guest)
{
    /*
     * The fuzzing build runs this under the BQL, in the main loop, so
     * generic-fuzz's DMA hook (called by the cached read) may fill it.
     */
    MemoryRegionCache cache = MEMORY_REGION_CACHE_INVALID;
    bool direct;

    direct = address_space_cache_init(&cache, pci_get_address_space(&s->pdev),
                                      addr, len, to_guest) >= len &&
             cache.ptr;
    if (direct && to_guest) {
        address_space_write_cached(&cache, 0, buf, len);
        /* dirty logging, and TCG's translations of the pages */
        address_space_cache_invalidate(&cache, 0, len);
    } else if (direct) {
        address_space_read_cached(&cache, 0, buf, len);
    }
    address_space_cache_destroy(&cache);
    return direct;
}

typedef enum FPGRayAccess {
    FPGRAY_ACC_OK,
    FPGRAY_ACC_STALE, /* the work became void: nothing was accessed */
    FPGRAY_ACC_FAULT, /* not backed by memory */
} FPGRayAccess;

/*
 * The worker's access of guest memory for controller d's work of `epoch`;
 * with card_lock held and nothing else.
 *
 * Guest RAM, where descriptor tables and data buffers live, is copied
 * without the BQL, under the lock after the check of the epoch. ABORT, the
 * reset command, a machine reset and unplug advance the epoch under the
 * lock, so they wait for one copy at most (a period: microseconds, never a
 * batch) and no access of older work begins after they return. The copy
 * needs no other lock, so an MMIO handler that holds the BQL and waits for
 * the lock cannot deadlock with it. Anything else (MMIO of another device,
 * an IOMMU, a range over a region's end) goes through pci_dma_rw under the
 * BQL, which dispatch to a device needs, with the epoch checked under it.
 */
static FPGRayAccess fpgray_guest_rw(FPGRayState *s, FPGRayDma *d,
                                    uint64_t epoch, uint64_t addr, void *buf,
                                    uint32_t len, bool to_guest)
{
    FPGRayAccess ret = FPGRAY_ACC_OK;

    qemu_mutex_lock(&s->lock);
    if (fpgray_void(s, d, epoch)) {
        ret = FPGRAY_ACC_STALE;
    } else if (!fpgray_ram_rw(s, addr, buf, len, to_guest)) {
        qemu_mutex_unlock(&s->lock);
        if (!fpgray_enter(s, d, epoch)) {
            return FPGRAY_ACC_STALE;
        }
        if (pci_dma_rw(&s->pdev, addr, buf, len,
                       to_guest ? DMA_DIRECTION_FROM_DEVICE :
                                  DMA_DIRECTION_TO_DEVICE,
                       MEMTXATTRS_UNSPECIFIED) != MEMTX_OK) {
            ret = FPGRAY_ACC_FAULT;
        }
        fpgray_leave(s);
        return ret;
    }
    qemu_mutex_unlock(&s->lock);
    return ret;
}

/* The controller halts on a descriptor (an enter()ed section by itself). */
static void fpgray_fail_at(FPGRayState *s, FPGRayDma *d, uint64_t epoch,
                           uint32_t code, uint64_t addr, uint32_t id,
                           bool report)
{
    if (fpgray_enter(s, d, epoch)) {
        fpgray_dma_fail(s, d, code, addr, id, report);
        fpgray_leave(s);
    }
}

/*
 * Fetch and check the head descriptor; with card_lock held. False if there
 * is none, the work became void or the controller halted on it.
 */
static bool fpgray_fetch_desc(FPGRayState *s, FPGRayDma *d, uint64_t epoch,
                              struct fpg_dma_desc *dd)
{
    uint64_t at, host, win;
    uint32_t head;
    bool ok;

    qemu_mutex_lock(&s->lock);
    ok = !fpgray_void(s, d, epoch) && d->queued &&
         !(d->status & FPG_DMA_STATUS_ERROR);
    /* head and table change only with the epoch while descriptors queue */
    head = d->head;
    at = desc_addr(d, head);
    qemu_mutex_unlock(&s->lock);
    if (!ok) {
        return false;
    }
    switch (fpgray_guest_rw(s, d, epoch, at, dd, sizeof(*dd), false)) {
    case FPGRAY_ACC_OK:
        break;
    case FPGRAY_ACC_STALE:
        return false;
    case FPGRAY_ACC_FAULT:
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: descriptor table at 0x%"
                      PRIx64 " not readable\n", at);
        fpgray_fail_at(s, d, epoch, FPG_DMA_E_TABLE, at, 0, false);
        return false;
    }
    dd->src_lo = le32_to_cpu(dd->src_lo);
    dd->src_hi = le32_to_cpu(dd->src_hi);
    dd->dst_lo = le32_to_cpu(dd->dst_lo);
    dd->dst_hi = le32_to_cpu(dd->dst_hi);
    dd->bytes = le32_to_cpu(dd->bytes);
    dd->ctrl = le32_to_cpu(dd->ctrl);
    dd->rsvd[0] = le32_to_cpu(dd->rsvd[0]);
    dd->rsvd[1] = le32_to_cpu(dd->rsvd[1]);
    if (is_rd(s, d)) {
        host = ((uint64_t)dd->src_hi << 32) | dd->src_lo;
        win = ((uint64_t)dd->dst_hi << 32) | dd->dst_lo;
    } else {
        host = ((uint64_t)dd->dst_hi << 32) | dd->dst_lo;
        win = ((uint64_t)dd->src_hi << 32) | dd->src_lo;
    }
    if (dd->rsvd[0] || dd->rsvd[1] || (dd->ctrl & FPG_DESC_CTRL_RSVD)) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: descriptor %u: reserved "
                      "field set\n", head);
        fpgray_fail_at(s, d, epoch, FPG_DMA_E_TABLE, at, DESC_ID(*dd), true);
        return false;
    }
    if (dd->bytes < 16 || dd->bytes > FPG_DMA_PERIOD_BYTES ||
        dd->bytes % 16) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: descriptor %u: length %u\n",
                      head, dd->bytes);
        fpgray_fail_at(s, d, epoch, FPG_DMA_E_LENGTH, host, DESC_ID(*dd),
                       true);
        return false;
    }
    if (win >= FPG_WINDOW_SIZE || dd->bytes > FPG_WINDOW_SIZE - win) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: descriptor %u: window "
                      "offset 0x%" PRIx64 " +%u\n", head, win, dd->bytes);
        fpgray_fail_at(s, d, epoch, FPG_DMA_E_WINDOW, win, DESC_ID(*dd),
                       true);
        return false;
    }
    return true;
}

/* fault-delay-us: wait before completing, unless the work becomes void. */
static void fpgray_fault_delay(FPGRayState *s, FPGRayDma *d, uint64_t epoch)
{
    int64_t end;

    if (!s->prop_delay_us) {
        return;
    }
    end = qemu_clock_get_us(QEMU_CLOCK_REALTIME) + s->prop_delay_us;
    qemu_mutex_lock(&s->lock);
    for (;;) {
        int64_t left = end - qemu_clock_get_us(QEMU_CLOCK_REALTIME);

        if (left <= 0 || s->stopping || d->epoch != epoch) {
            break;
        }
        qemu_cond_timedwait(&s->cond, &s->lock, (left + 999) / 1000);
    }
    qemu_mutex_unlock(&s->lock);
}

/* The head descriptor is done: move on. With the lock held. */
static void fpgray_advance(FPGRayDma *d, uint32_t blocks)
{
    d->completed++;
    d->blocks += blocks;
    d->head = (d->head + 1) % d->size; /* size cannot change while queued */
    d->queued--;
    d->busy = false;
    d->have = 0;
}

/*
 * Write the head descriptor's done word and move on; with card_lock held.
 * The controller state changes only here, in the same locked section as
 * the done word and after the check of the epoch: an aborted descriptor
 * never completes. A descriptor without an interrupt (all but a batch's
 * last) completes without the BQL; the interrupt needs it.
 */
static void fpgray_complete(FPGRayState *s, FPGRayDma *d, uint64_t epoch,
                            const struct fpg_dma_desc *dd, uint32_t blocks)
{
    uint32_t le = cpu_to_le32(FPG_DONE_VALID | DESC_ID(*dd));
    uint64_t at;

    /* the data reach the guest before the done word that announces them */
    smp_wmb();
    if (!(dd->ctrl & FPG_DESC_IRQ)) {
        qemu_mutex_lock(&s->lock);
        if (fpgray_void(s, d, epoch)) {
            qemu_mutex_unlock(&s->lock);
            return;
        }
        if (fpgray_ram_rw(s, done_addr(d, d->head), &le, 4, true)) {
            fpgray_advance(d, blocks);
            qemu_mutex_unlock(&s->lock);
            return;
        }
        qemu_mutex_unlock(&s->lock);
    }
    if (!fpgray_enter(s, d, epoch)) {
        return;
    }
    at = done_addr(d, d->head);
    if (pci_dma_write(&s->pdev, at, &le, 4) != MEMTX_OK) {
        fpgray_dma_fail(s, d, FPG_DMA_E_TABLE, at, 0, false);
    } else {
        fpgray_advance(d, blocks);
        if (dd->ctrl & FPG_DESC_IRQ) {
            fpgray_update_irq(s, is_rd(s, d) ? FPG_IRQ_RD_DONE
                                             : FPG_IRQ_WR_DONE);
        }
    }
    fpgray_leave(s);
}

/*
 * Give the card input in pieces, finishing the rays of each piece before
 * the next, so an abort, reset or unplug waits for one piece at most. The
 * piece adapts to what the rays cost: it starts at one ray and doubles
 * while they are cheap, up to a period, and halves down to one ray when a
 * guest chose rays that take the 2^22-step limit. Input of other commands
 * goes in whole. With card_lock held. False if the work became void.
 */
static bool fpgray_feed(FPGRayState *s, uint64_t epoch,
                        const struct fpg_block *b, size_t n)
{
    size_t at = 0;

    while (at < n) {
        uint32_t op = (fpg_card_read_register(s->card, FPG_REG_STATUS) &
                       FPG_STATUS_OPCODE_MASK) >> FPG_STATUS_OPCODE_SHIFT;
        bool rays = op == FPG_OP_KDINT || op == FPG_OP_KDINTB ||
                    op == FPG_OP_KDOCC || at == 0;
        size_t k = rays ? MIN(n - at, s->feed_blocks) : n - at;
        int64_t t0 = get_clock();
        int64_t took;

        fpg_card_write(s->card, b + at, k);
        at += k;
        /* the registers the guest reads follow a long descriptor piece by
         * piece: first as the rays start (STATUS.PENDING), then once they
         * are finished; its register writes take effect in between */
        fpgray_publish(s, false);
        fpg_card_read_register(s->card, FPG_REG_FINISHED);
        took = get_clock() - t0;
        if (!rays) {
            /* nothing that takes long: the whole descriptor at once */
        } else if (took > FPGRAY_PIECE_NS && s->feed_blocks > 2) {
            s->feed_blocks /= 2;
        } else if (took < FPGRAY_PIECE_NS / 10 &&
                   s->feed_blocks < FPG_DMA_PERIOD_BLOCKS) {
            s->feed_blocks *= 2;
        }
        fpgray_sync(s);
        if (fpgray_stale(s, &s->rd, epoch)) {
            return false;
        }
    }
    return true;
}

/*
 * Bring the card up to the guest's register writes and publish its
 * registers: before a done word, so that a driver that sees it reads the
 * registers as they are after the descriptor. With card_lock held.
 */
static void fpgray_sync(FPGRayState *s)
{
    qemu_mutex_lock(&s->lock);
    fpgray_apply_ops(s);
    qemu_mutex_unlock(&s->lock);
    fpgray_publish(s, true);
}

/* One host-to-card descriptor. With card_lock held. */
static bool fpgray_run_rd(FPGRayState *s)
{
    FPGRayDma *d = &s->rd;
    struct fpg_dma_desc dd;
    uint64_t epoch, src;

    qemu_mutex_lock(&s->lock);
    epoch = d->epoch;
    qemu_mutex_unlock(&s->lock);
    if (!fpgray_fetch_desc(s, d, epoch, &dd)) {
        return true;
    }
    src = ((uint64_t)dd.src_hi << 32) | dd.src_lo;
    switch (fpgray_guest_rw(s, d, epoch, src, s->rd_buf, dd.bytes, false)) {
    case FPGRAY_ACC_OK:
        break;
    case FPGRAY_ACC_STALE:
        return true;
    case FPGRAY_ACC_FAULT:
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: read descriptor: host "
                      "address 0x%" PRIx64 " not readable\n", src);
        fpgray_fail_at(s, d, epoch, FPG_DMA_E_HOST_ADDR, src, DESC_ID(dd),
                       true);
        return true;
    }
    if (!fpgray_feed(s, epoch, (const struct fpg_block *)s->rd_buf,
                     dd.bytes / 16)) {
        return true;
    }
    fpgray_fault_delay(s, d, epoch);
    fpgray_complete(s, d, epoch, &dd, dd.bytes / 16);
    return true;
}

/*
 * Fill the card-to-host descriptor at the head as far as the card has
 * results. With card_lock held. Returns true if it made progress.
 */
static bool fpgray_run_wr(FPGRayState *s)
{
    FPGRayDma *d = &s->wr;
    struct fpg_dma_desc dd;
    uint64_t epoch, dst;
    uint32_t need, have;
    bool busy;
    size_t got;

    qemu_mutex_lock(&s->lock);
    epoch = d->epoch;
    busy = d->busy;
    qemu_mutex_unlock(&s->lock);
    if (!busy) {
        if (!fpgray_fetch_desc(s, d, epoch, &dd)) {
            return true;
        }
        qemu_mutex_lock(&s->lock);
        if (fpgray_void(s, d, epoch)) {
            qemu_mutex_unlock(&s->lock);
            return true;
        }
        d->cur = dd;
        d->busy = true;
        d->have = 0;
        qemu_mutex_unlock(&s->lock);
    }
    qemu_mutex_lock(&s->lock);
    dd = d->cur;
    have = d->have;
    qemu_mutex_unlock(&s->lock);

    need = dd.bytes / 16;
    got = fpg_card_read(s->card, (struct fpg_block *)s->wr_buf + have,
                        need - have);
    qemu_mutex_lock(&s->lock);
    if (d->epoch != epoch) {
        qemu_mutex_unlock(&s->lock);
        return true;
    }
    d->have = have = have + got;
    if (have == need && s->corrupt_armed) {
        s->corrupt_armed = false;
        s->wr_buf[0] ^= 0xff;
    }
    qemu_mutex_unlock(&s->lock);
    if (have < need) {
        return got > 0; /* the rest waits for input */
    }

    fpgray_sync(s);
    dst = ((uint64_t)dd.dst_hi << 32) | dd.dst_lo;
    switch (fpgray_guest_rw(s, d, epoch, dst, s->wr_buf, dd.bytes, true)) {
    case FPGRAY_ACC_OK:
        break;
    case FPGRAY_ACC_STALE:
        return true;
    case FPGRAY_ACC_FAULT:
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: write descriptor: host "
                      "address 0x%" PRIx64 " not writable\n", dst);
        fpgray_fail_at(s, d, epoch, FPG_DMA_E_HOST_ADDR, dst, DESC_ID(dd),
                       true);
        return true;
    }
    fpgray_fault_delay(s, d, epoch);
    fpgray_complete(s, d, epoch, &dd, need);
    return true;
}

/* ------------------------------------------------------------------ */
/* card registers: the worker's side                                   */
/* ------------------------------------------------------------------ */

/* The timing registers (hw.h FPG_REG_TM_*) into a snapshot; card_lock
 * held. An untimed card answers the empty word. CYCLES_LO is read before
 * CYCLES_HI: the card latches the high word when the low word is read. */
static void fpgray_snap_tm(FPGRayState *s, FPGRaySnap *sn)
{
    uint32_t i;

    for (i = 0; i < FPGRAY_NTM; i++) {
        sn->tm[i] = s->timed ?
            fpg_card_read_register(s->card, FPG_REG_TM_BASE + i) :
            FPG_EMPTY_WORD;
    }
}

/*
 * Read every register of the card; with card_lock held. Reading FINISHED
 * finishes the rays in flight: without `finish` it keeps the value it had.
 */
static void fpgray_snap_take(FPGRayState *s, FPGRaySnap *sn, bool finish)
{
    uint32_t i;

    for (i = 0; i < FPGRAY_NREGS; i++) {
        if (i == REG_IDX(FPG_REG_FINISHED) && !finish) {
            continue;
        }
        sn->reg[i] = fpg_card_read_register(s->card, FPG_REG_WORD_BASE + i);
    }
    fpgray_snap_tm(s, sn);
    sn->wdt_ctrl = fpg_card_mmio_read(s->card, FPG_RST_WDT_CTRL);
}

/* Publish the card's registers unless the guest wrote card state the card
 * has not seen yet (the snapshot would undo the write's visible effect). */
static void fpgray_publish(FPGRayState *s, bool finish)
{
    FPGRaySnap sn;

    qemu_mutex_lock(&s->lock);
    sn = s->snap;
    qemu_mutex_unlock(&s->lock);
    fpgray_snap_take(s, &sn, finish);
    qemu_mutex_lock(&s->lock);
    if (s->ops_gen == s->applied_gen && !s->ops_n && !s->pend_resets &&
        !s->pend_power) {
        s->snap = sn;
    }
    qemu_mutex_unlock(&s->lock);
}

/* The card reset itself (command, watchdog or power cycle). */
static void fpgray_card_reset_hook(void *opaque, int by_watchdog)
{
    FPGRayState *s = opaque;

    if (s->applying_reset) {
        return; /* the MMIO handler already aborted the engine */
    }
    /* the watchdog, from the worker's tick: abort as a commanded reset
     * would, under the BQL (it bumps the epoch) */
    fpgray_bql_lock();
    qemu_mutex_lock(&s->lock);
    fpgray_inside = true;
    if (!s->stopping) {
        fpgray_dma_abort(s, &s->rd, true);
        fpgray_dma_abort(s, &s->wr, true);
        s->hung = false;
        s->hang_armed = false;
        s->corrupt_armed = false;
        if (by_watchdog) {
            fpgray_update_irq(s, FPG_IRQ_WATCHDOG);
        }
    }
    fpgray_inside = false;
    qemu_mutex_unlock(&s->lock);
    fpgray_bql_unlock();
}

/*
 * Apply what the guest wrote to card state, in order. Called with
 * card_lock and the lock held; drops the lock while the card works.
 */
static void fpgray_apply_ops(FPGRayState *s)
{
    FPGRayOp batch[64];

    for (;;) {
        bool power = s->pend_power, tick = s->tick_pending;
        uint32_t resets = s->pend_resets, dropped = s->ops_dropped;
        uint32_t n = MIN(s->ops_n, ARRAY_SIZE(batch)), i;
        uint64_t gen = s->ops_gen, now = s->tick_ns;

        if (!power && !tick && !resets && !dropped && !n) {
            s->applied_gen = gen;
            return;
        }
        for (i = 0; i < n; i++) {
            batch[i] = s->ops[(s->ops_head + i) % FPGRAY_OPS];
        }
        s->ops_head = (s->ops_head + n) % FPGRAY_OPS;
        s->ops_n -= n;
        s->pend_power = false;
        s->pend_resets = 0;
        s->ops_dropped = 0;
        s->tick_pending = false;
        qemu_mutex_unlock(&s->lock);

        s->applying_reset = true;
        if (power) {
            fpg_card_power_cycle(s->card);
        }
        for (; resets; resets--) {
            fpg_card_mmio_write(s->card, FPG_RST_RESET, FPG_RESET_KEY);
            /* the device answers the acknowledge itself */
            fpg_card_mmio_read(s->card, FPG_RST_RESET);
        }
        s->applying_reset = false;
        if (dropped) {
            fpg_card_raise_error(s->card, FPG_ERR_OVERFLOW);
        }
        for (i = 0; i < n; i++) {
            switch (batch[i].kind) {
            case FPGRAY_OP_PIO:
                fpg_card_write(s->card, &batch[i].block, 1);
                break;
            case FPGRAY_OP_RAISE:
                fpg_card_raise_error(s->card, batch[i].value);
                break;
            default:
                fpg_card_mmio_write(s->card, batch[i].offset, batch[i].value);
                break;
            }
        }
        if (tick) {
            fpg_card_tick(s->card, now);
        }
        qemu_mutex_lock(&s->lock);
    }
}

static bool fpgray_has_ops(FPGRayState *s)
{
    return s->ops_n || s->pend_resets || s->pend_power || s->tick_pending ||
           s->ops_dropped;
}

/*
 * One round of the worker: apply the guest's card writes, then run each
 * controller's head descriptor. Called with card_lock and the lock held
 * (dropped meanwhile). True if there may be more to do at once.
 */
static bool fpgray_work(FPGRayState *s)
{
    bool progress = false, rd_ok, wr_ok;

    /*
     * What this round does is decided from the state seen now; a doorbell
     * (or any other kick) while the lock is dropped below is work the
     * round did not see, and the worker must not go to sleep over it.
     */
    s->kicked = false;
    fpgray_apply_ops(s);
    if (s->hang_armed && (s->rd.queued || s->wr.queued)) {
        /* fault injection: the card hangs on its next transfer */
        s->hung = true;
        fpg_card_set_stalled(s->card, 1);
    }
    rd_ok = !s->hung && s->rd.queued &&
            !(s->rd.status & FPG_DMA_STATUS_ERROR);
    wr_ok = !s->hung && s->wr.queued &&
            !(s->wr.status & FPG_DMA_STATUS_ERROR);
    qemu_mutex_unlock(&s->lock);

    /*
     * Flow control, as the card's bus would apply it (backpressure):
     * no new input while the output buffer cannot take another
     * period's results; the host drains it with write descriptors or
     * PIO loads. Realize guarantees outbuf >= one period, so an empty
     * buffer always takes input.
     */
    if (rd_ok &&
        fpg_card_read_register(s->card, FPG_REG_FINISHED) +
        FPG_DMA_PERIOD_BLOCKS > s->prop_outbuf) {
        rd_ok = false;
    }
    if (rd_ok) {
        progress |= fpgray_run_rd(s);
    }
    if (wr_ok) {
        progress |= fpgray_run_wr(s);
    }
    fpgray_publish(s, true);
    if (!progress && s->prop_idle_delay_us) {
        /*
         * x-idle-delay-us: the window in which a doorbell may come while
         * the worker concludes it has nothing to do, made wide for the
         * qtest (the default, 0, leaves it a few microseconds)
         */
        g_usleep(s->prop_idle_delay_us);
    }

    qemu_mutex_lock(&s->lock);
    return !s->stopping && (progress || s->kicked || fpgray_has_ops(s));
}

#ifdef CONFIG_FUZZ
/* rounds of one run of the bottom half, so the main loop gets its turn */
#define FPGRAY_BH_ROUNDS 64

/* The worker's loop in the fuzzing build: until there is nothing to do. */
static void fpgray_work_bh(void *opaque)
{
    FPGRayState *s = opaque;
    bool more = true;
    int i;

    qemu_mutex_lock(&s->card_lock);
    qemu_mutex_lock(&s->lock);
    for (i = 0; more && i < FPGRAY_BH_ROUNDS; i++) {
        more = fpgray_work(s);
    }
    qemu_mutex_unlock(&s->lock);
    qemu_mutex_unlock(&s->card_lock);
    if (more) {
        qemu_bh_schedule(s->work_bh);
    }
}

/* Work for the worker, or an abort it must see. With the lock held. */
static void fpgray_kick(FPGRayState *s)
{
    s->kicked = true;
    qemu_cond_broadcast(&s->cond);
    if (s->work_bh && !s->stopping) {
        qemu_bh_schedule(s->work_bh);
    }
}

static void fpgray_start_worker(FPGRayState *s)
{
    s->work_bh = qemu_bh_new(fpgray_work_bh, s);
}
#else
static void *fpgray_worker(void *opaque)
{
    FPGRayState *s = opaque;

    rcu_register_thread();
    qemu_mutex_lock(&s->card_lock);
    qemu_mutex_lock(&s->lock);
    while (!s->stopping) {
        if (!fpgray_work(s) && !s->stopping) {
            /* idle: nothing in flight in the card, a PIO load may use it */
            qemu_mutex_unlock(&s->card_lock);
            qemu_cond_wait(&s->cond, &s->lock);
            qemu_mutex_unlock(&s->lock);
            qemu_mutex_lock(&s->card_lock);
            qemu_mutex_lock(&s->lock);
        }
    }
    qemu_mutex_unlock(&s->lock);
    qemu_mutex_unlock(&s->card_lock);
    rcu_unregister_thread();
    /* unplugged: the main loop joins us and frees the card */
    aio_bh_schedule_oneshot(qemu_get_aio_context(), fpgray_reap, s);
    return NULL;
}

/*
 * Work for the worker, or an abort it must see (a fault delay waits).
 * With the lock held: a worker in the middle of a round, not yet waiting
 * on cond, learns of it from `kicked` at the round's end.
 */
static void fpgray_kick(FPGRayState *s)
{
    s->kicked = true;
    qemu_cond_broadcast(&s->cond);
}

static void fpgray_start_worker(FPGRayState *s)
{
    qemu_thread_create(&s->worker, "fpgray", fpgray_worker, s,
                       QEMU_THREAD_JOINABLE);
}
#endif

/* ------------------------------------------------------------------ */
/* card registers: the guest's side (BQL and lock held)                */
/* ------------------------------------------------------------------ */

static void fpgray_push_op(FPGRayState *s, const FPGRayOp *op)
{
    s->ops_gen++;
    if (s->ops_n == FPGRAY_OPS) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: %u card writes pending: "
                      "write dropped\n", FPGRAY_OPS);
        s->ops_dropped++;
    } else {
        s->ops[(s->ops_head + s->ops_n) % FPGRAY_OPS] = *op;
        s->ops_n++;
    }
    fpgray_kick(s);
}

/* What a reset leaves in the timing registers: the counters and
 * statistics start over, the design and its fetchers stay. */
static void fpgray_snap_tm_reset(FPGRayState *s)
{
    uint32_t *t = s->snap.tm, w;

    s->tm_cycles_hi_latch = 0;
    if (!s->timed) {
        return;
    }
    t[TM_IDX(FPG_REG_TM_CYCLES_LO)] = 0;
    t[TM_IDX(FPG_REG_TM_CYCLES_HI)] = 0;
    t[TM_IDX(FPG_REG_TM_LAST_CYCLES)] = 0;
    if (!(t[TM_IDX(FPG_REG_TM_STATUS)] & FPG_TM_STATUS_STATS)) {
        return; /* the rest is the empty word on a design without "s" */
    }
    for (w = FPG_REG_TM_LAST_KD; w <= FPG_REG_TM_RAY_SELECT; w++) {
        if (w != FPG_REG_TM_FETCHERS) {
            t[TM_IDX(w)] = 0;
        }
    }
    for (w = 0; w < 8; w++) {
        t[TM_IDX(FPG_REG_TM_RAY_OPS) + w] = FPG_EMPTY_WORD; /* no batch */
    }
    t[TM_IDX(FPG_REG_TM_OVERFLOWS)] = 0;
    for (w = 0; w < t[TM_IDX(FPG_REG_TM_FETCHERS)] && w < 64; w++) {
        t[TM_IDX(FPG_REG_TM_FETCHER) + w] &= ~FPG_TM_FETCHER_RATE_MASK;
    }
}

/* What a reset leaves in the registers (the worker confirms it later). */
static void fpgray_snap_reset(FPGRayState *s, bool power)
{
    uint32_t *r = s->snap.reg, i;

    r[REG_IDX(FPG_REG_FINISHED)] = 0;
    r[REG_IDX(FPG_REG_RESETS)] = power ? 0 : r[REG_IDX(FPG_REG_RESETS)] + 1;
    r[REG_IDX(FPG_REG_ERROR)] = 0;
    r[REG_IDX(FPG_REG_UNITS_LEFT)] = 0;
    r[REG_IDX(FPG_REG_RAYS_LO)] = r[REG_IDX(FPG_REG_RAYS_HI)] = 0;
    r[REG_IDX(FPG_REG_SCENES)] = 0;
    for (i = 0; i < FPG_ERRCNT_COUNT; i++) {
        r[REG_IDX(FPG_REG_ERRCNT_BASE) + i] = 0;
    }
    if (power) {
        s->snap.wdt_ctrl = 0;
    }
    r[REG_IDX(FPG_REG_STATUS)] = s->snap.wdt_ctrl ? FPG_STATUS_WDT_ENABLED : 0;
    fpgray_snap_tm_reset(s);
}

/* Drop what a reset voids: queued card writes and the PIO staging. */
static void fpgray_void_pending(FPGRayState *s)
{
    s->ops_n = 0;
    s->ops_dropped = 0;
    s->ops_gen++;
    s->pio_out_valid = false;
    memset(&s->pio_in, 0, sizeof(s->pio_in));
    fpgray_kick(s);
}

/* The reset command: effective at once for the guest. */
static void fpgray_command_reset(FPGRayState *s)
{
    fpgray_dma_abort(s, &s->rd, true);
    fpgray_dma_abort(s, &s->wr, true);
    fpgray_void_pending(s);
    s->pend_resets++;
    s->reset_ack = true;
    s->hung = false;
    s->hang_armed = false;
    s->corrupt_armed = false;
    fpgray_snap_reset(s, false);
}

/* A PIO load: a block from the output stream, if the card is idle. */
static uint32_t fpgray_pio_read(FPGRayState *s, uint32_t offset)
{
    unsigned word = (offset % 16) / 4;
    uint32_t v;

    if (!s->pio_out_valid) {
        size_t got = 0;

        /* busy, or writes not applied yet: not ready, nothing consumed */
        if (fpgray_has_ops(s) || qemu_mutex_trylock(&s->card_lock)) {
            return FPG_EMPTY_WORD;
        }
        got = fpg_card_read(s->card, &s->pio_out, 1);
        fpgray_snap_take(s, &s->snap, true);
        qemu_mutex_unlock(&s->card_lock);
        if (got != 1) {
            return FPG_EMPTY_WORD;
        }
        s->pio_out_valid = true;
    }
    v = s->pio_out.w[word];
    if (word == 3) {
        s->pio_out_valid = false;
    }
    return v;
}

static uint32_t fpgray_card_mmio_read(FPGRayState *s, uint32_t offset)
{
    uint32_t word = offset / 4;

    if (offset < FPG_WINDOW_OFFSET + FPG_WINDOW_SIZE) {
        return fpgray_pio_read(s, offset);
    }
    if (word >= FPG_REG_WORD_BASE && word <= FPG_REG_LAST) {
        if (word == FPG_REG_RAYS_LO) {
            s->rays_hi_latch = s->snap.reg[REG_IDX(FPG_REG_RAYS_HI)];
        } else if (word == FPG_REG_RAYS_HI) {
            return s->rays_hi_latch;
        }
        return s->snap.reg[REG_IDX(word)];
    }
    if (word >= FPG_REG_TM_BASE && word <= FPG_REG_TM_LAST) {
        if (word == FPG_REG_TM_CYCLES_LO) {
            s->tm_cycles_hi_latch = s->snap.tm[TM_IDX(FPG_REG_TM_CYCLES_HI)];
        } else if (word == FPG_REG_TM_CYCLES_HI) {
            return s->tm_cycles_hi_latch;
        }
        return s->snap.tm[TM_IDX(word)];
    }
    switch (offset) {
    case FPG_RST_RESET:
        if (s->reset_ack) {
            s->reset_ack = false;
            return FPG_RESET_ACK;
        }
        return FPG_EMPTY_WORD;
    case FPG_RST_WDT_CTRL:
        return s->snap.wdt_ctrl;
    case FPG_RST_WDT_TIMEOUT_MS:
        return s->wdt_timeout_ms;
    default:
        return FPG_EMPTY_WORD;
    }
}

/*
 * TM_RAY_SELECT, the timing registers' one writable word (an "s" design
 * only). On an idle card the selected ray's counts are there at once; while
 * the worker is busy the write is queued and RAY_OPS answers the empty word
 * until the worker has applied it, never the previous ray's counts.
 */
static void fpgray_select_ray(FPGRayState *s, const FPGRayOp *op)
{
    uint32_t *t = s->snap.tm, w;

    if (!s->timed || !(t[TM_IDX(FPG_REG_TM_STATUS)] & FPG_TM_STATUS_STATS)) {
        return; /* the card ignores it */
    }
    if (!fpgray_has_ops(s) && !qemu_mutex_trylock(&s->card_lock)) {
        fpg_card_mmio_write(s->card, op->offset, op->value);
        fpgray_snap_tm(s, &s->snap);
        qemu_mutex_unlock(&s->card_lock);
        return;
    }
    t[TM_IDX(FPG_REG_TM_RAY_SELECT)] = op->value;
    for (w = 0; w < 8; w++) {
        t[TM_IDX(FPG_REG_TM_RAY_OPS) + w] = FPG_EMPTY_WORD;
    }
    fpgray_push_op(s, op);
}

static void fpgray_card_mmio_write(FPGRayState *s, uint32_t offset,
                                   uint32_t val)
{
    FPGRayOp op = { .kind = FPGRAY_OP_MMIO, .offset = offset, .value = val };

    if (offset < FPG_WINDOW_OFFSET + FPG_WINDOW_SIZE) {
        unsigned word = (offset % 16) / 4;

        s->pio_in.w[word] = val;
        if (word == 3) {
            op.kind = FPGRAY_OP_PIO;
            op.block = s->pio_in;
            memset(&s->pio_in, 0, sizeof(s->pio_in));
            fpgray_push_op(s, &op);
        }
        return;
    }
    switch (offset) {
    case FPG_REG_OFFSET(FPG_REG_ERROR):
        s->snap.reg[REG_IDX(FPG_REG_ERROR)] &= ~val;
        fpgray_push_op(s, &op);
        return;
    case FPG_RST_RESET:
        if (val == FPG_RESET_KEY) {
            fpgray_command_reset(s);
        }
        return;
    case FPG_RST_WDT_CTRL:
        s->snap.wdt_ctrl = val & 1;
        s->snap.reg[REG_IDX(FPG_REG_STATUS)] &= ~FPG_STATUS_WDT_ENABLED;
        s->snap.reg[REG_IDX(FPG_REG_STATUS)] |=
            (val & 1) ? FPG_STATUS_WDT_ENABLED : 0;
        fpgray_push_op(s, &op);
        return;
    case FPG_RST_WDT_ALIVE:
        fpgray_push_op(s, &op);
        return;
    case FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT):
        fpgray_select_ray(s, &op);
        return;
    default:
        return;
    }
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
            fpgray_dma_abort(s, d, true);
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
            fpgray_dma_fail(s, d, FPG_DMA_E_TABLE, d->table, 0, false);
            return;
        }
        d->queued += more;
        d->last_ptr = val;
        fpgray_kick(s);
        return;
    default:
        return;
    }
}

/*
 * Registers are 32 bits wide: any other width, or an unaligned access,
 * reads as all ones and is ignored on write (docs/device.md, section 1).
 */
static bool fpgray_access_ok(hwaddr addr, unsigned size)
{
    return size == 4 && !(addr & 3);
}

static uint64_t fpgray_mmio_read(void *opaque, hwaddr addr, unsigned size)
{
    FPGRayState *s = opaque;
    uint32_t val;

    if (fpgray_inside) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: DMA read of a card's BAR "
                      "(0x%" HWADDR_PRIx ") refused\n", addr);
        return UINT64_MAX;
    }
    if (!fpgray_access_ok(addr, size)) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: %u-byte read at 0x%"
                      HWADDR_PRIx "\n", size, addr);
        return UINT64_MAX;
    }
    qemu_mutex_lock(&s->lock);
    fpgray_inside = true;
    if (s->stopping) {
        val = FPG_EMPTY_WORD;
    } else if (addr >= FPG_DMA_RD_OFFSET && addr < FPG_DMA_RD_OFFSET + 0x100) {
        val = fpgray_dma_reg_read(&s->rd, addr - FPG_DMA_RD_OFFSET);
    } else if (addr >= FPG_DMA_WR_OFFSET && addr < FPG_DMA_WR_OFFSET + 0x100) {
        val = fpgray_dma_reg_read(&s->wr, addr - FPG_DMA_WR_OFFSET);
    } else if (addr == FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS) {
        val = s->irq_status;
    } else if (addr == FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK) {
        val = s->irq_mask;
    } else {
        val = fpgray_card_mmio_read(s, (uint32_t)addr);
    }
    fpgray_inside = false;
    qemu_mutex_unlock(&s->lock);
    return val;
}

static void fpgray_mmio_write(void *opaque, hwaddr addr, uint64_t val,
                              unsigned size)
{
    FPGRayState *s = opaque;

    if (fpgray_inside) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: DMA write of a card's BAR "
                      "(0x%" HWADDR_PRIx ") refused\n", addr);
        return;
    }
    if (!fpgray_access_ok(addr, size)) {
        qemu_log_mask(LOG_GUEST_ERROR, "fpgray: %u-byte write at 0x%"
                      HWADDR_PRIx " ignored\n", size, addr);
        return;
    }
    qemu_mutex_lock(&s->lock);
    fpgray_inside = true;
    if (s->stopping) {
        /* being unplugged: nothing to do */
    } else if (addr >= FPG_DMA_RD_OFFSET && addr < FPG_DMA_RD_OFFSET + 0x100) {
        fpgray_dma_reg_write(s, &s->rd, addr - FPG_DMA_RD_OFFSET, val);
    } else if (addr >= FPG_DMA_WR_OFFSET && addr < FPG_DMA_WR_OFFSET + 0x100) {
        fpgray_dma_reg_write(s, &s->wr, addr - FPG_DMA_WR_OFFSET, val);
    } else if (addr == FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS) {
        s->irq_status &= ~(uint32_t)val;
        fpgray_update_irq(s, 0);
    } else if (addr == FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK) {
        s->irq_mask = val & FPG_IRQ_ALL;
        fpgray_update_irq(s, 0);
    } else {
        fpgray_card_mmio_write(s, (uint32_t)addr, val);
    }
    fpgray_inside = false;
    qemu_mutex_unlock(&s->lock);
}

static const MemoryRegionOps fpgray_mmio_ops = {
    .read = fpgray_mmio_read,
    .write = fpgray_mmio_write,
    .endianness = DEVICE_LITTLE_ENDIAN,
    /* every width reaches the handlers, which refuse all but 4 */
    .valid = {
        .min_access_size = 1,
        .max_access_size = 8,
        .unaligned = true,
    },
    .impl = {
        .min_access_size = 1,
        .max_access_size = 8,
        .unaligned = true,
    },
};

/* ------------------------------------------------------------------ */
/* watchdog clock                                                      */
/* ------------------------------------------------------------------ */

static void fpgray_wdt_tick(void *opaque)
{
    FPGRayState *s = opaque;

    /* the worker applies it: a busy card is alive by definition */
    qemu_mutex_lock(&s->lock);
    s->tick_ns = (uint64_t)qemu_clock_get_ns(QEMU_CLOCK_VIRTUAL);
    s->tick_pending = true;
    fpgray_kick(s);
    qemu_mutex_unlock(&s->lock);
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

    if (s->prop_ram_mib < 1 || s->prop_ram_mib > 65535) {
        error_setg(errp, "fpgray: ram-mib must be 1 .. 65535");
        return;
    }
    /* the flow control holds input back until a whole period fits */
    if (s->prop_outbuf < FPG_DMA_PERIOD_BLOCKS || s->prop_outbuf > (1u << 24)) {
        error_setg(errp, "fpgray: outbuf must be %u .. %u blocks",
                   FPG_DMA_PERIOD_BLOCKS, 1u << 24);
        return;
    }
    if (s->prop_delay_us > FPGRAY_MAX_DELAY_US) {
        error_setg(errp, "fpgray: fault-delay-us must be at most %u",
                   FPGRAY_MAX_DELAY_US);
        return;
    }
    if (s->prop_idle_delay_us > FPGRAY_MAX_DELAY_US) {
        error_setg(errp, "fpgray: x-idle-delay-us must be at most %u",
                   FPGRAY_MAX_DELAY_US);
        return;
    }
    fpg_card_config_default(&cfg);
    s->timed = s->prop_design && s->prop_design[0];
    if (s->timed) {
        struct fpg_design d;
        char why[160];

        if (strlen(s->prop_design) >= sizeof(cfg.design)) {
            error_setg(errp, "fpgray: design is longer than %zu characters",
                       sizeof(cfg.design) - 1);
            return;
        }
        if (fpg_design_parse(s->prop_design, &d, why, sizeof(why))) {
            error_setg(errp, "fpgray: design=%s: %s", s->prop_design, why);
            return;
        }
        pstrcpy(cfg.design, sizeof(cfg.design), s->prop_design);
    }
    cfg.functions = s->prop_functions;
    cfg.ram_lines = (uint64_t)s->prop_ram_mib * MiB / 16;
    cfg.outbuf_blocks = s->prop_outbuf;
    cfg.threads = s->prop_threads;
    s->card = fpg_card_new(&cfg, (uint64_t)qemu_clock_get_ns(QEMU_CLOCK_VIRTUAL));
    if (!s->card) {
        error_setg(errp, "fpgray: functions (0 .. 0x3f) or threads "
                   "(1 .. 256) out of range, or out of memory");
        return;
    }
    fpg_card_set_reset_hook(s->card, fpgray_card_reset_hook, s);
    s->wdt_timeout_ms = fpg_card_get_config(s->card)->wdt_timeout_ms;
    s->feed_blocks = FPGRAY_FEED_BLOCKS;
    fpgray_snap_take(s, &s->snap, true);

    pci_config_set_interrupt_pin(pdev->config, 1);
    if (msi_init(pdev, 0, 1, true, false, errp)) {
        fpg_card_free(s->card);
        s->card = NULL;
        return;
    }
    fpgray_arm_faults(s);
    s->stopping = false;
    qemu_mutex_init(&s->card_lock);
    qemu_mutex_init(&s->lock);
    qemu_cond_init(&s->cond);
    /* the worker outlives unrealize until it has stopped (fpgray_reap) */
    object_ref(OBJECT(s));
    fpgray_start_worker(s);
    timer_init_ms(&s->wdt_timer, QEMU_CLOCK_VIRTUAL, fpgray_wdt_tick, s);
    timer_mod(&s->wdt_timer, qemu_clock_get_ms(QEMU_CLOCK_VIRTUAL) +
              FPGRAY_WDT_TICK_MS);
    memory_region_init_io(&s->mmio, OBJECT(s), &fpgray_mmio_ops, s,
                          "fpgray-mmio", FPG_BAR_SIZE);
    pci_register_bar(pdev, FPG_BAR, PCI_BASE_ADDRESS_SPACE_MEMORY, &s->mmio);
}

/* In the main loop once the worker has left its loop: free what it used. */
static void fpgray_reap(void *opaque)
{
    FPGRayState *s = opaque;

#ifdef CONFIG_FUZZ
    qemu_bh_delete(s->work_bh);
    s->work_bh = NULL;
#else
    qemu_thread_join(&s->worker);
#endif
    fpg_card_free(s->card);
    s->card = NULL;
    qemu_cond_destroy(&s->cond);
    qemu_mutex_destroy(&s->lock);
    qemu_mutex_destroy(&s->card_lock);
    object_unref(OBJECT(s));
}

/*
 * Unplug. Never waits for the worker (it may be in the middle of a long
 * batch) and never drops the BQL: after the epoch bump under the BQL the
 * worker touches neither guest memory nor the device's PCI state; it
 * stops at its next check and fpgray_reap frees the card.
 */
static void fpgray_exit(PCIDevice *pdev)
{
    FPGRayState *s = FPGRAY(pdev);

    timer_del(&s->wdt_timer);
    qemu_mutex_lock(&s->lock);
    s->stopping = true;
    s->rd.epoch++;
    s->wr.epoch++;
    qemu_cond_broadcast(&s->cond);
    qemu_mutex_unlock(&s->lock);
#ifdef CONFIG_FUZZ
    /* no worker thread to leave its loop: reap from the main loop */
    aio_bh_schedule_oneshot(qemu_get_aio_context(), fpgray_reap, s);
#endif
    msi_uninit(pdev);
}

static void fpgray_reset(DeviceState *dev)
{
    FPGRayState *s = FPGRAY(dev);

    qemu_mutex_lock(&s->lock);
    /* a machine reset is a power cycle of the card: nothing is reported
     * to a guest that is starting over */
    fpgray_dma_abort(s, &s->rd, false);
    fpgray_dma_abort(s, &s->wr, false);
    s->rd.ctrl = s->wr.ctrl = 0;
    s->rd.size = s->wr.size = 0;
    s->rd.table = s->wr.table = 0;
    s->rd.last_ptr = s->wr.last_ptr = 0;
    s->rd.completed = s->wr.completed = 0;
    s->rd.blocks = s->wr.blocks = 0;
    s->irq_status = 0;
    s->irq_mask = 0;
    fpgray_void_pending(s);
    s->pend_resets = 0;
    s->pend_power = true;
    s->reset_ack = false;
    s->rays_hi_latch = 0;
    fpgray_snap_reset(s, true);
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
    /*
     * debug: the worker sleeps this long after a round that found nothing
     * to do, before it looks for work again (the qtest's lost-doorbell
     * regression widens that window with it)
     */
    DEFINE_PROP_UINT32("x-idle-delay-us", FPGRayState, prop_idle_delay_us, 0),
    /* the card's clock: a thesis table 5.1 design or "custom,key=value..."
     * (docs/timing.md; on the command line the commas are doubled) */
    DEFINE_PROP_STRING("design", FPGRayState, prop_design),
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
