/*
 * QTest for the FPGRay PCI device (-device fpgray): registers, resetter,
 * watchdog on the virtual clock, DMA through both descriptor controllers
 * per the shared period schedule, MSI, a real scene against a brute-force
 * reference, bad descriptors and every fault-injection property; the
 * regressions of issue 11 (aborts and resets racing the worker, MMIO and
 * QMP answering during the longest batch a guest can ask for, outbuf
 * limits, access widths, reserved fields, ABORTED, unplug) and batched
 * posting as the driver does it.
 *
 * FPGRAY_QTEST_DATA names the scene data made by fpgray-qtest-data.
 *
 * SPDX-License-Identifier: MIT
 */

#include "qemu/osdep.h"
#include <math.h>
#include "libqtest.h"
#include "qapi/qmp/qdict.h"
#include "libqos/pci-pc.h"
#include "libqos/pci.h"
#include "hw/pci/pci_regs.h"

#include "../../hw/misc/fpgray_core/fpgray/hw.h"
#include "../../hw/misc/fpgray_core/fpgray/schedule.h"

/* guest-physical memory the test uses (-m 256M) */
#define TABLE_RD   0x01000000ull
#define TABLE_WR   0x01002000ull
#define MSI_ADDR   0x01004000ull
#define MSI_DATA   0xabcd
#define IN_BUF     0x02000000ull
#define OUT_BUF    0x06000000ull
#define WAIT_US    (20 * 1000 * 1000)

typedef struct Card {
    QTestState *qts;
    QPCIBus *bus;
    QPCIDevice *dev;
    QPCIBar bar;
    uint64_t bar_size;
    uint32_t rd_slot, wr_slot;
} Card;

static Card *card_open(const char *props)
{
    Card *c = g_new0(Card, 1);

    c->qts = qtest_initf("-L /usr/share/seabios -L /usr/share/qemu "
                         "-nodefaults -machine pc -m 256M -device fpgray,addr=04.0%s",
                         props ? props : "");
    c->bus = qpci_new_pc(c->qts, NULL);
    c->dev = qpci_device_find(c->bus, QPCI_DEVFN(4, 0));
    g_assert(c->dev);
    qpci_device_enable(c->dev);
    c->bar = qpci_iomap(c->dev, 0, &c->bar_size);
    return c;
}

static void card_close(Card *c)
{
    g_free(c->dev);
    qpci_free_pc(c->bus);
    qtest_quit(c->qts);
    g_free(c);
}

static uint32_t rd32(Card *c, uint32_t off)
{
    return qpci_io_readl(c->dev, c->bar, off);
}

static void wr32(Card *c, uint32_t off, uint32_t v)
{
    qpci_io_writel(c->dev, c->bar, off, v);
}

static uint32_t reg(Card *c, uint32_t word)
{
    return rd32(c, FPG_REG_OFFSET(word));
}

static void dma_setup(Card *c)
{
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_TABLE_LO, (uint32_t)TABLE_RD);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_TABLE_HI, 0);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_TABLE_SIZE, FPG_DMA_TABLE_ENTRIES);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ENABLE);
    wr32(c, FPG_DMA_WR_OFFSET + FPG_DMA_TABLE_LO, (uint32_t)TABLE_WR);
    wr32(c, FPG_DMA_WR_OFFSET + FPG_DMA_TABLE_HI, 0);
    wr32(c, FPG_DMA_WR_OFFSET + FPG_DMA_TABLE_SIZE, FPG_DMA_TABLE_ENTRIES);
    wr32(c, FPG_DMA_WR_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ENABLE);
    c->rd_slot = c->wr_slot = 0;
}

/* Write one descriptor into the next slot without ringing; its slot. */
static uint32_t put_desc(Card *c, bool read_dir, uint64_t host, uint32_t bytes,
                         uint32_t ctrl)
{
    uint64_t table = read_dir ? TABLE_RD : TABLE_WR;
    uint32_t *slot = read_dir ? &c->rd_slot : &c->wr_slot;
    uint32_t i = *slot;
    struct fpg_dma_desc d = { 0 };

    if (read_dir) {
        d.src_lo = (uint32_t)host;
        d.src_hi = (uint32_t)(host >> 32);
    } else {
        d.dst_lo = (uint32_t)host;
        d.dst_hi = (uint32_t)(host >> 32);
    }
    d.bytes = bytes;
    d.ctrl = ctrl | ((i & 0xffff) << FPG_DESC_ID_SHIFT);
    qtest_writel(c->qts, table + 4 * i, 0);
    qtest_memwrite(c->qts, table + 512 + 32 * i, &d, sizeof(d));
    *slot = (i + 1) % FPG_DMA_TABLE_ENTRIES;
    return i;
}

static void ring(Card *c, bool read_dir, uint32_t last)
{
    wr32(c, (read_dir ? FPG_DMA_RD_OFFSET : FPG_DMA_WR_OFFSET) +
         FPG_DMA_LAST_PTR, last);
}

/* Queue one descriptor; returns its slot. */
static uint32_t post(Card *c, bool read_dir, uint64_t host, uint32_t bytes,
                     uint32_t ctrl)
{
    uint32_t i = put_desc(c, read_dir, host, bytes, ctrl);

    ring(c, read_dir, i);
    return i;
}

/*
 * Wait for a done word; returns it (0 on timeout). The deadline is on the
 * clock: counting 100 us sleeps made it ten minutes on a loaded machine,
 * where each poll's round trip to QEMU takes milliseconds.
 */
static uint32_t wait_done(Card *c, bool read_dir, uint32_t slot)
{
    uint64_t at = (read_dir ? TABLE_RD : TABLE_WR) + 4 * slot;
    gint64 end = g_get_monotonic_time() + WAIT_US;

    for (;;) {
        uint32_t v = qtest_readl(c->qts, at);

        if (v & FPG_DONE_VALID) {
            return v;
        }
        if (g_get_monotonic_time() > end) {
            return 0;
        }
        g_usleep(100);
    }
}

/*
 * One transfer per include/fpgray/schedule.h, as the driver does it:
 * command block and units from IN_BUF, results to OUT_BUF.
 */
static void stage_input(Card *c, struct fpg_sched *s, uint32_t cmd,
                        uint32_t arg, const void *units, uint32_t rdp,
                        uint32_t wrp, uint32_t offset)
{
    struct fpg_cmd_block cb = { cmd, arg, { 0, 0 } };
    uint64_t padded;

    g_assert_cmpint(fpg_sched_init(s, cmd, rdp, wrp, offset,
                                   reg(c, FPG_REG_OUTBUF_SIZE)), ==, 0);
    padded = (uint64_t)s->rd_periods * FPG_DMA_PERIOD_BYTES;
    qtest_bufwrite(c->qts, IN_BUF, &cb, 16);
    if (s->in_blocks > 1) {
        qtest_bufwrite(c->qts, IN_BUF + 16, units, (s->in_blocks - 1) * 16);
    }
    /* the zero padding of the last period */
    qtest_memset(c->qts, IN_BUF + s->in_blocks * 16, 0,
                 padded - s->in_blocks * 16);
}

static void transfer(Card *c, uint32_t cmd, uint32_t arg, const void *units,
                     uint32_t rdp, uint32_t wrp, uint32_t offset, void *out)
{
    struct fpg_sched s = { 0 };
    struct fpg_sched_iter it = { 0, 0, 0 };
    struct fpg_period pr, pw;

    stage_input(c, &s, cmd, arg, units, rdp, wrp, offset);
    while (fpg_sched_next(&s, &it, &pr, &pw)) {
        uint32_t a = 0, b = 0;

        if (pr.active) {
            a = post(c, true, IN_BUF + pr.first_block * 16,
                     FPG_DMA_PERIOD_BYTES, 0);
        }
        if (pw.active) {
            b = post(c, false, OUT_BUF + pw.first_block * 16,
                     FPG_DMA_PERIOD_BYTES, 0);
        }
        if (pr.active) {
            g_assert_cmphex(wait_done(c, true, a) & ~FPG_DONE_ID_MASK, ==,
                            FPG_DONE_VALID);
        }
        if (pw.active) {
            g_assert_cmphex(wait_done(c, false, b) & ~FPG_DONE_ID_MASK, ==,
                            FPG_DONE_VALID);
        }
    }
    /* as soon as the last done word is there, the card is drained and idle
     * (registers are published before done words) */
    g_assert_cmpuint(reg(c, FPG_REG_FINISHED), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_STATUS) &
                     (FPG_STATUS_ACTIVE | FPG_STATUS_PENDING), ==, 0);
    if (s.out_blocks) {
        qtest_bufread(c->qts, OUT_BUF, out, s.out_blocks * 16);
    }
}

/*
 * The same transfer posted the way fpgray.ko's run_schedule() does it: as
 * many schedule steps as there are free periods (outbuf / 1024 - 1, at most
 * 8) written before one doorbell per direction, an interrupt request on
 * the last descriptor only, and a wait for the last done words alone.
 * Every done word of the batch must then be valid and error-free.
 */
