/* SPDX-License-Identifier: MIT */
/*
 * FPGRay device interface: the contract between the card (or its model), the
 * kernel driver and the user-space library.
 *
 * Plain C, fixed-width types, no code that runs. Usable from the Linux kernel
 * (define __KERNEL__ before including, as kbuild does), from QEMU and from
 * user space (C11 or C++17). docs/device.md is the data sheet for everything
 * defined here; the two are kept in step.
 *
 * Units: a "block" is 128 bits (16 bytes), the width of the card's PCIe data
 * path and of one line of card RAM. All multi-byte values are little-endian.
 */
#ifndef FPGRAY_HW_H
#define FPGRAY_HW_H

#ifdef __KERNEL__
#include <linux/types.h>
#include <linux/build_bug.h>
typedef __u8 fpg_u8;
typedef __u32 fpg_u32;
typedef __u64 fpg_u64;
#define FPG_STATIC_ASSERT(cond, msg) static_assert(cond, msg)
#else
#include <stdint.h>
typedef uint8_t fpg_u8;
typedef uint32_t fpg_u32;
typedef uint64_t fpg_u64;
#ifdef __cplusplus
#define FPG_STATIC_ASSERT(cond, msg) static_assert(cond, msg)
#else
#define FPG_STATIC_ASSERT(cond, msg) _Static_assert(cond, msg)
#endif
#endif

/* ------------------------------------------------------------------------ */
/* PCI identity                                                              */
/* ------------------------------------------------------------------------ */

#define FPG_PCI_VENDOR_ID        0x1172u   /* Altera (the thesis' Arria V card) */
#define FPG_PCI_DEVICE_ID        0xf9a7u   /* "FPGRay" */
#define FPG_PCI_SUBVENDOR_ID     0x1172u
#define FPG_PCI_SUBDEVICE_ID     0x0001u
#define FPG_PCI_CLASS            0x120000u /* processing accelerator */
#define FPG_PCI_REVISION         0x01u

/* Interface version reported by FPG_REG_VERSION: major << 16 | minor. */
#define FPG_VERSION_MAJOR        1u
#define FPG_VERSION_MINOR        0u
#define FPG_VERSION              ((FPG_VERSION_MAJOR << 16) | FPG_VERSION_MINOR)
#define FPG_ID_MAGIC             0x46504752u /* "FPGR" */

/* ------------------------------------------------------------------------ */
/* BAR map. BAR0: 1 MiB, 32-bit, non-prefetchable memory. All registers are  */
/* 32 bits wide and must be accessed with aligned 32-bit loads and stores.   */
/* ------------------------------------------------------------------------ */

#define FPG_BAR                  0
#define FPG_BAR_SIZE             0x100000u

/*
 * FPGRayIF data window: 32768 blocks. Stores append to the card's input
 * stream (a block is taken when its last 32-bit word, offset 12, is
 * written); loads take from the output stream (a block is consumed when its
 * last word is read). The DMA engine moves whole blocks through the same
 * window. The address inside the window does not reorder the stream.
 */
#define FPG_WINDOW_OFFSET        0x00000u
#define FPG_WINDOW_SIZE          0x80000u
#define FPG_WINDOW_BLOCKS        (FPG_WINDOW_SIZE / 16u)

/*
 * FPGRayIF reserved registers. The thesis numbers them by 32-bit word
 * address inside FPGRayIF (131072, 131073, 131074); their byte offset in
 * BAR0 is word address * 4. FPG_REG_OFFSET() converts.
 */
#define FPG_REG_WORD_BASE        131072u
#define FPG_REG_OFFSET(word)     ((fpg_u32)(word) * 4u)

