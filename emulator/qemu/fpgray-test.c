/*
 * QTest for the FPGRay PCI device (-device fpgray): registers, resetter,
 * watchdog on the virtual clock, DMA through both descriptor controllers
 * per the shared period schedule, MSI, a real scene against a brute-force
 * reference, bad descriptors and every fault-injection property.
 *
 * FPGRAY_QTEST_DATA names the scene data made by fpgray-qtest-data.
 *
 * SPDX-License-Identifier: MIT
 */

#include "qemu/osdep.h"
#include <math.h>
#include "libqtest.h"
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

/* Queue one descriptor; returns its slot. */
static uint32_t post(Card *c, bool read_dir, uint64_t host, uint32_t bytes,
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
    wr32(c, (read_dir ? FPG_DMA_RD_OFFSET : FPG_DMA_WR_OFFSET) +
         FPG_DMA_LAST_PTR, i);
    *slot = (i + 1) % FPG_DMA_TABLE_ENTRIES;
    return i;
}

/* Wait for a done word; returns it (0 on timeout). */
static uint32_t wait_done(Card *c, bool read_dir, uint32_t slot)
{
    uint64_t at = (read_dir ? TABLE_RD : TABLE_WR) + 4 * slot;
    int waited;

    for (waited = 0; waited < WAIT_US; waited += 100) {
        uint32_t v = qtest_readl(c->qts, at);

        if (v & FPG_DONE_VALID) {
            return v;
        }
        g_usleep(100);
    }
    return 0;
}

/*
 * One transfer per include/fpgray/schedule.h, as the driver does it:
 * command block and units from IN_BUF, results to OUT_BUF.
 */
static void transfer(Card *c, uint32_t cmd, uint32_t arg, const void *units,
                     uint32_t rdp, uint32_t wrp, uint32_t offset, void *out)
{
    struct fpg_sched s = { 0 };
    struct fpg_sched_iter it = { 0, 0, 0 };
    struct fpg_period pr, pw;
    struct fpg_cmd_block cb = { cmd, arg, { 0, 0 } };
    uint64_t padded;

    g_assert_cmpint(fpg_sched_init(&s, cmd, rdp, wrp, offset,
                                   reg(c, FPG_REG_OUTBUF_SIZE)), ==, 0);
    padded = (uint64_t)s.rd_periods * FPG_DMA_PERIOD_BYTES;
    qtest_bufwrite(c->qts, IN_BUF, &cb, 16);
    if (s.in_blocks > 1) {
        qtest_bufwrite(c->qts, IN_BUF + 16, units, (s.in_blocks - 1) * 16);
    }
    /* the zero padding of the last period */
    qtest_memset(c->qts, IN_BUF + s.in_blocks * 16, 0, padded - s.in_blocks * 16);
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
    /* two blocks in per unit, one out: KdINT's patterns on NOT_SYNTH data */
    g_assert_cmpuint(rd32(c, FPG_DMA_RD_OFFSET + FPG_DMA_STATUS) &
                     FPG_DMA_STATUS_ERROR, ==, 0);
    g_free(in);
    g_free(out);
    card_close(c);
}

static void test_kdint_scene(void)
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
    transfer(c, FPG_CMD(FPG_OP_KDINT, nrays), 0, p, 2, 1, 1, out);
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
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 0);
    qtest_clock_step(c->qts, 1000 * 1000 * 1000ll);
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
    g_assert_cmpuint(reg(c, FPG_REG_RESETS), ==, 0);
    card_close(c);
}

int main(int argc, char **argv)
{
    g_test_init(&argc, &argv, NULL);
    qtest_add_func("/fpgray/identity", test_identity);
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
    return g_test_run();
}