static void transfer_batched(Card *c, uint32_t cmd, uint32_t arg,
                             const void *units, uint32_t rdp, uint32_t wrp,
                             uint32_t offset, void *out)
{
    struct fpg_sched s = { 0 };
    struct fpg_sched_iter it = { 0, 0, 0 };
    struct fpg_period pr, pw;
    uint32_t slots = MIN(8, reg(c, FPG_REG_OUTBUF_SIZE) / FPG_DMA_PERIOD_BLOCKS);
    bool more = true;

    slots = slots > 1 ? slots - 1 : 1;
    stage_input(c, &s, cmd, arg, units, rdp, wrp, offset);
    while (more) {
        uint32_t rd_slot[8], wr_slot[8], nrd = 0, nwr = 0, k;

        while (nrd < slots && nwr < slots) {
            more = fpg_sched_next(&s, &it, &pr, &pw);
            if (!more) {
                break;
            }
            if (pr.active) {
                rd_slot[nrd++] = put_desc(c, true, IN_BUF + pr.first_block * 16,
                                          FPG_DMA_PERIOD_BYTES, 0);
            }
            if (pw.active) {
                wr_slot[nwr++] = put_desc(c, false,
                                          OUT_BUF + pw.first_block * 16,
                                          FPG_DMA_PERIOD_BYTES, 0);
            }
        }
        if (nrd) {
            uint64_t at = TABLE_RD + 512 + 32 * rd_slot[nrd - 1] + 20;

            qtest_writel(c->qts, at, qtest_readl(c->qts, at) | FPG_DESC_IRQ);
            ring(c, true, rd_slot[nrd - 1]);
        }
        if (nwr) {
            uint64_t at = TABLE_WR + 512 + 32 * wr_slot[nwr - 1] + 20;

            qtest_writel(c->qts, at, qtest_readl(c->qts, at) | FPG_DESC_IRQ);
            ring(c, false, wr_slot[nwr - 1]);
        }
        if (nrd) {
            g_assert(wait_done(c, true, rd_slot[nrd - 1]) & FPG_DONE_VALID);
        }
        if (nwr) {
            g_assert(wait_done(c, false, wr_slot[nwr - 1]) & FPG_DONE_VALID);
        }
        for (k = 0; k < nrd; k++) {
            g_assert_cmphex(qtest_readl(c->qts, TABLE_RD + 4 * rd_slot[k]), ==,
                            FPG_DONE_VALID | rd_slot[k]);
        }
        for (k = 0; k < nwr; k++) {
            g_assert_cmphex(qtest_readl(c->qts, TABLE_WR + 4 * wr_slot[k]), ==,
                            FPG_DONE_VALID | wr_slot[k]);
        }
    }
    /* as soon as the last done word is there, the card is drained and idle
     * (registers are published before done words) */
    g_assert_cmpuint(reg(c, FPG_REG_FINISHED), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_STATUS) &
                     (FPG_STATUS_ACTIVE | FPG_STATUS_PENDING), ==, 0);
    if (s.out_blocks) {
        qtest_bufread(c->qts, OUT_BUF, out, s.out_blocks * 16);
    }
}

static void *pattern(size_t blocks, uint32_t seed)
{
    uint32_t *p = g_malloc(blocks * 16);
    size_t i;

    for (i = 0; i < blocks * 4; i++) {
        seed = seed * 1664525u + 1013904223u;
        p[i] = seed | 1;
    }
    return p;
}

static void test_identity(void)
{
    Card *c = card_open(NULL);

    g_assert_cmphex(qpci_config_readw(c->dev, PCI_VENDOR_ID), ==,
                    FPG_PCI_VENDOR_ID);
    g_assert_cmphex(qpci_config_readw(c->dev, PCI_DEVICE_ID), ==,
                    FPG_PCI_DEVICE_ID);
    g_assert_cmphex(qpci_config_readw(c->dev, PCI_CLASS_DEVICE), ==,
                    FPG_PCI_CLASS >> 8);
    g_assert_cmphex(qpci_config_readb(c->dev, PCI_REVISION_ID), ==,
                    FPG_PCI_REVISION);
    g_assert(qpci_find_capability(c->dev, PCI_CAP_ID_MSI, 0) != 0);
    g_assert_cmpuint(c->bar_size, ==, FPG_BAR_SIZE);
    g_assert_cmphex(reg(c, FPG_REG_ID), ==, FPG_ID_MAGIC);
    g_assert_cmphex(reg(c, FPG_REG_VERSION), ==, FPG_VERSION);
    g_assert_cmphex(reg(c, 131073), ==, FPG_FN_ALL);
    g_assert_cmpuint(reg(c, 131072), ==, 0);
    g_assert_cmpuint(reg(c, 131074), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_RAM_LINES), ==, 256 * 1024 * 1024 / 16);
    g_assert_cmpuint(reg(c, FPG_REG_OUTBUF_SIZE), ==, 8192);
    card_close(c);

    c = card_open(",functions=8,ram-mib=16,outbuf=4096");
    g_assert_cmphex(reg(c, 131073), ==, FPG_FN_KDINT);
    g_assert_cmpuint(reg(c, FPG_REG_RAM_LINES), ==, 1024 * 1024);
    g_assert_cmpuint(reg(c, FPG_REG_OUTBUF_SIZE), ==, 4096);
    card_close(c);
}

static void test_reset(void)
{
    Card *c = card_open(NULL);

    g_assert_cmphex(rd32(c, FPG_RST_RESET), ==, FPG_EMPTY_WORD);
    wr32(c, FPG_RST_RESET, 1); /* wrong key */
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 0);
    wr32(c, FPG_RST_RESET, FPG_RESET_KEY);
    g_assert_cmphex(rd32(c, FPG_RST_RESET), ==, FPG_RESET_ACK);
    g_assert_cmphex(rd32(c, FPG_RST_RESET), ==, FPG_EMPTY_WORD);
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 1);
    wr32(c, FPG_RST_RESET, FPG_RESET_KEY);
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 2);
    card_close(c);
}

static void test_load_store(void)
{
    Card *c = card_open(NULL);
    const uint32_t n = 3000;
    uint32_t *data = pattern(n + 1, 7);
    uint32_t *back = g_malloc(n * 16);

    dma_setup(c);
    data[0] = 99; /* LOAD header: target line minus one */
    data[1] = data[2] = data[3] = 0;
    transfer(c, FPG_CMD(FPG_OP_LOAD, n + 1), 0, data, 1, 0, 0, NULL);
    transfer(c, FPG_CMD(FPG_OP_STORE, n), 100, NULL, 0, 1, 0, back);
    g_assert_cmpint(memcmp(back, data + 4, n * 16), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_ERROR), ==, 0);
    g_free(data);
    g_free(back);
    card_close(c);
}

static void test_full_duplex(void)
{
    Card *c = card_open(NULL);
    const uint32_t n = 5000;
    uint32_t *in = pattern(n, 3), *out = g_malloc(n * 16);
    uint32_t off, i;

    dma_setup(c);
    for (off = 0; off <= 2; off++) {
        memset(out, 0, n * 16);
        transfer(c, FPG_CMD(FPG_OP_NOP, n), 0, in, 1, 1, off, out);
        g_assert_cmpint(memcmp(out, in, n * 16), ==, 0);
    }
    transfer(c, FPG_CMD(FPG_OP_INV, n), 0, in, 1, 1, 1, out);
    for (i = 0; i < n * 4; i++) {
        g_assert_cmphex(out[i], ==, ~in[i]);
    }
    g_assert_cmpuint(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS) &
                     FPG_DMA_STATUS_ERROR, ==, 0);
    g_free(in);
    g_free(out);
    card_close(c);
}

/*
 * KdINT's patterns (two blocks in per ray, one out; KdINTB two out) on a
 * card without the function: every ray is answered, with exactly as many
 * "NSYN" blocks as the data sheet (section 5) promises, and nothing is
 * left behind for the next transfer.
 */