#define FPG_REG_FINISHED         131072u /* RO finished blocks in output buffer */
#define FPG_REG_FUNCTIONS        131073u /* RO synthesized functions (FPG_FN_*) */
#define FPG_REG_RESETS           131074u /* RO resets since power-up */
#define FPG_REG_ID               131075u /* RO FPG_ID_MAGIC */
#define FPG_REG_VERSION          131076u /* RO FPG_VERSION */
#define FPG_REG_STATUS           131077u /* RO FPG_STATUS_* */
#define FPG_REG_ERROR            131078u /* RW1C sticky FPG_ERR_* bits */
#define FPG_REG_RAM_LINES        131079u /* RO card RAM size in blocks */
#define FPG_REG_OUTBUF_SIZE      131080u /* RO output buffer size in blocks */
#define FPG_REG_UNITS_LEFT       131081u /* RO units the active command awaits */
#define FPG_REG_RAYS_LO          131082u /* RO rays intersected since reset */
#define FPG_REG_RAYS_HI          131083u /*    (read LO first, HI is latched) */
#define FPG_REG_SCENES           131084u /* RO bit n: scene slot n configured */
#define FPG_REG_ERRCNT_BASE      131088u /* RO per-class error counters */
#define FPG_REG_LAST             (FPG_REG_ERRCNT_BASE + FPG_ERRCNT_COUNT - 1u)

/*
 * The card's clock (docs/timing.md): registers of a timed card (a design
 * given by the in-process card's emu:design= option or the QEMU device's
 * design= property). An untimed card reads them as the empty word.
 * FPG_REG_TM_STATUS and the cycle counters exist on every timed design; the
 * rest only on the thesis' "s" designs (statistics, thesis 5.3.1-5.3.2),
 * else the empty word. Averages are in 1/100 cycle, rates in 1/100 percent;
 * counters saturate. All are read-only except FPG_REG_TM_RAY_SELECT.
 *
 * CYCLES_LO/HI: card cycles (100 MHz) since reset; read LO first, HI is
 * latched. LAST_CYCLES: the last KdINT-family transfer, PCIe side included;
 * LAST_KD: its kdintersect part, first ray in to last ray out. RAW_AVG and
 * OUT_AVG: mean raw and theoretical-output latency of the last 2048 rays.
 * CACHE_LAT and RAM_LAT: mean fetch latency (request to data) of cache hits
 * and of data from RAM. HIT_AVG: mean of the fetchers' hit rates over their
 * last 2048 requests. RAY_SELECT: index of a ray in the last batch; RAY_OPS:
 * 8 words for it: t, i, nf, nfp, pf, l, c (thesis 5.3.4) and its latency in
 * cycles. FETCHER: one word per fetcher (up to 64), FPG_TM_FETCHER_* fields.
 * OVERFLOWS: requests that found a stalling buffer without flow control full
 * (thesis 5.1, 4.3.4; the hardware would lose them), since reset.
 */
#define FPG_REG_TM_BASE          131136u
#define FPG_REG_TM_STATUS        131136u /* FPG_TM_STATUS_* */
#define FPG_REG_TM_CYCLES_LO     131137u
#define FPG_REG_TM_CYCLES_HI     131138u
#define FPG_REG_TM_LAST_CYCLES   131139u
#define FPG_REG_TM_LAST_KD       131140u
#define FPG_REG_TM_RAW_AVG       131141u
#define FPG_REG_TM_OUT_AVG       131142u
#define FPG_REG_TM_CACHE_LAT     131143u
#define FPG_REG_TM_RAM_LAT       131144u
#define FPG_REG_TM_IN_FLIGHT     131145u /* most rays in flight at once */
#define FPG_REG_TM_NEWRAY_STALLS 131146u /* cycles the input waited: newray full */
#define FPG_REG_TM_STACK_STALLS  131147u /* cycles newray waited for a stack */
#define FPG_REG_TM_FETCH_STALLS  131148u /* cycles fetchers refused a request */
#define FPG_REG_TM_FETCHERS      131149u /* number of fetchers */
#define FPG_REG_TM_HIT_AVG       131150u
#define FPG_REG_TM_RAY_SELECT    131151u /* RW */
#define FPG_REG_TM_RAY_OPS       131152u /* 8 words */
#define FPG_REG_TM_FETCHER       131160u /* 64 words */
#define FPG_REG_TM_OVERFLOWS     131224u /* requests beyond a stalling buffer */
#define FPG_REG_TM_LAST          FPG_REG_TM_OVERFLOWS