static void test_not_synthesized(void)
{
    Card *c = card_open(",functions=0");
    const uint32_t n = 3000;
    uint32_t *rays = pattern(2 * n, 13), *out = g_malloc(2 * n * 16 + 16);
    uint32_t i;

    dma_setup(c);
    memset(out, 0, 2 * n * 16 + 16);
    transfer(c, FPG_CMD(FPG_OP_KDINT, n), 0, rays, 2, 1, 1, out);
    for (i = 0; i < n * 4; i++) {
        g_assert_cmphex(out[i], ==, FPG_NOT_SYNTH_WORD);
    }
    /* not one block more: the rest of the last period is the empty word */
    g_assert_cmphex(qtest_readl(c->qts, OUT_BUF + n * 16), ==, FPG_EMPTY_WORD);
    g_assert_cmpuint(reg(c, FPG_REG_ERRCNT_BASE + FPG_ERRCNT_NOTSYNTH), ==, n);
    g_assert(reg(c, FPG_REG_ERROR) & FPG_ERR_NOT_SYNTH);
    g_assert_cmpuint(reg(c, FPG_REG_FINISHED), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_STATUS) & FPG_STATUS_ACTIVE, ==, 0);

    memset(out, 0, 2 * n * 16 + 16);
    transfer_batched(c, FPG_CMD(FPG_OP_KDINTB, n), 0, rays, 2, 2, 1, out);
    for (i = 0; i < n * 8; i++) {
        g_assert_cmphex(out[i], ==, FPG_NOT_SYNTH_WORD);
    }
    g_assert_cmphex(qtest_readl(c->qts, OUT_BUF + 2 * n * 16), ==,
                    FPG_EMPTY_WORD);
    g_assert_cmpuint(reg(c, FPG_REG_ERRCNT_BASE + FPG_ERRCNT_NOTSYNTH), ==,
                     2 * n);
    g_assert_cmpuint(reg(c, FPG_REG_FINISHED), ==, 0);
    /* the card still passes data through */
    transfer(c, FPG_CMD(FPG_OP_NOP, n), 0, rays, 1, 1, 1, out);
    g_assert_cmpint(memcmp(out, rays, n * 16), ==, 0);
    g_free(rays);
    g_free(out);
    card_close(c);
}

/*
 * Batched posting as the driver does it, full duplex, every offset. With
 * offset 2 a batch (outbuf / 1024 - 1 periods on top of the 2 periods its
 * predecessor left) holds more results than the output buffer before its
 * write descriptors are rung: the flow control of section 8 must hold the
 * input back, nothing may be lost.
 */
static void test_batched_posting(void)
{
    Card *c = card_open(NULL);
    const uint32_t n = 20000;
    uint32_t *in = pattern(n, 17), *out = g_malloc(n * 16);
    uint32_t off, i, bad;

    dma_setup(c);
    for (off = 0; off <= 2; off++) {
        memset(out, 0, n * 16);
        transfer_batched(c, FPG_CMD(FPG_OP_INV, n), 0, in, 1, 1, off, out);
        for (i = bad = 0; i < n * 4; i++) {
            bad += out[i] != ~in[i];
        }
        g_test_message("offset %u: %u of %u words differ, ERROR 0x%x", off,
                       bad, n * 4, reg(c, FPG_REG_ERROR));
        g_assert_cmpuint(bad, ==, 0);
        g_assert_cmpuint(reg(c, FPG_REG_ERROR), ==, 0);
    }
    g_assert_cmpuint(reg(c, FPG_REG_ERROR), ==, 0);
    g_free(in);
    g_free(out);
    card_close(c);

    /* the smallest output buffer the schedule accepts: one step per batch */
    c = card_open(",outbuf=2048");
    dma_setup(c);
    in = pattern(n, 19);
    out = g_malloc(n * 16);
    transfer_batched(c, FPG_CMD(FPG_OP_NOP, n), 0, in, 1, 1, 0, out);
    g_assert_cmpint(memcmp(out, in, n * 16), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_ERROR), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_FINISHED), ==, 0);
    g_free(in);
    g_free(out);
    card_close(c);
}

static void kdint_scene(bool batched)
{
    const char *path = getenv("FPGRAY_QTEST_DATA");
    gchar *file = NULL;
    gsize len = 0;
    uint32_t hdr[4], lines, nrays, i, bad = 0, hits = 0;
    struct fpg_chgscn scn;
    const uint8_t *p;
    uint32_t *load;
    struct outIntersectRay *out;
    const uint32_t *expect;
    Card *c;

    if (!path || !g_file_get_contents(path, &file, &len, NULL)) {
        g_test_skip("FPGRAY_QTEST_DATA not set or unreadable");
        return;
    }
    memcpy(hdr, file, 16);
    g_assert_cmphex(hdr[0], ==, 0x44545146u);
    lines = hdr[1];
    nrays = hdr[2];
    p = (const uint8_t *)file + 16;
    memcpy(&scn, p, sizeof(scn));
    p += sizeof(scn);
    c = card_open(NULL);
    dma_setup(c);
    load = g_malloc0((size_t)(lines + 1) * 16);
    load[0] = hdr[3] - 1;
    memcpy(load + 4, p, (size_t)lines * 16);
    p += (size_t)lines * 16;
    transfer(c, FPG_CMD(FPG_OP_LOAD, lines + 1), 0, load, 1, 0, 0, NULL);
    transfer(c, FPG_CMD(FPG_OP_CHGSCN, 1), 0, &scn, 4, 0, 0, NULL);
    out = g_malloc0((size_t)nrays * 16);
    if (batched) {
        transfer_batched(c, FPG_CMD(FPG_OP_KDINT, nrays), 0, p, 2, 1, 1, out);
    } else {
        transfer(c, FPG_CMD(FPG_OP_KDINT, nrays), 0, p, 2, 1, 1, out);
    }
    expect = (const uint32_t *)(p + (size_t)nrays * 32);
    for (i = 0; i < nrays; i++) {
        float t;

        memcpy(&t, &expect[4 * i + 2], 4);
        g_assert_cmpuint(out[i].rayid, ==, i);
        if (out[i].intersected != expect[4 * i]) {
            bad++;
            continue;
        }
        if (!expect[4 * i]) {
            continue;
        }
        hits++;
        if (out[i].primitiveid != expect[4 * i + 1] ||
            fabs(out[i].rtmax - t) > 1e-5 * t + 1e-6) {
            bad++;
        }
    }
    g_assert_cmpuint(bad, ==, 0);
    g_assert_cmpuint(hits, >, nrays / 10);
    g_assert_cmpuint(reg(c, FPG_REG_RAYS_LO), ==, nrays);
    g_free(load);
    g_free(out);
    g_free(file);
    card_close(c);
}

static void test_kdint_scene(void)
{
    kdint_scene(false);
}

static void test_kdint_scene_batched(void)
{
    kdint_scene(true);
}

static void test_bad_descriptors(void)
{
    Card *c = card_open(NULL);
    uint32_t s, done;

    dma_setup(c);
    /* host address beyond guest memory */
    s = post(c, true, 0xf00000000000ull, 16384, FPG_DESC_IRQ);
    done = wait_done(c, true, s);
    g_assert_cmphex(done & (FPG_DONE_VALID | FPG_DONE_ERROR), ==,
                    FPG_DONE_VALID | FPG_DONE_ERROR);
    g_assert_cmpuint((done & FPG_DONE_ECODE_MASK) >> FPG_DONE_ECODE_SHIFT, ==,
                     FPG_DMA_E_HOST_ADDR);
    g_assert_cmphex(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS) &
                    FPG_DMA_STATUS_ERROR, ==, FPG_DMA_STATUS_ERROR);
    g_assert_cmphex(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_ERR_ADDR_HI), ==,
                    0xf000);
    g_assert(rd32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS) & FPG_IRQ_RD_ERROR);
    g_assert(reg(c, FPG_REG_ERROR) & FPG_ERR_DMA);
    /* QEMU is alive and the controller recovers after an abort */
    g_assert_cmphex(reg(c, FPG_REG_ID), ==, FPG_ID_MAGIC);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL,
         FPG_DMA_CTRL_ABORT | FPG_DMA_CTRL_ENABLE);
    c->rd_slot = 0;
    g_assert_cmphex(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS), ==, 0);

    /* bad length, and a window range outside the window */
    s = post(c, true, IN_BUF, 17, 0);
    done = wait_done(c, true, s);
    g_assert_cmpuint((done & FPG_DONE_ECODE_MASK) >> FPG_DONE_ECODE_SHIFT, ==,
                     FPG_DMA_E_LENGTH);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL,
         FPG_DMA_CTRL_ABORT | FPG_DMA_CTRL_ENABLE);
    c->rd_slot = 0;
    {
        struct fpg_dma_desc d = { 0 };

        d.src_lo = (uint32_t)IN_BUF;
        d.dst_lo = FPG_WINDOW_SIZE - 16;
        d.bytes = 32;
        qtest_writel(c->qts, TABLE_RD, 0);
        qtest_memwrite(c->qts, TABLE_RD + 512, &d, sizeof(d));
        wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_LAST_PTR, 0);
        done = wait_done(c, true, 0);
        g_assert_cmpuint((done & FPG_DONE_ECODE_MASK) >> FPG_DONE_ECODE_SHIFT,
                         ==, FPG_DMA_E_WINDOW);
    }
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL,
         FPG_DMA_CTRL_ABORT | FPG_DMA_CTRL_ENABLE);
    wr32(c, FPG_REG_OFFSET(FPG_REG_ERROR), FPG_ERR_ALL);
    {
        uint32_t *in = pattern(10, 5), *out = g_malloc(160);

        c->rd_slot = c->wr_slot = 0;
        transfer(c, FPG_CMD(FPG_OP_NOP, 10), 0, in, 1, 1, 1, out);
        g_assert_cmpint(memcmp(in, out, 160), ==, 0);
        g_free(in);
        g_free(out);
    }
    card_close(c);
}

/* MSI goes to MSI_ADDR in guest RAM: a plain memory write we can watch. */
static void msi_setup(Card *c)
{
    uint8_t cap = qpci_find_capability(c->dev, PCI_CAP_ID_MSI, 0);
    uint16_t flags = qpci_config_readw(c->dev, cap + PCI_MSI_FLAGS);

    qpci_config_writel(c->dev, cap + PCI_MSI_ADDRESS_LO, (uint32_t)MSI_ADDR);
    if (flags & PCI_MSI_FLAGS_64BIT) {
        qpci_config_writel(c->dev, cap + PCI_MSI_ADDRESS_HI, 0);
        qpci_config_writew(c->dev, cap + PCI_MSI_DATA_64, MSI_DATA);
    } else {
        qpci_config_writew(c->dev, cap + PCI_MSI_DATA_32, MSI_DATA);
    }
    qpci_config_writew(c->dev, cap + PCI_MSI_FLAGS, flags | PCI_MSI_FLAGS_ENABLE);
    qtest_writel(c->qts, MSI_ADDR, 0);
}

static uint32_t one_irq_transfer(Card *c)
{
    uint32_t *in = pattern(64, 9), s;

    qtest_memwrite(c->qts, IN_BUF, in, 64 * 16);
    g_free(in);
    qtest_writel(c->qts, MSI_ADDR, 0);
    /* 64 zero blocks: the card ignores them, the descriptor completes */
    qtest_memset(c->qts, IN_BUF, 0, 1024);
    s = post(c, true, IN_BUF, 1024, FPG_DESC_IRQ);
    g_assert(wait_done(c, true, s) & FPG_DONE_VALID);
    g_usleep(20000);
    return qtest_readl(c->qts, MSI_ADDR);
}

static void test_msi(void)
{
    Card *c = card_open(NULL);

    dma_setup(c);
    msi_setup(c);
    wr32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK, FPG_IRQ_RD_DONE);
    g_assert_cmphex(one_irq_transfer(c), ==, MSI_DATA);
    g_assert(rd32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS) & FPG_IRQ_RD_DONE);
    wr32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS, FPG_IRQ_ALL);
    /* masked: no message */
    wr32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK, 0);
    g_assert_cmphex(one_irq_transfer(c), ==, 0);
    card_close(c);
}

static void test_fault_drop_irq(void)
{
    Card *c = card_open(",fault-drop-irqs=1");

    dma_setup(c);
    msi_setup(c);
    wr32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK, FPG_IRQ_RD_DONE);
    g_assert_cmphex(one_irq_transfer(c), ==, 0);        /* dropped */
    g_assert_cmphex(one_irq_transfer(c), ==, MSI_DATA); /* the next one */
    card_close(c);
}

static void test_fault_delay_and_corrupt(void)
{
    Card *c = card_open(",fault-delay-us=20000");
    uint32_t *in = pattern(2000, 11), *out = g_malloc(2000 * 16);
    gint64 t0 = g_get_monotonic_time();

    dma_setup(c);
    transfer(c, FPG_CMD(FPG_OP_NOP, 2000), 0, in, 1, 1, 1, out);
    g_assert_cmpint(memcmp(in, out, 2000 * 16), ==, 0); /* late, not wrong */
    g_assert_cmpint(g_get_monotonic_time() - t0, >=, 4 * 20000);
    card_close(c);

    c = card_open(",fault-corrupt=on");
    dma_setup(c);
    transfer(c, FPG_CMD(FPG_OP_NOP, 2000), 0, in, 1, 1, 1, out);
    g_assert_cmphex(out[0] & 0xff, ==, (in[0] & 0xff) ^ 0xff);
    g_assert_cmpint(memcmp(in + 1, out + 1, 2000 * 16 - 4), ==, 0);
    transfer(c, FPG_CMD(FPG_OP_NOP, 2000), 0, in, 1, 1, 1, out);
    g_assert_cmpint(memcmp(in, out, 2000 * 16), ==, 0); /* one shot */
    g_free(in);
    g_free(out);
    card_close(c);
}

static void test_fault_hang_and_watchdog(void)
{
    Card *c = card_open(",fault-hang=on");
    uint32_t s;

    dma_setup(c);
    wr32(c, FPG_RST_WDT_CTRL, 1);
    qtest_memset(c->qts, IN_BUF, 0, 1024);
    s = post(c, true, IN_BUF, 1024, 0);
    g_usleep(200000);
    g_assert_cmphex(qtest_readl(c->qts, TABLE_RD + 4 * s), ==, 0); /* hung */
    g_assert(reg(c, FPG_REG_STATUS) & FPG_STATUS_STALLED);
    qtest_clock_step(c->qts, 9500 * 1000 * 1000ll);
    g_usleep(200 * 1000);
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 0);
    qtest_clock_step(c->qts, 1000 * 1000 * 1000ll);
    /* the card's worker applies the tick: give it a moment of real time */
    for (int i = 0; i < 200 && reg(c, FPG_REG_RESETS) == 0; i++) {
        g_usleep(10 * 1000);
    }
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 1);
    g_assert(reg(c, FPG_REG_ERROR) & FPG_ERR_WATCHDOG);
    g_assert(rd32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_STATUS) & FPG_IRQ_WATCHDOG);
    /* the reset aborted the controllers; the card works again */
    wr32(c, FPG_RST_WDT_CTRL, 0);
    dma_setup(c);
    {
        uint32_t *in = pattern(100, 2), *out = g_malloc(1600);

        transfer(c, FPG_CMD(FPG_OP_INV, 100), 0, in, 1, 1, 1, out);
        g_assert_cmphex(out[0], ==, ~in[0]);
        g_free(in);
        g_free(out);
    }
    card_close(c);
}

static void test_watchdog_quiet_when_healthy(void)
{
    Card *c = card_open(NULL);

    wr32(c, FPG_RST_WDT_CTRL, 1);
    qtest_clock_step(c->qts, 60ll * 1000 * 1000 * 1000);
    g_usleep(200 * 1000); /* time for the worker to apply the ticks */
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 0);
    card_close(c);
}


/* ------------------------------------------------------------------ */
/* issue 11: the device defects                                        */
/* ------------------------------------------------------------------ */

#define DONE_ABORTED(id) (FPG_DONE_VALID | FPG_DONE_ERROR | \
                          (FPG_DMA_E_ABORTED << FPG_DONE_ECODE_SHIFT) | (id))

static uint32_t done_code(uint32_t done)
{
    return (done & FPG_DONE_ECODE_MASK) >> FPG_DONE_ECODE_SHIFT;
}

/* After a machine reset the BARs are gone: map them again. */
static void card_remap(Card *c)
{
    qpci_device_enable(c->dev);
    c->bar = qpci_iomap(c->dev, 0, NULL);
}

static void nop_works(Card *c)
{
    uint32_t *in = pattern(3000, 23), *out = g_malloc(3000 * 16);

    dma_setup(c);
    transfer(c, FPG_CMD(FPG_OP_NOP, 3000), 0, in, 1, 1, 1, out);
    g_assert_cmpint(memcmp(in, out, 3000 * 16), ==, 0);
    g_free(in);
    g_free(out);
}

/*
 * Defect 9: an ABORT while the worker sits in fault-delay-us. The aborted
 * descriptor is reported ABORTED at once; the worker must not write its
 * done word afterwards (the guest may have reused the table: the sentinel
 * stays), must not complete it (COMPLETED) and must not underflow the
 * queue (BUSY would stick and the table could not be set up again).
 */
static void test_abort_during_delay(void)
{
    Card *c = card_open(",fault-delay-us=300000");
    uint32_t s;

    dma_setup(c);
    qtest_memset(c->qts, IN_BUF, 0, FPG_DMA_PERIOD_BYTES);
    s = post(c, true, IN_BUF, FPG_DMA_PERIOD_BYTES, FPG_DESC_IRQ);
    g_usleep(100 * 1000);  /* the data is in; the completion is delayed */
    g_assert_cmphex(qtest_readl(c->qts, TABLE_RD + 4 * s), ==, 0);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL,
         FPG_DMA_CTRL_ABORT | FPG_DMA_CTRL_ENABLE);
    g_assert_cmphex(qtest_readl(c->qts, TABLE_RD + 4 * s), ==, DONE_ABORTED(s));
    g_assert_cmphex(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS), ==, 0);
    qtest_writel(c->qts, TABLE_RD + 4 * s, 0xdeadbeef); /* reused memory */
    g_usleep(500 * 1000);  /* well past the delay */
    g_assert_cmphex(qtest_readl(c->qts, TABLE_RD + 4 * s), ==, 0xdeadbeef);
    g_assert_cmpuint(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_COMPLETED), ==, 0);
    g_assert_cmphex(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS), ==, 0);

    /* the same with the card's reset command, on the write side (an idle
     * card answers empty words at once) */
    {
        dma_setup(c);
        s = post(c, false, OUT_BUF, FPG_DMA_PERIOD_BYTES, 0);
        g_usleep(100 * 1000);
        wr32(c, FPG_RST_RESET, FPG_RESET_KEY);
        g_assert_cmphex(rd32(c, FPG_RST_RESET), ==, FPG_RESET_ACK);
        g_assert_cmphex(qtest_readl(c->qts, TABLE_WR + 4 * s), ==,
                        DONE_ABORTED(s));
        qtest_writel(c->qts, TABLE_WR + 4 * s, 0xdeadbeef);
        g_usleep(500 * 1000);
        g_assert_cmphex(qtest_readl(c->qts, TABLE_WR + 4 * s), ==, 0xdeadbeef);
        g_assert_cmphex(rd32(c, FPG_DMA_WR_OFFSET + FPG_DMA_STATUS), ==, 0);
    }
    nop_works(c);
    card_close(c);
}