#define FPG_TM_STATUS_TIMED      (1u << 0)
#define FPG_TM_STATUS_STATS      (1u << 1)  /* an "s" design */
#define FPG_TM_STATUS_TRAV_SHIFT 8          /* NUM_INNERNODES */
#define FPG_TM_STATUS_ISECT_SHIFT 16        /* NUM_INTERSECTTRI */

#define FPG_TM_FETCHER_RATE_MASK 0xffffu    /* hit rate, last 2048 requests, 1/100 % */
#define FPG_TM_FETCHER_INST_SHIFT 16        /* instance number */
#define FPG_TM_FETCHER_KIND_SHIFT 24        /* 0 nf, 1 nfp, 2 pif, 3 pf */

/* Error counter classes: FPG_REG_ERRCNT_BASE + class. Saturating. */
#define FPG_ERRCNT_COMMAND       0u /* bad command words */
#define FPG_ERRCNT_MEMORY        1u /* LOAD/STORE out of range */
#define FPG_ERRCNT_CHGSCN        2u /* rejected scene parameters */
#define FPG_ERRCNT_KDINT         3u /* rays of KdINT/KdINTB/KdOCC with an error */
#define FPG_ERRCNT_TRAV          4u
#define FPG_ERRCNT_INTERTRI      5u
#define FPG_ERRCNT_INTERS        6u
#define FPG_ERRCNT_OVERFLOW      7u /* results dropped: output buffer full */
#define FPG_ERRCNT_NOTSYNTH      8u /* units answered "not synthesized" */
#define FPG_ERRCNT_COUNT         9u

/* FPG_REG_FUNCTIONS: bits 0..3 as in the thesis, 4..5 are ours. */
#define FPG_FN_INTERS            (1u << 0)
#define FPG_FN_TRAV              (1u << 1)
#define FPG_FN_INTERTRI          (1u << 2)
#define FPG_FN_KDINT             (1u << 3)
#define FPG_FN_KDOCC             (1u << 4) /* occlusion query */
#define FPG_FN_KDINT_BARY        (1u << 5) /* KdINT with barycentrics */
#define FPG_FN_ALL               0x3fu

/* FPG_REG_STATUS */
#define FPG_STATUS_ACTIVE        (1u << 0)  /* a command is receiving units */
#define FPG_STATUS_PENDING       (1u << 1)  /* results still being computed */
#define FPG_STATUS_STALLED       (1u << 2)  /* function hung (fault injection) */
#define FPG_STATUS_WDT_ENABLED   (1u << 3)
#define FPG_STATUS_OPCODE_SHIFT  8          /* opcode of the active command */
#define FPG_STATUS_OPCODE_MASK   (0xffu << FPG_STATUS_OPCODE_SHIFT)
#define FPG_STATUS_SLOT_SHIFT    16         /* current scene slot */
#define FPG_STATUS_SLOT_MASK     (0xfu << FPG_STATUS_SLOT_SHIFT)

/* FPG_REG_ERROR: sticky, write 1 to a bit to clear it. */
#define FPG_ERR_BAD_COMMAND      (1u << 0)  /* unknown opcode or zero units */
#define FPG_ERR_MEM_RANGE        (1u << 1)  /* LOAD/STORE outside card RAM */
#define FPG_ERR_BAD_SCENE        (1u << 2)  /* CHGSCN rejected */
#define FPG_ERR_RAY              (1u << 3)  /* a ray finished with an error */
#define FPG_ERR_OVERFLOW         (1u << 4)  /* output buffer overflow */
#define FPG_ERR_NOT_SYNTH        (1u << 5)  /* an unsynthesized op was used */
#define FPG_ERR_WATCHDOG         (1u << 6)  /* the watchdog reset the card */
#define FPG_ERR_UNDERRUN         (1u << 7)  /* host read blocks never produced */
#define FPG_ERR_DMA              (1u << 8)  /* DMA engine error (see DMA regs) */
#define FPG_ERR_ALL              0x1ffu

/* ------------------------------------------------------------------------ */
/* Resetter (thesis 4.7.1): its own small register space in BAR0.            */
/* ------------------------------------------------------------------------ */

#define FPG_RST_OFFSET           0x90000u
#define FPG_RST_RESET            0x90000u /* W: FPG_RESET_KEY resets the card;
					   * R: FPG_RESET_ACK once after a reset,
					   *    else the empty word
					   */
#define FPG_RST_WDT_CTRL         0x90004u /* RW bit0: watchdog enabled */
#define FPG_RST_WDT_ALIVE        0x90008u /* W: any value feeds the watchdog */
#define FPG_RST_WDT_TIMEOUT_MS   0x9000cu /* RO watchdog timeout in ms */

#define FPG_RESET_KEY            0x52535421u /* "RST!" */
#define FPG_RESET_ACK            0x19e5e7u
#define FPG_WDT_TIMEOUT_MS_DEFAULT 10000u
#define FPG_RESET_SETTLE_MS      500u /* software waits this long after ack */

/* ------------------------------------------------------------------------ */
/* DMA engine: a read descriptor controller (host memory -> card window)    */
/* and a write descriptor controller (card window -> host memory), after    */
/* the Avalon-MM DMA of the Arria V PCIe reference design. Each controller  */
/* owns a descriptor table in host memory: FPG_DMA_TABLE_ENTRIES done words */
/* followed by as many descriptors (struct fpg_dma_table).                  */
/* ------------------------------------------------------------------------ */

#define FPG_DMA_RD_OFFSET        0xa0000u /* host -> card ("read" by the card) */
#define FPG_DMA_WR_OFFSET        0xa0100u /* card -> host ("write" by the card) */
#define FPG_DMA_IRQ_OFFSET       0xa0200u

/* Per-controller registers, relative to FPG_DMA_RD_OFFSET/FPG_DMA_WR_OFFSET */
#define FPG_DMA_TABLE_LO         0x00u /* RW table bus address, 64-byte aligned */
#define FPG_DMA_TABLE_HI         0x04u
#define FPG_DMA_TABLE_SIZE       0x08u /* RW entries in the ring, 1..128 */
#define FPG_DMA_LAST_PTR         0x0cu /* W doorbell: run up to this index;
					* R: index last rung
					*/
#define FPG_DMA_CTRL             0x10u /* RW FPG_DMA_CTRL_* */
#define FPG_DMA_STATUS           0x14u /* RO FPG_DMA_STATUS_* */
#define FPG_DMA_ERR_ADDR_LO      0x18u /* RO address that caused the error */
#define FPG_DMA_ERR_ADDR_HI      0x1cu
#define FPG_DMA_COMPLETED        0x20u /* RO descriptors completed (wraps) */
#define FPG_DMA_BLOCKS           0x24u /* RO blocks moved (wraps) */

#define FPG_DMA_CTRL_ENABLE      (1u << 0) /* accept doorbells */
#define FPG_DMA_CTRL_ABORT       (1u << 1) /* W1: drop queued descriptors,
					    * clear error, return to idle
					    */

#define FPG_DMA_STATUS_BUSY      (1u << 0)
#define FPG_DMA_STATUS_ERROR     (1u << 1) /* halted on an error */
#define FPG_DMA_STATUS_ECODE_SHIFT 8
#define FPG_DMA_STATUS_ECODE_MASK  (0xffu << FPG_DMA_STATUS_ECODE_SHIFT)

/* Error codes in FPG_DMA_STATUS and in a done word */
#define FPG_DMA_E_NONE           0u
#define FPG_DMA_E_HOST_ADDR      1u /* host address not backed by memory */
#define FPG_DMA_E_WINDOW         2u /* window address/length outside window */
#define FPG_DMA_E_LENGTH         3u /* zero, not a multiple of 16, > period */
#define FPG_DMA_E_TABLE          4u /* table unreadable or bad table size */
#define FPG_DMA_E_ABORTED        5u