/*
 * Defect 9: a machine reset during the delay. The old worker wrote a done
 * word through the cleared table and divided by the ring size 0 (SIGFPE).
 */
static void test_machine_reset_during_delay(void)
{
    Card *c = card_open(",fault-delay-us=300000");
    QDict *r;

    dma_setup(c);
    qtest_memset(c->qts, IN_BUF, 0, FPG_DMA_PERIOD_BYTES);
    qtest_writel(c->qts, 0, 0x12345678); /* where a cleared table points */
    post(c, true, IN_BUF, FPG_DMA_PERIOD_BYTES, 0);
    g_usleep(100 * 1000);
    r = qtest_qmp(c->qts, "{'execute': 'system_reset'}");
    g_assert(qdict_haskey(r, "return"));
    qobject_unref(r);
    qtest_qmp_eventwait(c->qts, "RESET");
    g_usleep(500 * 1000);
    card_remap(c);
    g_assert_cmphex(reg(c, FPG_REG_ID), ==, FPG_ID_MAGIC); /* alive */
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 0);       /* power cycle */
    g_assert_cmphex(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS), ==, 0);
    g_assert_cmpuint(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_COMPLETED), ==, 0);
    g_assert_cmphex(qtest_readl(c->qts, 0), ==, 0x12345678);
    nop_works(c);
    card_close(c);
}

/*
 * The longest batch a guest can choose: every ray walks a leaf of 2^32 - 1
 * primitives in zeroed card RAM until the 2^22-step limit. Rays go in as
 * the driver sends them, the results are asked for.
 */
static void start_longest_batch(Card *c, uint32_t nrays)
{
    struct fpg_chgscn scn;
    struct inIntersectRay *rays = g_new0(struct inIntersectRay, nrays);
    struct fpg_cmd_block cb = { FPG_CMD(FPG_OP_KDINT, nrays), 0, { 0, 0 } };
    uint32_t i;

    memset(&scn, 0, sizeof(scn));
    for (i = 0; i < 3; i++) {
        scn.world_min[i] = -1;
        scn.world_max[i] = 1;
    }
    scn.flags = FPG_SCN_VALID;
    scn.root_flags = 3;           /* a leaf ... */
    scn.root_word2 = 0xffffffffu; /* ... of 2^32 - 1 primitives */
    scn.node_base = scn.prim_base = scn.primidx_base = 1;
    dma_setup(c);
    transfer(c, FPG_CMD(FPG_OP_CHGSCN, 1), 0, &scn, 4, 0, 0, NULL);
    for (i = 0; i < nrays; i++) {
        rays[i].rayid = i;
        rays[i].oz = -5;
        rays[i].dz = 1;
        rays[i].rtmax = INFINITY;
    }
    qtest_bufwrite(c->qts, IN_BUF, &cb, 16);
    qtest_bufwrite(c->qts, IN_BUF + 16, rays, nrays * 32);
    g_free(rays);
    for (i = 0; i * FPG_DMA_PERIOD_BLOCKS < 1 + 2 * nrays; i++) {
        post(c, true, IN_BUF + i * FPG_DMA_PERIOD_BYTES, FPG_DMA_PERIOD_BYTES, 0);
    }
    post(c, false, OUT_BUF, FPG_DMA_PERIOD_BYTES, 0);
    g_usleep(200 * 1000); /* the worker is deep in the rays now */
}

static gint64 qmp_status_us(Card *c)
{
    gint64 t0 = g_get_monotonic_time();
    QDict *r = qtest_qmp(c->qts, "{'execute': 'query-status'}");

    g_assert(qdict_haskey(r, "return"));
    qobject_unref(r);
    return g_get_monotonic_time() - t0;
}

/*
 * Defect 10: neither MMIO nor the monitor waits for intersection. For a
 * second of the longest batch, QMP query-status and register reads and
 * writes answer within 100 ms; then the reset command takes effect at
 * once and the card runs a transfer again.
 */
static void test_mmio_during_longest_batch(void)
{
    Card *c = card_open(NULL);
    gint64 start, worst_qmp = 0, worst_mmio = 0;
    int n = 0;

    start_longest_batch(c, 4096);
    start = g_get_monotonic_time();
    while (g_get_monotonic_time() - start < 1000 * 1000) {
        gint64 t0;

        worst_qmp = MAX(worst_qmp, qmp_status_us(c));
        t0 = g_get_monotonic_time();
        g_assert_cmphex(reg(c, FPG_REG_ID), ==, FPG_ID_MAGIC);
        reg(c, FPG_REG_FINISHED);
        g_assert(rd32(c, FPG_DMA_WR_OFFSET + FPG_DMA_STATUS) &
                 FPG_DMA_STATUS_BUSY);
        wr32(c, FPG_REG_OFFSET(FPG_REG_ERROR), FPG_ERR_ALL);
        wr32(c, FPG_RST_WDT_ALIVE, 1);
        worst_mmio = MAX(worst_mmio, (g_get_monotonic_time() - t0) / 5);
        n++;
        g_usleep(20 * 1000);
    }
    g_test_message("%d rounds during the batch: slowest query-status %" PRId64
                   " us, slowest register access %" PRId64 " us", n, worst_qmp,
                   worst_mmio);
    g_assert_cmpint(worst_qmp, <, 100 * 1000);
    g_assert_cmpint(worst_mmio, <, 100 * 1000);
    g_assert_cmpint(n, >=, 5);
    /* the batch is still running; the reset command ends it at once */
    g_assert(reg(c, FPG_REG_STATUS) & FPG_STATUS_ACTIVE);
    start = g_get_monotonic_time();
    wr32(c, FPG_RST_RESET, FPG_RESET_KEY);
    g_assert_cmphex(rd32(c, FPG_RST_RESET), ==, FPG_RESET_ACK);
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 1);
    g_assert_cmpuint(reg(c, FPG_REG_STATUS) & FPG_STATUS_ACTIVE, ==, 0);
    g_assert_cmphex(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS), ==, 0);
    g_assert_cmpint(g_get_monotonic_time() - start, <, 100 * 1000);
    g_assert_cmpint(qmp_status_us(c), <, 100 * 1000);
    nop_works(c);
    card_close(c);
}

/*
 * Defect 12: unplug during the longest batch. Unrealize must neither wait
 * for the batch nor leave the device half torn down: the unplug completes
 * at once, the monitor answers, and the guest's memory is left alone.
 * "At once" is measured against an unplug of an idle second card in the
 * same VM while the first one's batch runs: on a loaded host both wait
 * for the scheduler alike (seconds at load 13), and only waiting for the
 * batch's rays makes the busy card's unplug the longer one.
 */
static gint64 unplug_us(Card *c, const char *id, uint8_t slot)
{
    gint64 t0 = g_get_monotonic_time();

    qpci_unplug_acpi_device_test(c->qts, id, slot);
    return g_get_monotonic_time() - t0;
}

static void test_unplug_during_longest_batch(void)
{
    Card *c = card_open(",id=fp0 -device fpgray,id=fp1,addr=05.0");
    gint64 idle, busy;

    start_longest_batch(c, 4096);
    qtest_memset(c->qts, OUT_BUF, 0x5a, FPG_DMA_PERIOD_BYTES);
    idle = unplug_us(c, "fp1", 5);
    busy = unplug_us(c, "fp0", 4);
    g_test_message("unplug of the idle card took %" PRId64 " us, of the busy "
                   "one %" PRId64 " us", idle, busy);
    g_assert_cmpint(busy, <, 2 * idle + 1000 * 1000);
    g_assert_cmpint(qmp_status_us(c), <, 100 * 1000);
    g_usleep(300 * 1000);
    g_assert_cmphex(qtest_readl(c->qts, OUT_BUF), ==, 0x5a5a5a5a);
    g_assert_cmphex(qtest_readl(c->qts, TABLE_WR), ==, 0);
    card_close(c);
}

/* Defect 11: an output buffer smaller than one DMA period is refused. */
static void test_outbuf_limits(void)
{
    QTestState *qts = qtest_init("-L /usr/share/seabios -L /usr/share/qemu "
                                 "-nodefaults -machine pc -m 256M");
    QDict *r;

    r = qtest_qmp(qts, "{'execute': 'device_add', 'arguments': {"
                  "'driver': 'fpgray', 'id': 'small', 'outbuf': 1023}}");
    g_assert(qdict_haskey(r, "error"));
    qobject_unref(r);
    r = qtest_qmp(qts, "{'execute': 'device_add', 'arguments': {"
                  "'driver': 'fpgray', 'id': 'tiny', 'outbuf': 16}}");
    g_assert(qdict_haskey(r, "error"));
    qobject_unref(r);
    r = qtest_qmp(qts, "{'execute': 'device_add', 'arguments': {"
                  "'driver': 'fpgray', 'id': 'ok', 'outbuf': 1024}}");
    g_assert(qdict_haskey(r, "return"));
    qobject_unref(r);
    qtest_quit(qts);
}

/*
 * Defect 11: flow control for the smallest output buffers the device
 * accepts (the schedule refuses them, a driver of its own may not): every
 * descriptor of a 5000-block NOP posted at once, nothing overflows, every
 * block comes back.
 */
/*
 * A NOP of n blocks (pattern seed `seed`) in whole DMA periods: the stream
 * written to IN_BUF and a read and a write descriptor per period posted,
 * no doorbell rung. Returns the stream; *last is the last descriptor.
 */
static uint32_t *post_nop_periods(Card *c, uint32_t n, uint32_t seed,
                                  uint32_t *last)
{
    const uint32_t periods = (n + 1 + 1023) / 1024;
    uint32_t *in = pattern(n + 1, seed), i;

    in[0] = FPG_CMD(FPG_OP_NOP, n);
    in[1] = in[2] = in[3] = 0;
    dma_setup(c);
    qtest_memset(c->qts, IN_BUF, 0, periods * FPG_DMA_PERIOD_BYTES);
    qtest_bufwrite(c->qts, IN_BUF, in, (n + 1) * 16);
    *last = 0;
    for (i = 0; i < periods; i++) {
        put_desc(c, false, OUT_BUF + i * FPG_DMA_PERIOD_BYTES,
                 FPG_DMA_PERIOD_BYTES, 0);
        *last = put_desc(c, true, IN_BUF + i * FPG_DMA_PERIOD_BYTES,
                         FPG_DMA_PERIOD_BYTES, 0);
    }
    return in;
}

/* The NOP of post_nop_periods came back whole and left the card clean. */
static void check_nop_echo(Card *c, const uint32_t *in, uint32_t n)
{
    uint32_t *out = g_malloc(n * 16);

    qtest_bufread(c->qts, OUT_BUF, out, n * 16);
    g_assert_cmpint(memcmp(out, in + 4, n * 16), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_ERROR), ==, 0);
    g_assert_cmpuint(reg(c, FPG_REG_FINISHED), ==, 0);
    g_free(out);
}

static void test_flow_control_small_outbuf(void)
{
    static const char *const props[] = { ",outbuf=1024", ",outbuf=1500" };
    const uint32_t n = 5000;
    uint32_t k, last;

    for (k = 0; k < ARRAY_SIZE(props); k++) {
        Card *c = card_open(props[k]);
        uint32_t *in = post_nop_periods(c, n, 31, &last);

        ring(c, true, last); /* input first: an idle card answers empty words */
        ring(c, false, last);
        g_assert(wait_done(c, false, last) & FPG_DONE_VALID);
        check_nop_echo(c, in, n);
        g_free(in);
        card_close(c);
    }
}

/*
 * A doorbell that comes while the worker is in a round that finds nothing
 * to do is not lost. The flaky flow-control-small-outbuf above: the worker
 * fed the first read period, then, in its next round, found the input held
 * back by the flow control (1023 results + a period > 1500) and no write
 * descriptor yet; the write doorbell came while that round was ending, and
 * the worker went to sleep with it queued, until the watchdog's next tick,
 * which in a qtest (the virtual clock stands still) never comes. Under
 * load the round's few microseconds were wide enough; x-idle-delay-us
 * makes them 400 ms, and the doorbell is rung 200 ms into them.
 */
static void test_doorbell_during_idle_round(void)
{
    const uint32_t n = 5000;
    Card *c = card_open(",outbuf=1500,x-idle-delay-us=400000");
    uint32_t last;
    uint32_t *in = post_nop_periods(c, n, 37, &last);

    /* past the worker's first, idle, round at start-up */
    g_usleep(600 * 1000);
    ring(c, true, last);
    /* the first period is in; the next round is held back and idles */
    g_assert_cmphex(wait_done(c, true, 0), ==, FPG_DONE_VALID | 0);
    g_usleep(200 * 1000);
    g_assert_cmphex(qtest_readl(c->qts, TABLE_RD + 4), ==, 0);
    ring(c, false, last);
    g_assert(wait_done(c, false, last) & FPG_DONE_VALID);
    check_nop_echo(c, in, n);
    g_free(in);
    card_close(c);
}

/* Defect 12: registers are 32 bits; other widths read all ones. */
static void test_access_widths(void)
{
    Card *c = card_open(NULL);
    uint32_t id = FPG_REG_OFFSET(FPG_REG_ID);

    g_assert_cmphex(qpci_io_readb(c->dev, c->bar, id), ==, 0xff);
    g_assert_cmphex(qpci_io_readw(c->dev, c->bar, id), ==, 0xffff);
    g_assert_cmphex(qpci_io_readq(c->dev, c->bar, id), ==, UINT64_MAX);
    g_assert_cmphex(rd32(c, id + 1), ==, 0xffffffff);   /* unaligned */
    g_assert_cmphex(rd32(c, id), ==, FPG_ID_MAGIC);
    /* and other widths are ignored on write: no reset, no watchdog */
    qpci_io_writeb(c->dev, c->bar, FPG_RST_RESET, 0x21);
    qpci_io_writew(c->dev, c->bar, FPG_RST_WDT_CTRL, 1);
    qpci_io_writeq(c->dev, c->bar, FPG_RST_RESET, FPG_RESET_KEY);
    wr32(c, FPG_RST_RESET + 2, FPG_RESET_KEY);
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 0);
    g_assert_cmpuint(rd32(c, FPG_RST_WDT_CTRL), ==, 0);
    card_close(c);
}

/* Defect 12: a reserved descriptor field set is a TABLE error. */
static void test_reserved_desc_fields(void)
{
    Card *c = card_open(NULL);
    struct fpg_dma_desc d;
    uint32_t done, k;

    for (k = 0; k < 3; k++) {
        dma_setup(c);
        memset(&d, 0, sizeof(d));
        d.src_lo = (uint32_t)IN_BUF;
        d.bytes = 1024;
        d.ctrl = 7u << FPG_DESC_ID_SHIFT;
        if (k < 2) {
            d.rsvd[k] = 1;
        } else {
            d.ctrl |= 1u << 1; /* a reserved control bit */
        }
        qtest_writel(c->qts, TABLE_RD, 0);
        qtest_memwrite(c->qts, TABLE_RD + 512, &d, sizeof(d));
        wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_LAST_PTR, 0);
        done = wait_done(c, true, 0);
        g_assert_cmphex(done & ~FPG_DONE_ECODE_MASK, ==,
                        FPG_DONE_VALID | FPG_DONE_ERROR | 7);
        g_assert_cmpuint(done_code(done), ==, FPG_DMA_E_TABLE);
        g_assert_cmphex(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS), ==,
                        FPG_DMA_STATUS_ERROR |
                        (FPG_DMA_E_TABLE << FPG_DMA_STATUS_ECODE_SHIFT));
        g_assert_cmpuint(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_COMPLETED), ==, 0);
        wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ABORT);
    }
    wr32(c, FPG_REG_OFFSET(FPG_REG_ERROR), FPG_ERR_ALL);
    nop_works(c);
    card_close(c);
}

/*
 * Defect 12: ABORT completes every queued descriptor with ABORTED. Three
 * write descriptors wait for results whose input never comes.
 */
/*
 * DMA aimed at the card's own BAR re-enters the device from inside it (its
 * lock and the BQL held): refused, reads all ones and writes nothing. It
 * froze the whole VM before (the worker waited for its own lock with the
 * BQL held). Input read from the BAR, results written to it, then the
 * descriptor table itself in the BAR; the monitor answers, and the card
 * works after an abort.
 */