/* Interrupt registers, relative to FPG_DMA_IRQ_OFFSET. One MSI vector (or
 * INTx when MSI is off) for everything; the cause is in IRQ_STATUS.
 */
#define FPG_IRQ_STATUS           0x00u /* RW1C FPG_IRQ_* */
#define FPG_IRQ_MASK             0x04u /* RW 1 = enabled */

#define FPG_IRQ_RD_DONE          (1u << 0)
#define FPG_IRQ_WR_DONE          (1u << 1)
#define FPG_IRQ_RD_ERROR         (1u << 2)
#define FPG_IRQ_WR_ERROR         (1u << 3)
#define FPG_IRQ_WATCHDOG         (1u << 4)
#define FPG_IRQ_ALL              0x1fu

#define FPG_DMA_TABLE_ENTRIES    128u
#define FPG_DMA_PERIOD_BLOCKS    1024u /* thesis: 1024 blocks per DMA period */
#define FPG_DMA_PERIOD_BYTES     (FPG_DMA_PERIOD_BLOCKS * 16u)

/* One descriptor, 32 bytes. */
struct fpg_dma_desc {
	fpg_u32 src_lo;   /* RD: host bus address; WR: window byte offset */
	fpg_u32 src_hi;
	fpg_u32 dst_lo;   /* RD: window byte offset; WR: host bus address */
	fpg_u32 dst_hi;
	fpg_u32 bytes;    /* multiple of 16, 16 .. FPG_DMA_PERIOD_BYTES */
	fpg_u32 ctrl;     /* FPG_DESC_* */
	fpg_u32 rsvd[2];  /* must be zero */
};

#define FPG_DESC_IRQ             (1u << 0)  /* raise the interrupt when done */
#define FPG_DESC_ID_SHIFT        16         /* echoed in the done word */
#define FPG_DESC_ID_MASK         (0xffffu << FPG_DESC_ID_SHIFT)

/* Done word written by the controller into the table after a descriptor. */
#define FPG_DONE_VALID           (1u << 31)
#define FPG_DONE_ERROR           (1u << 30)
#define FPG_DONE_ECODE_SHIFT     16
#define FPG_DONE_ECODE_MASK      (0xffu << FPG_DONE_ECODE_SHIFT)
#define FPG_DONE_ID_MASK         0xffffu

struct fpg_dma_table {
	fpg_u32 done[FPG_DMA_TABLE_ENTRIES];
	struct fpg_dma_desc desc[FPG_DMA_TABLE_ENTRIES];
};

FPG_STATIC_ASSERT(sizeof(struct fpg_dma_desc) == 32, "descriptor is 32 bytes");
FPG_STATIC_ASSERT(sizeof(struct fpg_dma_table) == 4608, "table is 4608 bytes");

/* ------------------------------------------------------------------------ */
/* Command protocol (thesis 4.7.2)                                           */
/* ------------------------------------------------------------------------ */

/*
 * The first block of every transfer is the command block. Its word 0 is the
 * command word: opcode in bits 31..24, number of units in bits 23..0
 * (1 .. 16,777,215). Word 1 is the argument word (used by STORE and the
 * KdINT family, zero otherwise); words 2 and 3 are reserved and zero.
 * The units follow as blocks with no separator.
 */
#define FPG_CMD_OPCODE_SHIFT     24
#define FPG_CMD_UNITS_MASK       0x00ffffffu
#define FPG_CMD_MAX_UNITS        0x00ffffffu
#define FPG_CMD(op, units) \
	((((fpg_u32)(op)) << FPG_CMD_OPCODE_SHIFT) | ((fpg_u32)(units) & FPG_CMD_UNITS_MASK))
#define FPG_CMD_OPCODE(word)     ((fpg_u32)(word) >> FPG_CMD_OPCODE_SHIFT)
#define FPG_CMD_UNITS(word)      ((fpg_u32)(word) & FPG_CMD_UNITS_MASK)