static void test_dma_into_own_bar(void)
{
    Card *c = card_open(NULL);
    uint64_t bar = c->bar.addr;
    uint32_t s, done, st;
    gint64 end;
    QDict *rsp;

    g_assert(bar);
    dma_setup(c);
    s = post(c, true, bar, 16, FPG_DESC_IRQ);
    done = wait_done(c, true, s);
    g_assert_cmphex(done & (FPG_DONE_VALID | FPG_DONE_ERROR), ==,
                    FPG_DONE_VALID);
    /* an idle card's results are empty words: all ones, aimed at IRQ_MASK */
    g_assert_cmphex(rd32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK), ==, 0);
    s = post(c, false, bar + FPG_DMA_IRQ_OFFSET, 16, 0);
    done = wait_done(c, false, s);
    g_assert_cmphex(done & (FPG_DONE_VALID | FPG_DONE_ERROR), ==,
                    FPG_DONE_VALID);
    g_assert_cmphex(rd32(c, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK), ==, 0);
    /* a table in the BAR: the descriptor reads as all ones, reserved bits
     * set, so the controller halts with TABLE */
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ABORT);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_TABLE_LO, (uint32_t)bar);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_TABLE_HI, (uint32_t)(bar >> 32));
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ENABLE);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_LAST_PTR, 0);
    end = g_get_monotonic_time() + WAIT_US;
    do {
        st = rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS);
        if (st & FPG_DMA_STATUS_ERROR) {
            break;
        }
        g_usleep(100);
    } while (g_get_monotonic_time() < end);
    g_assert_cmphex(st & FPG_DMA_STATUS_ERROR, ==, FPG_DMA_STATUS_ERROR);
    g_assert_cmpuint((st >> FPG_DMA_STATUS_ECODE_SHIFT) & 0xff, ==,
                     FPG_DMA_E_TABLE);
    rsp = qtest_qmp(c->qts, "{ 'execute': 'query-status' }");
    g_assert(qdict_haskey(rsp, "return"));
    qobject_unref(rsp);
    wr32(c, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ABORT);
    wr32(c, FPG_REG_OFFSET(FPG_REG_ERROR), FPG_ERR_ALL);
    nop_works(c);
    card_close(c);
}

static void test_abort_reports_aborted(void)
{
    Card *c = card_open(NULL);
    uint32_t *in = pattern(1023, 29), w[3], k, lost;

    dma_setup(c);
    /* a NOP of 5000 units with only 1023 of them sent */
    in[0] = FPG_CMD(FPG_OP_NOP, 5000);
    in[1] = in[2] = in[3] = 0;
    qtest_memwrite(c->qts, IN_BUF, in, 1024 * 16);
    g_free(in);
    g_assert(wait_done(c, true, post(c, true, IN_BUF, 1024 * 16, 0)) &
             FPG_DONE_VALID);
    for (k = 0; k < 3; k++) {
        w[k] = post(c, false, OUT_BUF + k * FPG_DMA_PERIOD_BYTES,
                    FPG_DMA_PERIOD_BYTES, 0);
    }
    g_usleep(100 * 1000);
    for (k = 0; k < 3; k++) {
        g_assert_cmphex(qtest_readl(c->qts, TABLE_WR + 4 * w[k]), ==, 0);
    }
    g_assert(rd32(c, FPG_DMA_WR_OFFSET + FPG_DMA_STATUS) & FPG_DMA_STATUS_BUSY);
    wr32(c, FPG_DMA_WR_OFFSET + FPG_DMA_CTRL,
         FPG_DMA_CTRL_ABORT | FPG_DMA_CTRL_ENABLE);
    for (k = 0; k < 3; k++) {
        g_assert_cmphex(qtest_readl(c->qts, TABLE_WR + 4 * w[k]), ==,
                        DONE_ABORTED(w[k]));
    }
    g_assert_cmphex(rd32(c, FPG_DMA_WR_OFFSET + FPG_DMA_STATUS), ==, 0);
    lost = rd32(c, FPG_DMA_WR_OFFSET + FPG_DMA_COMPLETED);
    g_assert_cmpuint(lost, ==, 0);
    /* nothing queued: an abort reports nothing */
    qtest_writel(c->qts, TABLE_WR, 0);
    wr32(c, FPG_DMA_WR_OFFSET + FPG_DMA_CTRL, FPG_DMA_CTRL_ABORT);
    g_assert_cmphex(qtest_readl(c->qts, TABLE_WR), ==, 0);
    wr32(c, FPG_RST_RESET, FPG_RESET_KEY);
    nop_works(c);
    card_close(c);
}

/* ------------------------------------------------------------------ */
/* the card's clock: design= and the timing registers (docs/timing.md) */
/* ------------------------------------------------------------------ */

#define NTM (FPG_REG_TM_LAST - FPG_REG_TM_BASE + 1)

/* What fpgray-qtest-timing computed on the in-process card model. */
typedef struct TimingExpect {
    gchar *file;
    const uint32_t *after_batch, *picks, *after_reset;
    uint32_t npicks;
} TimingExpect;

static bool timing_expect_load(TimingExpect *e)
{
    const char *path = getenv("FPGRAY_QTEST_TIMING");
    gsize len = 0;
    const uint32_t *w;

    if (!path || !g_file_get_contents(path, &e->file, &len, NULL)) {
        return false;
    }
    w = (const uint32_t *)e->file;
    g_assert_cmpuint(len, >=, 12);
    g_assert_cmphex(w[0], ==, 0x54545146u);
    g_assert_cmpuint(w[1], ==, NTM);
    e->npicks = w[2];
    g_assert_cmpuint(len, ==, 4 * (3 + 2 * NTM + 9 * e->npicks));
    e->after_batch = w + 3;
    e->picks = e->after_batch + NTM;
    e->after_reset = e->picks + 9 * e->npicks;
    return true;
}

/* The qtest data's scene loaded and its rays run as one KdINT batch. */
static uint32_t timing_scene_batch(Card *c)
{
    gchar *file = NULL;
    gsize len = 0;
    uint32_t hdr[4], *load;
    struct fpg_chgscn scn;
    const uint8_t *p;
    void *out;

    g_assert(g_file_get_contents(getenv("FPGRAY_QTEST_DATA"), &file, &len,
                                 NULL));
    memcpy(hdr, file, 16);
    p = (const uint8_t *)file + 16;
    memcpy(&scn, p, sizeof(scn));
    p += sizeof(scn);
    load = g_malloc0((size_t)(hdr[1] + 1) * 16);
    load[0] = hdr[3] - 1;
    memcpy(load + 4, p, (size_t)hdr[1] * 16);
    p += (size_t)hdr[1] * 16;
    dma_setup(c);
    transfer(c, FPG_CMD(FPG_OP_LOAD, hdr[1] + 1), 0, load, 1, 0, 0, NULL);
    transfer(c, FPG_CMD(FPG_OP_CHGSCN, 1), 0, &scn, 4, 0, 0, NULL);
    out = g_malloc0((size_t)hdr[2] * 16);
    transfer(c, FPG_CMD(FPG_OP_KDINT, hdr[2]), 0, p, 2, 1, 1, out);
    g_free(out);
    g_free(load);
    g_free(file);
    return hdr[2];
}

/* Every timing word, read in word order (CYCLES_LO latches CYCLES_HI),
 * equal to the in-process card's; with `but_selection` all but RAY_SELECT
 * and the selected ray's RAY_OPS. */
static void timing_words_equal(Card *c, const uint32_t *expect,
                               const char *when, bool but_selection)
{
    uint32_t i;

    for (i = 0; i < NTM; i++) {
        uint32_t got = reg(c, FPG_REG_TM_BASE + i);

        if (but_selection && FPG_REG_TM_BASE + i >= FPG_REG_TM_RAY_SELECT &&
            FPG_REG_TM_BASE + i < FPG_REG_TM_RAY_OPS + 8) {
            continue;
        }

        if (got != expect[i]) {
            g_test_message("%s: word %u: device 0x%x, in-process card 0x%x",
                           when, FPG_REG_TM_BASE + i, got, expect[i]);
        }
        g_assert_cmphex(got, ==, expect[i]);
    }
}

static void timing_ray_ops_equal(Card *c, const uint32_t *pick)
{
    uint32_t k;

    g_assert_cmpuint(reg(c, FPG_REG_TM_RAY_SELECT), ==, pick[0]);
    for (k = 0; k < 8; k++) {
        g_assert_cmphex(reg(c, FPG_REG_TM_RAY_OPS + k), ==, pick[1 + k]);
    }
}

/*
 * -device fpgray,design=1ILs: after a batch of the teapot's rays every
 * FPG_REG_TM_* word equals the in-process card model's for the same
 * transfers; the per-ray counts of selected rays; after a reset command
 * at once (the snapshot's visible effect) and once the worker confirmed it.
 */