enum fpg_opcode {
	FPG_OP_NOP      = 0x01, /* pass through:           in 1, out 1 */
	FPG_OP_INV      = 0x02, /* bitwise invert:         in 1, out 1 */
	FPG_OP_LOAD     = 0x03, /* write card RAM:         in 1, out 0 */
	FPG_OP_STORE    = 0x04, /* read card RAM:          in 0, out 1 */
	FPG_OP_CHGSCN   = 0x10, /* scene parameters:       in 4, out 0 */
	FPG_OP_KDINT    = 0x11, /* nearest hit:            in 2, out 1 */
	FPG_OP_KDINTB   = 0x12, /* nearest hit + barycentrics: in 2, out 2 */
	FPG_OP_KDOCC    = 0x13, /* any hit (shadow rays):  in 2, out 1 */
	FPG_OP_TRAV     = 0x20, /* one inner-node step:    in 4, out 1 */
	FPG_OP_INTERTRI = 0x21, /* one triangle:           in 6, out 1 */
	FPG_OP_INTERTRIB = 0x22, /* one triangle + barycentrics: in 6, out 2 */
	FPG_OP_INTERS   = 0x23, /* one sphere:             in 4, out 1 */
};

/* Blocks per unit, for the driver's read and write patterns. */
#define FPG_NOP_IN        1u
#define FPG_NOP_OUT       1u
#define FPG_INV_IN        1u
#define FPG_INV_OUT       1u
#define FPG_LOAD_IN       1u
#define FPG_LOAD_OUT      0u
#define FPG_STORE_IN      0u
#define FPG_STORE_OUT     1u
#define FPG_CHGSCN_IN     4u
#define FPG_CHGSCN_OUT    0u
#define FPG_KDINT_IN      2u
#define FPG_KDINT_OUT     1u
#define FPG_KDINTB_IN     2u
#define FPG_KDINTB_OUT    2u
#define FPG_KDOCC_IN      2u
#define FPG_KDOCC_OUT     1u
#define FPG_TRAV_IN       4u
#define FPG_TRAV_OUT      1u
#define FPG_INTERTRI_IN   6u
#define FPG_INTERTRI_OUT  1u
#define FPG_INTERTRIB_IN  6u
#define FPG_INTERTRIB_OUT 2u
#define FPG_INTERS_IN     4u
#define FPG_INTERS_OUT    1u

/* Argument word of the KdINT family (KdINT, KdINTB, KdOCC). */
#define FPG_ARG_DEDICATED_SLOT   (1u << 0) /* USE_DEDICATED_SCNID: each ray's
					    * slot is rayid bits 31..28
					    */
#define FPG_RAYID_SLOT_SHIFT     28

/* The empty word (no data) and the "not synthesized" pattern. */
#define FPG_EMPTY_WORD           0xffffffffu
#define FPG_NOT_SYNTH_WORD       0x4e53594eu /* "NSYN" in every word */

struct fpg_block {
	fpg_u32 w[4];
};

struct fpg_cmd_block {
	fpg_u32 command;   /* FPG_CMD(op, units) */
	fpg_u32 arg;       /* STORE: first RAM line; KdINT family: FPG_ARG_* */
	fpg_u32 rsvd[2];
};

/* LOAD: unit 0 holds the target line minus one, units 1.. are the data
 * lines (so units = lines + 1). Line 0 is the null pointer.
 */
struct fpg_load_header {
	fpg_u32 line_minus_one;
	fpg_u32 rsvd[3];
};

/* CHGSCN: one 4-block unit per scene slot to configure; the last unit's
 * slot becomes the current slot for rays that do not name one. Its bounds
 * must lie strictly inside +-FPG_COORD_LIMIT (so NaN and inf are refused
 * too), else BAD_SCENE; the scene compiler refuses a vertex outside it.
 */
#define FPG_COORD_LIMIT          3.4e38f
struct fpg_chgscn {
	float world_min[3];      /* bounds of the whole tree */
	fpg_u32 slot;            /* 0 .. FPG_SCENE_SLOTS-1 */
	float world_max[3];
	fpg_u32 flags;           /* FPG_SCN_* */
	fpg_u32 root_node;       /* root index in the node array (usually 0) */
	fpg_u32 root_word0;      /* root node word 0 (split or leaf data) */
	fpg_u32 root_flags;      /* root node word 1: axis 0..2 or 3 (leaf) */
	fpg_u32 root_word2;      /* root node word 2: above child or nPrims */
	fpg_u32 node_base;       /* RAM line of node 0 */
	fpg_u32 prim_base;       /* RAM line of triangle 0's first vertex */
	fpg_u32 primidx_base;    /* RAM line of primitive index 0 */
	fpg_u32 rsvd;            /* zero */
};

#define FPG_SCN_VALID            (1u << 0) /* 0 = unload the slot */
#define FPG_SCENE_SLOTS          16u

/* kdintersect input, 2 blocks (the thesis' inIntersectRay). */
struct inIntersectRay {
	fpg_u32 rayid;
	float ox, oy, oz;
	float dx, dy, dz;
	union {
		float rtmax;
		float rtmix; /* the thesis' spelling */
	};
};

/* kdintersect output, 1 block (the thesis' outIntersectRay). On a hit,
 * intersected = 1, primitiveid = triangle index (0-based), rtmax = t.
 * On a miss, intersected = 0, primitiveid = 0, rtmax = the ray's rtmax.
 * A ray that could not be processed (bad ray, bad scene data) is answered
 * as a miss with primitiveid = FPG_PRIM_ERROR | FPG_RAYERR_*.
 */
struct outIntersectRay {
	union {
		float rtmax;
		float rtmix;
	};
	fpg_u32 rayid;
	fpg_u32 primitiveid;
	fpg_u32 intersected;
};

#define FPG_PRIM_ERROR           0xffffff00u

/* Per-ray error codes. */
#define FPG_RAYERR_NONE          0x00u
#define FPG_RAYERR_BAD_RAY       0x01u /* NaN/Inf origin or direction, NaN tmax */
#define FPG_RAYERR_ZERO_DIR      0x02u /* direction (0,0,0) */
#define FPG_RAYERR_NO_SCENE      0x03u /* slot not configured */
#define FPG_RAYERR_NODE_RANGE    0x04u /* node outside card RAM */
#define FPG_RAYERR_PRIM_RANGE    0x05u /* triangle outside card RAM */
#define FPG_RAYERR_INDEX_RANGE   0x06u /* primitive index outside card RAM */
#define FPG_RAYERR_STACK         0x07u /* more than FPG_STACK_DEPTH entries */
#define FPG_RAYERR_STEPS         0x08u /* step limit: cycle or absurd leaf */

#define FPG_STACK_DEPTH          85u      /* kdstack entries per ray */
#define FPG_MAX_STEPS_PER_RAY    (1u << 22) /* node visits + triangle tests */

/* KdINTB output, 2 blocks. */
struct fpg_hit_bary {
	struct outIntersectRay hit;
	float b1;                /* barycentric of vertex 1 ("u") */
	float b2;                /* barycentric of vertex 2 ("v") */
	fpg_u32 error;           /* FPG_RAYERR_* */
	fpg_u32 rsvd;
};

/* TRAV input, 4 blocks: ray, the node as stored in RAM with its own index,
 * and the ray's current [tmin, tmax]. Output, 1 block: the node to visit
 * next with its range and the node to push (0 = none; its range is
 * [next_tmax, tmax]). Node indices are those of the node array.
 */
struct fpg_trav_in {
	struct inIntersectRay ray;
	fpg_u32 node_word0;      /* split position (float bits) */
	fpg_u32 node_flags;      /* axis 0..2 */
	fpg_u32 node_word2;      /* above child */
	fpg_u32 node_index;      /* this node's index (below child = +1) */
	float tmin, tmax;
	fpg_u32 rsvd[2];
};

struct fpg_trav_out {
	fpg_u32 next_node;
	float next_tmin;
	float next_tmax;
	fpg_u32 push_node;
};