static void test_timing_registers(void)
{
    TimingExpect e = { 0 };
    uint32_t nrays, k;
    Card *c;

    if (!getenv("FPGRAY_QTEST_DATA") || !timing_expect_load(&e)) {
        g_test_skip("FPGRAY_QTEST_DATA or FPGRAY_QTEST_TIMING not set");
        return;
    }
    c = card_open(",design=1ILs");
    /* before any ray: timed, the statistics of an "s" design, table 5.1's
     * one traversal and one intersection instance; no cycles yet */
    g_assert_cmphex(reg(c, FPG_REG_TM_STATUS), ==,
                    FPG_TM_STATUS_TIMED | FPG_TM_STATUS_STATS |
                    1u << FPG_TM_STATUS_TRAV_SHIFT |
                    1u << FPG_TM_STATUS_ISECT_SHIFT);
    g_assert_cmpuint(reg(c, FPG_REG_TM_CYCLES_LO), ==, 0);
    nrays = timing_scene_batch(c);
    timing_words_equal(c, e.after_batch, "after the batch", false);
    /* FPGRayIF takes a ray every 2 cycles (thesis 5.2): a bound of its own */
    g_assert_cmpuint(reg(c, FPG_REG_TM_LAST_KD), >=, 2 * (nrays - 1));
    g_assert_cmpuint(reg(c, FPG_REG_TM_LAST_CYCLES), >,
                     reg(c, FPG_REG_TM_LAST_KD));
    for (k = 0; k < e.npicks; k++) {
        const uint32_t *pick = e.picks + 9 * k;

        wr32(c, FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT), pick[0]);
        timing_ray_ops_equal(c, pick);
    }
    wr32(c, FPG_RST_RESET, FPG_RESET_KEY);
    g_assert_cmphex(rd32(c, FPG_RST_RESET), ==, FPG_RESET_ACK);
    timing_words_equal(c, e.after_reset, "right after the reset", false);
    nop_works(c);
    timing_words_equal(c, e.after_reset, "after the reset, confirmed", false);
    g_free(e.file);
    card_close(c);
}

/*
 * RAY_SELECT while the worker is busy (a delayed completion): each RAY_OPS
 * word answers the empty word or the newly selected ray's count, never the
 * previously selected ray's, and the new ray's once the worker is done.
 */
static void test_timing_select_while_busy(void)
{
    TimingExpect e = { 0 };
    const uint32_t *was, *pick;
    uint32_t s, k, empty = 0;
    Card *c;

    if (!getenv("FPGRAY_QTEST_DATA") || !timing_expect_load(&e)) {
        g_test_skip("FPGRAY_QTEST_DATA or FPGRAY_QTEST_TIMING not set");
        return;
    }
    g_assert_cmpuint(e.npicks, >=, 2);
    was = e.picks;
    pick = e.picks + 9;
    /* the two rays' counts differ, or a stale answer could not be seen */
    g_assert(memcmp(was + 1, pick + 1, 8 * 4) != 0);
    c = card_open(",design=1ILs,fault-delay-us=20000");
    timing_scene_batch(c);
    wr32(c, FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT), was[0]);
    timing_ray_ops_equal(c, was);
    qtest_memset(c->qts, IN_BUF, 0, FPG_DMA_PERIOD_BYTES); /* NOPs */
    s = post(c, true, IN_BUF, FPG_DMA_PERIOD_BYTES, 0);
    g_usleep(5 * 1000); /* the worker holds the card in the delay */
    wr32(c, FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT), pick[0]);
    g_assert_cmpuint(reg(c, FPG_REG_TM_RAY_SELECT), ==, pick[0]);
    for (k = 0; k < 8; k++) {
        uint32_t v = reg(c, FPG_REG_TM_RAY_OPS + k);

        if (v == FPG_EMPTY_WORD) {
            empty++;
        } else {
            g_assert_cmphex(v, ==, pick[1 + k]);
        }
    }
    g_test_message("%u of 8 RAY_OPS words not ready while busy", empty);
    g_assert(wait_done(c, true, s) & FPG_DONE_VALID);
    timing_ray_ops_equal(c, pick);
    timing_words_equal(c, e.after_batch, "after the delayed NOPs", true);
    g_free(e.file);
    card_close(c);
}

/* Untimed (the default) and a design without statistics ("3I"). */
static void test_timing_untimed_and_plain(void)
{
    Card *c = card_open(NULL);
    uint32_t w;

    wr32(c, FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT), 3);
    nop_works(c);
    for (w = FPG_REG_TM_BASE; w <= FPG_REG_TM_LAST; w++) {
        g_assert_cmphex(reg(c, w), ==, FPG_EMPTY_WORD);
    }
    card_close(c);

    c = card_open(",design=3I");
    g_assert_cmphex(reg(c, FPG_REG_TM_STATUS), ==,
                    FPG_TM_STATUS_TIMED | 3u << FPG_TM_STATUS_TRAV_SHIFT |
                    1u << FPG_TM_STATUS_ISECT_SHIFT);
    if (getenv("FPGRAY_QTEST_DATA")) {
        timing_scene_batch(c);
        g_assert_cmpuint(reg(c, FPG_REG_TM_LAST_CYCLES), >, 0);
        g_assert_cmpuint(reg(c, FPG_REG_TM_CYCLES_LO), ==,
                         reg(c, FPG_REG_TM_LAST_CYCLES));
        g_assert_cmpuint(reg(c, FPG_REG_TM_CYCLES_HI), ==, 0);
    }
    wr32(c, FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT), 3);
    for (w = FPG_REG_TM_LAST_KD; w <= FPG_REG_TM_LAST; w++) {
        g_assert_cmphex(reg(c, w), ==, FPG_EMPTY_WORD);
    }
    card_close(c);
}

/* A design the card does not know is refused with the reason. */
static void test_timing_bad_design(void)
{
    static const char *const bad[][2] = {
        { "5Is", "5Is" },
        { "custom,frobs=1", "frobs" },
        { "custom,traversal=0", "traversal" },
    };
    QTestState *qts = qtest_init("-L /usr/share/seabios -L /usr/share/qemu "
                                 "-nodefaults -machine pc -m 256M");
    QDict *r;
    uint32_t i;

    for (i = 0; i < ARRAY_SIZE(bad); i++) {
        const char *desc;

        r = qtest_qmp(qts, "{'execute': 'device_add', 'arguments': {"
                      "'driver': 'fpgray', 'id': 'bad', 'design': %s}}",
                      bad[i][0]);
        g_assert(qdict_haskey(r, "error"));
        desc = qdict_get_str(qdict_get_qdict(r, "error"), "desc");
        g_test_message("design=%s: %s", bad[i][0], desc);
        g_assert(strstr(desc, "design"));
        g_assert(strstr(desc, bad[i][1]));
        qobject_unref(r);
    }
    r = qtest_qmp(qts, "{'execute': 'device_add', 'arguments': {"
                  "'driver': 'fpgray', 'id': 'ok', 'design': "
                  "'custom,traversal=4,intersect=1,cache=256,stacks=128'}}");
    g_assert(qdict_haskey(r, "return"));
    qobject_unref(r);
    qtest_quit(qts);
}

int main(int argc, char **argv)
{
    g_test_init(&argc, &argv, NULL);
    qtest_add_func("/fpgray/identity", test_identity);
    qtest_add_func("/fpgray/timing/registers", test_timing_registers);
    qtest_add_func("/fpgray/timing/select-while-busy",
                   test_timing_select_while_busy);
    qtest_add_func("/fpgray/timing/untimed-and-plain",
                   test_timing_untimed_and_plain);
    qtest_add_func("/fpgray/timing/bad-design", test_timing_bad_design);
    qtest_add_func("/fpgray/reset", test_reset);
    qtest_add_func("/fpgray/load-store", test_load_store);
    qtest_add_func("/fpgray/full-duplex", test_full_duplex);
    qtest_add_func("/fpgray/kdint-scene", test_kdint_scene);
    qtest_add_func("/fpgray/bad-descriptors", test_bad_descriptors);
    qtest_add_func("/fpgray/msi", test_msi);
    qtest_add_func("/fpgray/fault/drop-irq", test_fault_drop_irq);
    qtest_add_func("/fpgray/fault/delay-and-corrupt", test_fault_delay_and_corrupt);
    qtest_add_func("/fpgray/fault/hang-and-watchdog", test_fault_hang_and_watchdog);
    qtest_add_func("/fpgray/watchdog-quiet", test_watchdog_quiet_when_healthy);
    qtest_add_func("/fpgray/not-synthesized", test_not_synthesized);
    qtest_add_func("/fpgray/batched-posting", test_batched_posting);
    qtest_add_func("/fpgray/kdint-scene-batched", test_kdint_scene_batched);
    qtest_add_func("/fpgray/issue11/abort-during-delay", test_abort_during_delay);
    qtest_add_func("/fpgray/issue11/machine-reset-during-delay",
                   test_machine_reset_during_delay);
    qtest_add_func("/fpgray/issue11/mmio-during-longest-batch",
                   test_mmio_during_longest_batch);
    qtest_add_func("/fpgray/issue11/unplug-during-longest-batch",
                   test_unplug_during_longest_batch);
    qtest_add_func("/fpgray/issue11/outbuf-limits", test_outbuf_limits);
    qtest_add_func("/fpgray/issue11/flow-control-small-outbuf",
                   test_flow_control_small_outbuf);
    qtest_add_func("/fpgray/issue11/doorbell-during-idle-round",
                   test_doorbell_during_idle_round);
    qtest_add_func("/fpgray/issue11/access-widths", test_access_widths);
    qtest_add_func("/fpgray/issue11/reserved-desc-fields",
                   test_reserved_desc_fields);
    qtest_add_func("/fpgray/issue12/dma-into-own-bar", test_dma_into_own_bar);
    qtest_add_func("/fpgray/issue11/abort-reports-aborted",
                   test_abort_reports_aborted);
    return g_test_run();
}