/* INTERTRI input, 6 blocks: ray (rtmax = current nearest t), the triangle's
 * three RAM lines, and the candidate and current primitive ids. Output: the
 * nearer of the two as an outIntersectRay (primitiveid is the 0-based id;
 * intersected = 1 if either is a hit), INTERTRIB adds barycentrics.
 */
struct fpg_intertri_in {
	struct inIntersectRay ray;
	struct fpg_block v[3];    /* x, y, z, 0 */
	fpg_u32 candidate_id;
	fpg_u32 current_id;
	fpg_u32 current_valid;    /* 1 if current_id is a hit already */
	fpg_u32 rsvd;
};

/* INTERS input, 4 blocks: ray and a sphere; output: outIntersectRay with
 * primitiveid = the sphere's id.
 */
struct fpg_inters_in {
	struct inIntersectRay ray;
	float cx, cy, cz, radius;
	fpg_u32 sphere_id;
	fpg_u32 rsvd[3];
};

/* ------------------------------------------------------------------------ */
/* Card RAM layout of a scene (pbrt-v3 KdTreeAccel widened to 32-bit words). */
/* ------------------------------------------------------------------------ */

/* Node: one line. Interior: word0 = split (float bits), word1 = axis 0..2,
 * word2 = above child index; the below child is index + 1. Leaf: word1 = 3,
 * word2 = nPrims, word0 = the primitive if nPrims == 1, else the offset of
 * its first entry in the primitive-index array (0 if nPrims == 0).
 */
struct fpg_node {
	union {
		float split;
		fpg_u32 one_primitive;
		fpg_u32 primidx_offset;
		fpg_u32 word0;
	};
	fpg_u32 flags;
	union {
		fpg_u32 above_child;
		fpg_u32 nprims;
		fpg_u32 word2;
	};
	fpg_u32 rsvd;
};

#define FPG_NODE_LEAF            3u

/* Triangle: three lines, one vertex each (x, y, z, 0). */
struct fpg_vertex {
	float x, y, z;
	fpg_u32 rsvd;
};

/* Primitive indices: four per line. */
#define FPG_PRIMIDX_PER_LINE     4u

#define FPG_RAM_LINES_DEFAULT    (256u * 1024u * 1024u / 16u) /* 256 MiB */
#define FPG_OUTBUF_BLOCKS_DEFAULT 8192u

FPG_STATIC_ASSERT(sizeof(struct fpg_block) == 16, "block is 16 bytes");
FPG_STATIC_ASSERT(sizeof(struct fpg_cmd_block) == 16, "command block");
FPG_STATIC_ASSERT(sizeof(struct fpg_load_header) == 16, "LOAD header");
FPG_STATIC_ASSERT(sizeof(struct fpg_chgscn) == 16 * FPG_CHGSCN_IN, "CHGSCN unit");
FPG_STATIC_ASSERT(sizeof(struct inIntersectRay) == 16 * FPG_KDINT_IN, "ray unit");
FPG_STATIC_ASSERT(sizeof(struct outIntersectRay) == 16 * FPG_KDINT_OUT, "hit unit");
FPG_STATIC_ASSERT(sizeof(struct fpg_hit_bary) == 16 * FPG_KDINTB_OUT, "KdINTB unit");
FPG_STATIC_ASSERT(sizeof(struct fpg_trav_in) == 16 * FPG_TRAV_IN, "TRAV unit");
FPG_STATIC_ASSERT(sizeof(struct fpg_trav_out) == 16 * FPG_TRAV_OUT, "TRAV result");
FPG_STATIC_ASSERT(sizeof(struct fpg_intertri_in) == 16 * FPG_INTERTRI_IN, "INTERTRI unit");
FPG_STATIC_ASSERT(sizeof(struct fpg_inters_in) == 16 * FPG_INTERS_IN, "INTERS unit");
FPG_STATIC_ASSERT(sizeof(struct fpg_node) == 16, "node is one line");
FPG_STATIC_ASSERT(sizeof(struct fpg_vertex) == 16, "vertex is one line");

#endif /* FPGRAY_HW_H */
