// SPDX-License-Identifier: MIT
/*
 * fpgray-drvtest: the driver's tests, after Linux's pci_endpoint_test
 * selftest. Runs in the guest against /dev/fpgrayN.
 *
 *   fpgray-drvtest [-d DEV] basic        transfer sizes, every op, bad ioctls
 *   fpgray-drvtest [-d DEV] concurrent   two processes, 1000 batches each
 *   fpgray-drvtest [-d DEV] during       reset and register reads during a transfer
 *   fpgray-drvtest [-d DEV] timeout      a hung card: -ETIMEDOUT, then it works
 *   fpgray-drvtest [-d DEV] dropirq      lost interrupts: transfers still complete
 *   fpgray-drvtest [-d DEV] signal       a signal during a long transfer: -EINTR
 *   fpgray-drvtest [-d DEV] hold         a long transfer until the card is removed
 *   fpgray-drvtest [-d DEV] policy       patterns vs opcode, card errors, leftovers
 *   fpgray-drvtest [-d DEV] restart      waiting for the card: restartable, sysfs
 *                                        never waits for a transfer
 *   fpgray-drvtest [-d DEV] dmaerror     a halted DMA engine: -EIO at once
 *   fpgray-drvtest [-d DEV] unbind       unbind during a transfer with waiters
 *   fpgray-drvtest [-d DEV] lockstep     a reset holds the card while it is
 *                                        unbound (prints when it started)
 *   fpgray-drvtest engine-off BDF        the DMA engine of an unbound card is off
 *   fpgray-drvtest [-d DEV] fuzz [SEED [N]]  seeded random ioctls, valid and
 *                                        not, from 2 processes x 3 threads,
 *                                        with signals and unmaps meanwhile
 *   fpgray-drvtest [-d DEV] bench        NOP GB/s and one-unit latency
 * The last line is "drvtest NAME: N passed, N failed".
 */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "fpgray/hw.h"
#include "fpgray/ioctl.h"

static const char *dev_path = "/dev/fpgray0";
static int passed, failed;

#define CHECK(cond, ...)                                                   \
	do {                                                               \
		if (cond) {                                                \
			passed++;                                          \
		} else {                                                   \
			failed++;                                          \
			printf("FAIL %s:%d: ", __FILE__, __LINE__);        \
			printf(__VA_ARGS__);                               \
			printf("\n");                                      \
		}                                                          \
	} while (0)

static double now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int open_dev(int flags)
{
	int fd = open(dev_path, O_RDWR | flags);

	if (fd < 0) {
		printf("cannot open %s: %s\n", dev_path, strerror(errno));
		exit(1);
	}
	return fd;
}

static void *blocks(size_t n)
{
	void *p = NULL;

	if (posix_memalign(&p, 64, n ? n * 16 : 16))
		exit(1);
	return p;
}

static void fill(uint32_t *p, size_t words, uint32_t seed)
{
	size_t i;

	for (i = 0; i < words; i++) {
		seed = seed * 1664525u + 1013904223u;
		p[i] = seed | 1;
	}
}

/* returns 0 or -errno */
static int xfer(int fd, uint32_t op, uint32_t units, uint32_t arg, const void *src,
		void *dst, uint8_t rd, uint8_t wr, uint16_t offset, uint32_t timeout_ms)
{
	struct fpgray_transfer t;

	memset(&t, 0, sizeof(t));
	t.command = FPG_CMD(op, units);
	t.arg = arg;
	t.read_pattern = rd;
	t.write_pattern = wr;
	t.offset = offset;
	t.src = (uintptr_t)src;
	t.dst = (uintptr_t)dst;
	t.timeout_ms = timeout_ms;
	if (ioctl(fd, FPGRAY_IOC_TRANSFER, &t)) {
		int e = errno;

		if (e == EIO)
			printf("transfer: EIO, card error bits 0x%x\n", t.card_error);
		return -e;
	}
	return 0;
}

static int raw_ioctl(int fd, unsigned long cmd, struct fpgray_transfer *t)
{
	return ioctl(fd, cmd, t) ? -errno : 0;
}

static uint32_t reg(int fd, uint32_t word)
{
	struct fpgray_reg r = { .word = word };

	if (ioctl(fd, FPGRAY_IOC_READ_REG, &r))
		return 0xdeadbeef;
	return r.value;
}

/*
 * A child that prepares a long transfer says when it is about to start it
 * (filling 16 MiB takes a while under TCG); the parent waits for that, then
 * until the card reports the command active (a register read takes no
 * lock), so the transfer is certainly under way.
 */
static int ready_fds[2] = { -1, -1 };

static void ready_init(void)
{
	if (pipe(ready_fds))
		exit(1);
}

static void ready_say(void)
{
	if (write(ready_fds[1], "r", 1) != 1)
		exit(1);
}

static uint32_t reg(int fd, uint32_t word);

static void ready_wait(void)
{
	int fd = open(dev_path, O_RDWR), i;
	char c;

	if (fd < 0 || read(ready_fds[0], &c, 1) != 1)
		exit(1);
	for (i = 0; i < 10000; i++) {
		if (reg(fd, FPG_REG_STATUS) & FPG_STATUS_ACTIVE)
			break;
		usleep(1000);
	}
	close(fd);
}

static int check_nop_inv(int fd, size_t n)
{
	uint32_t *in = blocks(n), *out = blocks(n);
	size_t i;
	int ok = 1, r;

	fill(in, n * 4, (uint32_t)n);
	r = xfer(fd, FPG_OP_NOP, (uint32_t)n, 0, in, out, 1, 1, 1, 0);
	for (i = 0; !r && i < n * 4; i++)
		if (out[i] != in[i])
			break;
	if (r || i < n * 4) {
		printf("NOP of %zu blocks: %s, first wrong word %zu\n", n,
		       r ? strerror(-r) : "ok", i);
		ok = 0;
	}
	r = xfer(fd, FPG_OP_INV, (uint32_t)n, 0, in, out, 1, 1, 1, 0);
	for (i = 0; !r && i < n * 4; i++)
		if (out[i] != ~in[i])
			break;
	if (r || i < n * 4) {
		printf("INV of %zu blocks: %s, first wrong word %zu\n", n,
		       r ? strerror(-r) : "ok", i);
		ok = 0;
	}
	free(in);
	free(out);
	return ok;
}

static void test_basic(void)
{
	static const size_t sizes[] = { 1, 1023, 1024, 1025, 1024000, 1024001 };
	struct { uint32_t op, in, out; } ops[] = {
		{ FPG_OP_NOP, 1, 1 }, { FPG_OP_INV, 1, 1 }, { FPG_OP_LOAD, 1, 0 },
		{ FPG_OP_STORE, 0, 1 }, { FPG_OP_CHGSCN, 4, 0 }, { FPG_OP_KDINT, 2, 1 },
		{ FPG_OP_KDINTB, 2, 2 }, { FPG_OP_KDOCC, 2, 1 }, { FPG_OP_TRAV, 4, 1 },
		{ FPG_OP_INTERTRI, 6, 1 }, { FPG_OP_INTERTRIB, 6, 2 }, { FPG_OP_INTERS, 4, 1 },
	};
	int fd = open_dev(0);
	struct fpgray_info info;
	struct fpgray_transfer t;
	struct fpgray_reg r;
	uint32_t *in = blocks(64), *out = blocks(64), *gone;
	size_t i;

	CHECK(ioctl(fd, FPGRAY_IOC_INFO, &info) == 0, "info: %s", strerror(errno));
	CHECK(info.abi_version == FPGRAY_ABI_VERSION, "abi %u", info.abi_version);
	CHECK(info.functions == FPG_FN_ALL, "functions 0x%x", info.functions);
	CHECK(info.period_blocks == 1024 && info.max_units == FPG_CMD_MAX_UNITS, "limits");
	for (i = 0; i < sizeof(sizes) / sizeof(sizes[0]); i++)
		CHECK(check_nop_inv(fd, sizes[i]), "NOP/INV of %zu blocks", sizes[i]);

	/*
	 * every operation with its unit sizes: results come back, nothing
	 * hangs. 1.0f everywhere is a LOAD target line and a CHGSCN scene the
	 * card refuses (MEM_RANGE, BAD_SCENE): those fail with -EIO, as in the
	 * library's in-process backend.
	 */
	for (i = 0; i < sizeof(ops) / sizeof(ops[0]); i++) {
		uint32_t units = 3, k;
		int want = ops[i].op == FPG_OP_LOAD || ops[i].op == FPG_OP_CHGSCN ? -EIO : 0;

		memset(in, 0, 64 * 16);
		for (k = 0; k < units * ops[i].in * 4; k++)
			in[k] = 0x3f800000u;	/* 1.0f everywhere */
		memset(out, 0, 64 * 16);
		CHECK(xfer(fd, ops[i].op, units, 0, in, out, ops[i].in, ops[i].out,
			   1, 0) == want, "op 0x%x", ops[i].op);
		for (k = 0; k < units * ops[i].out * 4; k++)
			if (out[k] == FPG_EMPTY_WORD)
				break;
		CHECK(k == units * ops[i].out * 4, "op 0x%x: result %u empty", ops[i].op, k);
	}

	/* bad arguments */
	fill(in, 64 * 4, 1);
	CHECK(xfer(fd, FPG_OP_NOP, 4, 0, NULL, out, 1, 1, 1, 0) == -EFAULT, "null src");
	CHECK(xfer(fd, FPG_OP_NOP, 4, 0, in, NULL, 1, 1, 1, 0) == -EFAULT, "null dst");
	gone = mmap(NULL, 65536, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
	munmap(gone, 65536);
	CHECK(xfer(fd, FPG_OP_NOP, 4, 0, gone, out, 1, 1, 1, 0) == -EFAULT, "unmapped src");
	CHECK(xfer(fd, FPG_OP_NOP, 4, 0, in, gone, 1, 1, 1, 0) == -EFAULT, "unmapped dst");
	CHECK(xfer(fd, FPG_OP_NOP, 4, 0, (char *)in + 4, out, 1, 1, 1, 0) == -EINVAL,
	      "misaligned src");
	CHECK(xfer(fd, FPG_OP_NOP, 4, 0, in, (char *)out + 8, 1, 1, 1, 0) == -EINVAL,
	      "misaligned dst");
	CHECK(xfer(fd, FPG_OP_NOP, 0, 0, in, out, 1, 1, 1, 0) == -EINVAL, "zero units");
	CHECK(xfer(fd, FPG_OP_NOP, 20000, 0, in, out, 1, 1, 20, 0) == -EINVAL,
	      "oversized: more than the output buffer holds");
	CHECK(xfer(fd, FPG_OP_NOP, 4, 0, in, out, 0, 0, 1, 0) == -EINVAL, "zero patterns");
	CHECK(xfer(fd, FPG_OP_NOP, 4, 0, in, out, 1, 1, 9, 0) == -EINVAL,
	      "offset beyond the transfer");
	memset(&t, 0, sizeof(t));
	t.command = FPG_CMD(FPG_OP_NOP, 4);
	t.read_pattern = t.write_pattern = 1;
	t.src = (uintptr_t)in;
	t.dst = (uintptr_t)out;
	t.rsvd[1] = 1;
	CHECK(raw_ioctl(fd, FPGRAY_IOC_TRANSFER, &t) == -EINVAL, "reserved field");
	t.rsvd[1] = 0;
	t.flags = 2;
	CHECK(raw_ioctl(fd, FPGRAY_IOC_TRANSFER, &t) == -EINVAL, "flags");
	t.flags = 0;
	CHECK(raw_ioctl(fd, _IOW('F', 0x7f, struct fpgray_transfer), &t) == -ENOTTY,
	      "unknown ioctl");
	CHECK(ioctl(fd, FPGRAY_IOC_TRANSFER, NULL) == -1 && errno == EFAULT, "null arg");
	r.word = 5;
	r.rsvd = 0;
	CHECK(ioctl(fd, FPGRAY_IOC_READ_REG, &r) == -1 && errno == EINVAL, "bad register");
	r.word = FPG_REG_TM_LAST + 1;
	CHECK(ioctl(fd, FPGRAY_IOC_READ_REG, &r) == -1 && errno == EINVAL,
	      "register past the timing block");
	/* the timing registers are readable; an untimed card answers empty */
	CHECK(reg(fd, FPG_REG_TM_STATUS) == FPG_EMPTY_WORD, "timing status of an untimed card");
	CHECK(ioctl(fd, FPGRAY_IOC_RUN) == -1 && errno == EINVAL, "run before configure");

	/* the thesis' two-step form */
	CHECK(raw_ioctl(fd, FPGRAY_IOC_CONFIGURE, &t) == 0, "configure");
	memset(out, 0, 64);
	CHECK(ioctl(fd, FPGRAY_IOC_RUN) == 0 && !memcmp(in, out, 64), "run");
	CHECK(reg(fd, FPG_REG_ID) == FPG_ID_MAGIC, "ID register");
	CHECK(reg(fd, 131072) == 0, "nothing left in the output buffer");

	/* reset: acknowledged, counted, the card works after */
	i = reg(fd, 131074);
	CHECK(ioctl(fd, FPGRAY_IOC_RESET) == 0, "reset: %s", strerror(errno));
	CHECK(reg(fd, 131074) == i + 1, "reset counted");
	CHECK(check_nop_inv(fd, 100), "after reset");
	free(in);
	free(out);
	close(fd);
}

static void test_concurrent(void)
{
	pid_t kids[2];
	int k, status, ok = 1;

	for (k = 0; k < 2; k++) {
		kids[k] = fork();
		if (kids[k] == 0) {
			int fd = open_dev(0), b, bad = 0;
			uint32_t *in = blocks(3000), *out = blocks(3000);

			for (b = 0; b < 1000; b++) {
				uint32_t n = 1 + (uint32_t)((b * 7919 + k * 104729) % 2999), i;

				fill(in, n * 4, (uint32_t)(b + 1000 * k));
				if (xfer(fd, FPG_OP_INV, n, 0, in, out, 1, 1, 1, 0)) {
					bad++;
					continue;
				}
				for (i = 0; i < n * 4; i++)
					if (out[i] != ~in[i]) {
						bad++;
						break;
					}
			}
			_exit(bad ? 1 : 0);
		}
	}
	for (k = 0; k < 2; k++) {
		waitpid(kids[k], &status, 0);
		ok &= WIFEXITED(status) && WEXITSTATUS(status) == 0;
	}
	CHECK(ok, "two processes, 1000 batches each, every result checked");
}

static void test_during(void)
{
	int fd = open_dev(0), fd2 = open_dev(0), status;
	/* 64 MiB: long enough to be still running after the checks below */
	const uint32_t n = 1u << 22;
	pid_t kid;

	ready_init();
	kid = fork();
	if (kid == 0) {
		uint32_t *in = blocks(n), *out = blocks(n);

		int r;

		fill(in, n * 4, 9);
		ready_say();
		r = xfer(fd, FPG_OP_NOP, n, 0, in, out, 1, 1, 1, 0);
		if (r || memcmp(in, out, (size_t)n * 16)) {
			printf("long transfer: %s\n", r ? strerror(-r) : "wrong data");
			fflush(stdout);
			_exit(1);
		}
		_exit(0);
	}
	ready_wait();
	{
		double t0 = now();
		uint32_t id = reg(fd2, FPG_REG_ID);

		CHECK(id == FPG_ID_MAGIC, "register read during a transfer");
		CHECK(now() - t0 < 0.5, "register read did not wait for the transfer");
	}
	/* O_NONBLOCK: busy rather than waiting, while the transfer runs */
	{
		int nb = open_dev(O_NONBLOCK);
		uint32_t *in = blocks(1), *out = blocks(1);
		int running = waitpid(kid, &status, WNOHANG) == 0;
		int r = xfer(nb, FPG_OP_NOP, 1, 0, in, out, 1, 1, 1, 0);

		running &= waitpid(kid, &status, WNOHANG) == 0;
		CHECK(running, "the long transfer was still running around the O_NONBLOCK call");
		CHECK(r == -EBUSY, "O_NONBLOCK during a transfer: %d, want -EBUSY", r);
		close(nb);
	}
	/* the reset waits for the transfer, then resets */
	CHECK(ioctl(fd2, FPGRAY_IOC_RESET) == 0, "reset during a transfer");
	waitpid(kid, &status, 0);
	CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0, "the transfer completed intact");
	CHECK(check_nop_inv(fd2, 1025), "card works after");
	close(fd);
	close(fd2);
}

static void test_timeout(void)
{
	int fd = open_dev(0);
	uint32_t *in = blocks(100), *out = blocks(100);
	double t0 = now();

	fill(in, 400, 3);
	CHECK(xfer(fd, FPG_OP_NOP, 100, 0, in, out, 1, 1, 1, 2000) == -ETIMEDOUT,
	      "a hung card gives -ETIMEDOUT");
	CHECK(now() - t0 < 10, "timeout took %.1f s", now() - t0);
	CHECK(check_nop_inv(fd, 1025), "the card works after the timeout");
	free(in);
	free(out);
	close(fd);
}

static void test_dropirq(void)
{
	int fd = open_dev(0), i;

	for (i = 0; i < 5; i++)
		CHECK(check_nop_inv(fd, 2000), "transfer %d with lost interrupts", i);
	close(fd);
}

/*
 * After a transfer returned, the card must not write into the caller's
 * buffer any more (zero-copy: the pages are the caller's own). 1 if the
 * buffer stays as it was for 300 ms.
 */
static int stays_quiet(const uint32_t *buf, size_t n)
{
	uint32_t *copy = blocks(n);
	int same;

	memcpy(copy, buf, n * 16);
	usleep(300000);
	same = !memcmp(copy, buf, n * 16);
	if (!same)
		printf("the buffer changed after the transfer returned\n");
	free(copy);
	return same;
}

static void on_signal(int sig)
{
	(void)sig;
}

static void test_signal(void)
{
	pid_t kid = fork();
	int status;

	if (kid == 0) {
		struct sigaction sa;
		int fd = open_dev(0), r;
		uint32_t n = 200000, *in = blocks(n), *out = blocks(n);

		memset(&sa, 0, sizeof(sa));
		sa.sa_handler = on_signal;	/* no SA_RESTART */
		sigaction(SIGUSR1, &sa, NULL);
		r = xfer(fd, FPG_OP_NOP, n, 0, in, out, 1, 1, 1, 60000);
		if (r != -EINTR) {
			printf("transfer returned %d (%s)\n", r, strerror(-r));
			_exit(1);
		}
		if (!stays_quiet(out, n))
			_exit(3);
		_exit(check_nop_inv(fd, 1025) ? 0 : 2);
	}
	usleep(500000);
	kill(kid, SIGUSR1);
	waitpid(kid, &status, 0);
	CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0,
	      "a signal during a long transfer gives -EINTR, the card works after (%d)",
	      WIFEXITED(status) ? WEXITSTATUS(status) : -1);
}

static void test_hold(void)
{
	int fd = open_dev(0), r;
	uint32_t n = 1024000, *in = blocks(n), *out = blocks(n);

	printf("FPGRAY-HOLD-READY\n");
	fflush(stdout);
	r = xfer(fd, FPG_OP_NOP, n, 0, in, out, 1, 1, 1, 60000);
	CHECK(r == -ENODEV, "a transfer on a removed card gives -ENODEV (%d)", r);
	CHECK(reg(fd, FPG_REG_ID) == 0xdeadbeef && errno == ENODEV, "then every call does");
	close(fd);
}

/* the opcode's patterns, card errors that fail a transfer, nothing left over */
static void test_policy(void)
{
	int fd = open_dev(0);
	uint32_t n = 100, *in = blocks(n * 2), *out = blocks(n * 2), *zero = blocks(n);
	struct fpgray_transfer t;
	int r;

	fill(in, n * 8, 5);
	memset(zero, 0, n * 16);
	/* a write pattern too small for NOP would leave its results behind */
	CHECK(xfer(fd, FPG_OP_NOP, n, 0, in, out, 1, 0, 1, 0) == -EINVAL,
	      "NOP with write pattern 0 refused");
	CHECK(xfer(fd, FPG_OP_KDINT, n, 0, in, out, 2, 2, 1, 0) == -EINVAL,
	      "KdINT with write pattern 2 refused");
	CHECK(xfer(fd, FPG_OP_INV, n, 0, in, out, 2, 1, 1, 0) == -EINVAL,
	      "INV with read pattern 2 refused");
	CHECK(reg(fd, FPG_REG_FINISHED) == 0, "nothing left on the card");
	CHECK(check_nop_inv(fd, n), "the next caller gets its own results");

	/* an opcode the card does not know: its error fails the transfer,
	 * every time (the sticky bit is cleared after each report) */
	for (int k = 0; k < 2; k++) {
		memset(&t, 0, sizeof(t));
		t.command = FPG_CMD(0x7e, n);
		t.read_pattern = 1;
		t.src = (uintptr_t)zero;
		r = raw_ioctl(fd, FPGRAY_IOC_TRANSFER, &t);
		CHECK(r == -EIO && (t.card_error & FPG_ERR_BAD_COMMAND),
		      "unknown opcode, try %d: %d, card_error 0x%x", k, r, t.card_error);
	}
	CHECK(check_nop_inv(fd, 1025), "the card works after the refused command");

	/* card_error is an output: a struct reused from a failed call works */
	memset(&t, 0, sizeof(t));
	t.command = FPG_CMD(FPG_OP_NOP, n);
	t.read_pattern = t.write_pattern = 1;
	t.src = (uintptr_t)in;
	t.dst = (uintptr_t)out;
	t.card_error = FPG_ERR_BAD_COMMAND;
	CHECK(raw_ioctl(fd, FPGRAY_IOC_TRANSFER, &t) == 0 && t.card_error == 0 &&
	      !memcmp(in, out, n * 16), "card_error on input is ignored");

	/* CONFIGURE, then the source is unmapped: RUN finds it, -EFAULT */
	{
		uint32_t *m = mmap(NULL, 65536, PROT_READ | PROT_WRITE,
				   MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);

		t.card_error = 0;
		t.src = (uintptr_t)m;
		CHECK(raw_ioctl(fd, FPGRAY_IOC_CONFIGURE, &t) == 0, "configure");
		munmap(m, 65536);
		CHECK(ioctl(fd, FPGRAY_IOC_RUN) == -1 && errno == EFAULT,
		      "run after the source was unmapped: %s", strerror(errno));
	}
	CHECK(check_nop_inv(fd, 10), "the card works after");
	free(in);
	free(out);
	free(zero);
	close(fd);
}

static volatile sig_atomic_t signals_seen;

static void count_signal(int sig)
{
	(void)sig;
	signals_seen++;
}

static double read_file_time(const char *path, int *ok)
{
	char buf[512];
	double t0 = now();
	FILE *f = fopen(path, "r");

	*ok = f && fread(buf, 1, sizeof(buf), f) > 0;
	if (f)
		fclose(f);
	return now() - t0;
}

/*
 * A caller waiting for the card has done nothing yet: a signal restarts its
 * call (SA_RESTART), it does not fail it. And sysfs statistics never wait
 * for a transfer.
 */
static void test_restart(void)
{
	const uint32_t n = 1024000;
	char stats[128];
	pid_t longkid, waiter;
	int status, ok, k;
	double took;

	snprintf(stats, sizeof(stats), "/sys/class/fpgray/%s/stats",
		 strrchr(dev_path, '/') + 1);
	ready_init();
	longkid = fork();
	if (longkid == 0) {
		int fd = open_dev(0);
		uint32_t *in = blocks(n), *out = blocks(n);

		fill(in, n * 4, 11);
		ready_say();
		_exit(xfer(fd, FPG_OP_NOP, n, 0, in, out, 1, 1, 1, 60000) ||
		      memcmp(in, out, (size_t)n * 16) ? 1 : 0);
	}
	ready_wait();
	waiter = fork();
	if (waiter == 0) {
		struct sigaction sa;
		int fd = open_dev(0);

		memset(&sa, 0, sizeof(sa));
		sa.sa_handler = count_signal;
		sa.sa_flags = SA_RESTART;
		sigaction(SIGUSR1, &sa, NULL);
		/* blocks behind the long transfer; signals arrive meanwhile */
		ok = check_nop_inv(fd, 1025);
		printf("waiter: %d signals, transfer %s\n", signals_seen, ok ? "ok" : "failed");
		fflush(stdout);
		_exit(ok && signals_seen > 0 ? 0 : 1);
	}
	usleep(200000);
	took = read_file_time(stats, &ok);
	CHECK(ok && took < 0.5, "stats read during a transfer took %.2f s", took);
	for (k = 0; k < 5; k++) {
		kill(waiter, SIGUSR1);
		usleep(50000);
	}
	CHECK(waitpid(longkid, &status, WNOHANG) == 0, "the long transfer outlasted the signals");
	waitpid(waiter, &status, 0);
	CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0,
	      "a waiting caller's call is restarted after signals, and completes");
	waitpid(longkid, &status, 0);
	CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0, "the long transfer completed intact");
}

/* BAR0 of a card through sysfs: fault injection the driver must survive */
static volatile uint32_t *map_bar(const char *bdf_or_dev)
{
	char path[256], link[256];
	void *p;
	int fd;

	if (bdf_or_dev[0] == '/') {
		ssize_t l;

		snprintf(path, sizeof(path), "/sys/class/fpgray/%s/device",
			 strrchr(bdf_or_dev, '/') + 1);
		l = readlink(path, link, sizeof(link) - 1);
		if (l < 0)
			return NULL;
		link[l] = 0;
		bdf_or_dev = strrchr(link, '/') + 1;
	}
	snprintf(path, sizeof(path), "/sys/bus/pci/devices/%s/resource0", bdf_or_dev);
	fd = open(path, O_RDWR | O_SYNC);
	if (fd < 0) {
		printf("%s: %s\n", path, strerror(errno));
		return NULL;
	}
	p = mmap(NULL, FPG_BAR_SIZE, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
	close(fd);
	if (p == MAP_FAILED) {
		printf("mmap %s: %s\n", path, strerror(errno));
		return NULL;
	}
	return p;
}

#define BAR32(bar, off) ((bar)[(off) / 4])

/*
 * The card's bus mastering is switched off in its PCI command register
 * (through sysfs) while a transfer runs: its next DMA access fails and the
 * controller halts. The transfer must end with -EIO at once, not wait for
 * its deadline. (A halted engine, whichever descriptor it halts on: the
 * driver keeps both rings busy, so the controller never idles where a
 * register poke could change its table.)
 */
static int set_bus_master(const char *dev, int on)
{
	char path[256], link[256];
	uint16_t cmd;
	ssize_t l;
	int fd, ok;

	snprintf(path, sizeof(path), "/sys/class/fpgray/%s/device", strrchr(dev, '/') + 1);
	l = readlink(path, link, sizeof(link) - 1);
	if (l < 0)
		return 0;
	link[l] = 0;
	snprintf(path, sizeof(path), "/sys/bus/pci/devices/%s/config", strrchr(link, '/') + 1);
	fd = open(path, O_RDWR);
	if (fd < 0)
		return 0;
	ok = pread(fd, &cmd, 2, 4) == 2;
	cmd = on ? cmd | 4 : cmd & ~4;	/* PCI_COMMAND_MASTER */
	ok = ok && pwrite(fd, &cmd, 2, 4) == 2;
	close(fd);
	return ok;
}

static void test_dmaerror(void)
{
	const uint32_t n = 1024000;
	double t0, took;
	int status, r = 1, off;
	pid_t kid;

	ready_init();
	kid = fork();
	if (kid == 0) {
		int fd = open_dev(0);
		uint32_t *in = blocks(n), *out = blocks(n);

		fill(in, n * 4, 13);
		ready_say();
		r = xfer(fd, FPG_OP_NOP, n, 0, in, out, 1, 1, 1, 20000);
		printf("transfer with a halted engine: %d (%s)\n", r, strerror(-r));
		fflush(stdout);
		_exit(r == -EIO ? 0 : 1);
	}
	ready_wait();
	usleep(20000);
	t0 = now();
	off = set_bus_master(dev_path, 0);
	CHECK(off, "bus mastering switched off during the transfer");
	waitpid(kid, &status, 0);
	took = now() - t0;
	CHECK(set_bus_master(dev_path, 1), "bus mastering on again");
	CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0, "-EIO for a halted engine");
	CHECK(took < 5, "-EIO after %.1f s, the deadline was 20 s", took);
	{
		int fd = open_dev(0);

		CHECK(ioctl(fd, FPGRAY_IOC_RESET) == 0, "reset");
		CHECK(check_nop_inv(fd, 1025), "the card works after");
		close(fd);
	}
}

static int write_sysfs(const char *path, const char *val)
{
	FILE *f = fopen(path, "w");
	int ok;

	if (!f)
		return -errno;
	ok = fputs(val, f) >= 0;
	ok &= fclose(f) == 0;
	return ok ? 0 : -errno;
}

static int card_bdf(char *bdf, size_t len)
{
	char path[256], link[256];
	ssize_t l;

	snprintf(path, sizeof(path), "/sys/class/fpgray/%s/device", strrchr(dev_path, '/') + 1);
	l = readlink(path, link, sizeof(link) - 1);
	if (l < 0)
		return -1;
	link[l] = 0;
	snprintf(bdf, len, "%s", strrchr(link, '/') + 1);
	return 0;
}

/*
 * Unbind while one process transfers and two wait for the card (a reset
 * and a transfer): all three end with -ENODEV, none goes on to use the
 * card that is going away. Then bind again: the card works.
 */
static void test_unbind(void)
{
	const uint32_t n = 1024000;
	pid_t kids[3];
	char bdf[64];
	int k, status, fd;

	CHECK(card_bdf(bdf, sizeof(bdf)) == 0, "the card's PCI address");
	ready_init();
	for (k = 0; k < 3; k++) {
		kids[k] = fork();
		if (kids[k] == 0) {
			int kfd = open_dev(0), r;
			uint32_t *in = blocks(n), *out = blocks(n);

			if (k == 0)
				ready_say();
			else
				usleep(300000);	/* the waiters come second */
			if (k == 1)
				r = ioctl(kfd, FPGRAY_IOC_RESET) ? -errno : 0;
			else
				r = xfer(kfd, FPG_OP_NOP, k ? 1000 : n, 0, in, out, 1, 1, 1,
					 60000);
			printf("%s: %d (%s)\n", k == 0 ? "long transfer" : k == 1 ?
			       "waiting reset" : "waiting transfer", r, strerror(-r));
			fflush(stdout);
			if (k == 0 && !stays_quiet(out, n))
				_exit(2);
			_exit(r == -ENODEV ? 0 : 1);
		}
	}
	ready_wait();
	usleep(600000);
	CHECK(write_sysfs("/sys/bus/pci/drivers/fpgray/unbind", bdf) == 0, "unbind %s", bdf);
	for (k = 0; k < 3; k++) {
		waitpid(kids[k], &status, 0);
		CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0,
		      "caller %d ended with -ENODEV", k);
	}
	CHECK(access(dev_path, F_OK) != 0, "the node is gone");
	CHECK(write_sysfs("/sys/bus/pci/drivers/fpgray/bind", bdf) == 0, "bind %s", bdf);
	fd = open_dev(0);
	CHECK(check_nop_inv(fd, 1025), "the card works after bind");
	close(fd);
}

/* A reset (500 ms) that holds the card while another program unbinds it. */
static void test_lockstep(void)
{
	int fd = open_dev(0), r;

	printf("FPGRAY-RESET-STARTED\n");
	fflush(stdout);
	r = ioctl(fd, FPGRAY_IOC_RESET) ? -errno : 0;
	CHECK(r == 0 || r == -ENODEV, "reset while being unbound: %d", r);
	close(fd);
}

/*
 * Guest ioctl fuzzing. Every thread draws its calls from its own seeded
 * generator, so a run is repeated by its seed (the interleaving is not).
 * What is checked: no call crashes the process or the kernel, every error
 * is one the ABI documents, and afterwards the card gives right results
 * (and, in the guest script, passes the library's whole suite).
 */
#define FUZZ_BUF_BLOCKS	65536u	/* 1 MiB buffers */
#define FUZZ_THREADS	3

struct fuzz_thread {
	uint64_t rng;
	int fd;
	long n, calls, ok, bad_errno;
	uint32_t *buf_in, *buf_out;
	volatile uint32_t **shared;	/* a region another thread remaps */
	pthread_t tid;
};

/*
 * A buffer followed by an inaccessible page: a transfer larger than the
 * buffer ends there with -EFAULT instead of overwriting the fuzzer itself.
 */
static void *guarded(size_t bytes)
{
	char *p = mmap(NULL, bytes + 4096, PROT_READ | PROT_WRITE,
		       MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);

	if (p == MAP_FAILED)
		return NULL;
	mprotect(p + bytes, 4096, PROT_NONE);
	return p;
}

static uint64_t rnd(uint64_t *s)
{
	/* splitmix64 */
	uint64_t z = (*s += 0x9e3779b97f4a7c15ull);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

static uint64_t fuzz_ptr(struct fuzz_thread *ft, int out)
{
	uint32_t *base = out ? ft->buf_out : ft->buf_in;

	switch (rnd(&ft->rng) % 8) {
	case 0:
		return 0;
	case 1:
		return (uintptr_t)base + (rnd(&ft->rng) % 16);	/* misaligned */
	case 2:
		return 0xffff888000000000ull + (rnd(&ft->rng) & ~15ull); /* kernel */
	case 3:
		return rnd(&ft->rng) & ~15ull;			/* anywhere */
	case 4:
		return (uintptr_t)*ft->shared;			/* maybe unmapped */
	default:
		return (uintptr_t)base;
	}
}

static void fuzz_transfer(struct fuzz_thread *ft, struct fpgray_transfer *t)
{
	static const uint8_t ops[] = { FPG_OP_NOP, FPG_OP_INV, FPG_OP_LOAD, FPG_OP_STORE,
				       FPG_OP_CHGSCN, FPG_OP_KDINT, FPG_OP_KDINTB,
				       FPG_OP_KDOCC, FPG_OP_TRAV, FPG_OP_INTERTRI,
				       FPG_OP_INTERTRIB, FPG_OP_INTERS, 0x00, 0x7e, 0xff };
	uint64_t r = rnd(&ft->rng);
	uint32_t units;

	memset(t, 0, sizeof(*t));
	units = r & 1 ? 1 + (uint32_t)(rnd(&ft->rng) % 64) :
		(uint32_t)(rnd(&ft->rng) % (r & 2 ? 4096 : FPG_CMD_MAX_UNITS + 2u));
	t->command = FPG_CMD(ops[rnd(&ft->rng) % sizeof(ops)], units);
	t->arg = r & 4 ? 0 : (uint32_t)rnd(&ft->rng);
	t->read_pattern = (uint8_t)(r & 8 ? rnd(&ft->rng) % 7 : rnd(&ft->rng));
	t->write_pattern = (uint8_t)(r & 16 ? rnd(&ft->rng) % 3 : rnd(&ft->rng));
	t->offset = (uint16_t)(r & 32 ? 1 : rnd(&ft->rng) % 40);
	t->flags = r % 29 == 0 ? (uint32_t)rnd(&ft->rng) : 0;
	t->src = fuzz_ptr(ft, 0);
	t->dst = fuzz_ptr(ft, 1);
	t->timeout_ms = (uint32_t)(1 + rnd(&ft->rng) % 300);
	t->card_error = r % 5 == 0 ? (uint32_t)rnd(&ft->rng) : 0;
	if (r % 31 == 0)
		t->rsvd[rnd(&ft->rng) & 1] = rnd(&ft->rng);
}

static int errno_allowed(int e)
{
	return e == EINVAL || e == EFAULT || e == EBUSY || e == EINTR || e == ETIMEDOUT ||
	       e == EIO || e == ENOTTY || e == ENOMEM;
}

static void *fuzz_worker(void *arg)
{
	struct fuzz_thread *ft = arg;
	long i;

	for (i = 0; i < ft->n; i++) {
		uint64_t r = rnd(&ft->rng);
		struct fpgray_transfer t;
		struct fpgray_reg reg_arg;
		struct fpgray_info info;
		int ret;

		switch (r % 100) {
		case 0 ... 39:
			fuzz_transfer(ft, &t);
			ret = ioctl(ft->fd, FPGRAY_IOC_TRANSFER, r & 256 ? (void *)&t :
				    (void *)(uintptr_t)fuzz_ptr(ft, 0));
			break;
		case 40 ... 54:
			fuzz_transfer(ft, &t);
			ret = ioctl(ft->fd, FPGRAY_IOC_CONFIGURE, &t);
			break;
		case 55 ... 69:
			ret = ioctl(ft->fd, FPGRAY_IOC_RUN);
			break;
		case 70 ... 79:
			memset(&reg_arg, 0, sizeof(reg_arg));
			reg_arg.word = r & 512 ? FPG_REG_WORD_BASE + (uint32_t)(rnd(&ft->rng) % 24) :
				       (uint32_t)rnd(&ft->rng);
			reg_arg.rsvd = r % 13 == 0;
			ret = ioctl(ft->fd, FPGRAY_IOC_READ_REG, &reg_arg);
			break;
		case 80 ... 89:
			ret = ioctl(ft->fd, FPGRAY_IOC_INFO, r & 1024 ? (void *)&info :
				    (void *)(uintptr_t)fuzz_ptr(ft, 0));
			break;
		case 90:
			ret = r % 7 == 0 ? ioctl(ft->fd, FPGRAY_IOC_RESET) : 0;
			break;
		default:
			/* unknown numbers, other types and sizes */
			ret = ioctl(ft->fd, _IOC(rnd(&ft->rng) & 3, 'F', rnd(&ft->rng) & 0xff,
						 rnd(&ft->rng) & 0x3fff),
				    (void *)(uintptr_t)fuzz_ptr(ft, 0));
			break;
		}
		ft->calls++;
		if (ret == 0)
			ft->ok++;
		else if (!errno_allowed(errno)) {
			if (ft->bad_errno++ < 5)
				printf("fuzz: call %ld (kind %d): unexpected errno %d (%s)\n",
				       i, (int)(r % 100), errno, strerror(errno));
		}
	}
	return NULL;
}

/* Unmaps and maps a region again and again, under the other threads. */
static void *fuzz_remapper(void *arg)
{
	struct fuzz_thread *ft = arg;
	long i;

	for (i = 0; i < ft->n; i++) {
		void *old = (void *)*ft->shared;

		*ft->shared = guarded(65536);
		if (old)
			munmap(old, 65536 + 4096);
		usleep(500);
	}
	return NULL;
}

static void fuzz_ignore(int sig)
{
	(void)sig;
}

static int fuzz_process(uint64_t seed, long n)
{
	struct fuzz_thread ft[FUZZ_THREADS + 1];
	volatile uint32_t *shared = NULL;
	long calls = 0, ok = 0, bad = 0;
	struct sigaction sa;
	int k, fds[2];

	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = fuzz_ignore;	/* no SA_RESTART: calls see EINTR */
	sigaction(SIGUSR1, &sa, NULL);
	fds[0] = open_dev(0);
	fds[1] = open_dev(O_NONBLOCK);
	for (k = 0; k <= FUZZ_THREADS; k++) {
		memset(&ft[k], 0, sizeof(ft[k]));
		ft[k].rng = seed * 1000003u + (uint64_t)k;
		ft[k].fd = fds[k & 1];
		ft[k].n = k == FUZZ_THREADS ? n / 4 : n;
		ft[k].buf_in = guarded(FUZZ_BUF_BLOCKS * 16);
		ft[k].buf_out = guarded(FUZZ_BUF_BLOCKS * 16);
		if (!ft[k].buf_in || !ft[k].buf_out)
			return 0;
		fill(ft[k].buf_in, FUZZ_BUF_BLOCKS * 4, (uint32_t)seed + k);
		ft[k].shared = &shared;
		pthread_create(&ft[k].tid, NULL, k == FUZZ_THREADS ? fuzz_remapper :
			       fuzz_worker, &ft[k]);
	}
	for (k = 0; k <= FUZZ_THREADS; k++) {
		pthread_join(ft[k].tid, NULL);
		calls += ft[k].calls;
		ok += ft[k].ok;
		bad += ft[k].bad_errno;
	}
	printf("fuzz process (seed %llu): %ld calls, %ld succeeded, %ld unexpected errors\n",
	       (unsigned long long)seed, calls, ok, bad);
	fflush(stdout);
	close(fds[0]);
	close(fds[1]);
	return bad == 0;
}

static void test_fuzz(uint64_t seed, long n)
{
	int k, status[2] = { 0, 0 }, done[2] = { 0, 0 }, fd;
	struct sigaction sa;
	double t0 = now();
	pid_t kids[2];

	/* the children inherit the handler: no signal can find them without */
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = fuzz_ignore;
	sigaction(SIGUSR1, &sa, NULL);
	for (k = 0; k < 2; k++) {
		kids[k] = fork();
		if (kids[k] == 0)
			_exit(fuzz_process(seed + (uint64_t)k, n) ? 0 : 1);
	}
	/* signals at random moments, to every thread of both processes */
	while (!done[0] || !done[1]) {
		for (k = 0; k < 2; k++)
			if (!done[k] && waitpid(kids[k], &status[k], WNOHANG) == kids[k])
				done[k] = 1;
		k = rand() & 1;
		if (!done[k])
			kill(kids[k], SIGUSR1);
		usleep(2000 + rand() % 20000);
	}
	for (k = 0; k < 2; k++)
		CHECK(WIFEXITED(status[k]) && WEXITSTATUS(status[k]) == 0,
		      "fuzz process %d: clean exit, only documented errors (status 0x%x)",
		      k, status[k]);
	printf("fuzz: seed %llu, 2 processes x %d threads x %ld calls, %.0f s\n",
	       (unsigned long long)seed, FUZZ_THREADS, n, now() - t0);
	fd = open_dev(0);
	CHECK(ioctl(fd, FPGRAY_IOC_RESET) == 0, "reset after fuzzing");
	CHECK(check_nop_inv(fd, 1025), "the card gives right results after fuzzing");
	CHECK(reg(fd, FPG_REG_FINISHED) == 0, "nothing left on the card");
	close(fd);
}

/* After a failed probe (or removal) the card must not DMA or interrupt. */
static void test_engine_off(const char *bdf)
{
	volatile uint32_t *bar = map_bar(bdf);

	CHECK(bar != NULL, "BAR0 of %s mapped", bdf);
	if (!bar)
		return;
	CHECK(!(BAR32(bar, FPG_DMA_RD_OFFSET + FPG_DMA_CTRL) & FPG_DMA_CTRL_ENABLE),
	      "read controller disabled");
	CHECK(!(BAR32(bar, FPG_DMA_WR_OFFSET + FPG_DMA_CTRL) & FPG_DMA_CTRL_ENABLE),
	      "write controller disabled");
	CHECK(BAR32(bar, FPG_DMA_IRQ_OFFSET + FPG_IRQ_MASK) == 0, "interrupts masked");
	munmap((void *)bar, FPG_BAR_SIZE);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/*
 * NOP pass-through at 1 and 64 MiB and the one-unit round trip. The host
 * is shared and the guest emulated: every figure is the best and the median
 * of several runs, printed as "bench-row: CASE METRIC BEST MEDIAN UNIT" for
 * make bench's summary. Every run's output is checked against its input
 * (NOP echoes its units): a fast transfer that moves wrong data fails.
 */
static void test_bench(void)
{
	int fd = open_dev(0), k;
	size_t sizes[] = { 1u << 16, 1u << 22 };	/* 1 MiB, 64 MiB */
	double t[200];

	for (k = 0; k < 2; k++) {
		size_t n = sizes[k];
		uint32_t *in = blocks(n), *out = blocks(n);
		int rep, reps = k ? 7 : 21, ok = 1;

		fill(in, n * 4, 1);
		for (rep = 0; rep < reps; rep++) {
			double t0;

			memset(out, 0, n * 16);
			t0 = now();
			ok &= xfer(fd, FPG_OP_NOP, (uint32_t)n, 0, in, out, 1, 1, 1, 0) == 0;
			t[rep] = now() - t0;
			ok &= !memcmp(in, out, n * 16);
		}
		CHECK(ok, "bench NOP %zu MiB: every run ok, output = input", n * 16 >> 20);
		qsort(t, reps, sizeof(t[0]), cmp_double);
		printf("bench: NOP %zu MiB: %.3f GB/s (each way; best of %d, median %.3f)\n",
		       n * 16 >> 20, n * 16 / t[0] / 1e9, reps, n * 16 / t[reps / 2] / 1e9);
		printf("bench-row: nop-%zumib gbps-each-way %.4f %.4f GB/s\n", n * 16 >> 20,
		       n * 16 / t[0] / 1e9, n * 16 / t[reps / 2] / 1e9);
		free(in);
		free(out);
	}
	{
		uint32_t *in = blocks(1), *out = blocks(1);
		int i, n = 200, ok = 1;

		fill(in, 4, 2);
		for (i = 0; i < n; i++) {
			double t0 = now();

			out[0] = 0;
			ok &= xfer(fd, FPG_OP_NOP, 1, 0, in, out, 1, 1, 1, 0) == 0;
			t[i] = now() - t0;
			ok &= !memcmp(in, out, 16);
		}
		CHECK(ok, "bench one unit: every call ok, output = input");
		qsort(t, n, sizeof(t[0]), cmp_double);
		printf("bench: one-unit round trip %.1f us (best; median %.1f us, of %d)\n",
		       t[0] * 1e6, t[n / 2] * 1e6, n);
		printf("bench-row: one-unit round-trip %.2f %.2f us\n", t[0] * 1e6, t[n / 2] * 1e6);
	}
	close(fd);
}

int main(int argc, char **argv)
{
	const char *name;

	if (argc > 2 && !strcmp(argv[1], "-d")) {
		dev_path = argv[2];
		argv += 2;
		argc -= 2;
	}
	if (argc == 3 && !strcmp(argv[1], "engine-off")) {
		test_engine_off(argv[2]);
		printf("drvtest engine-off: %d passed, %d failed\n", passed, failed);
		return failed ? 1 : 0;
	}
	if (argc >= 2 && argc <= 4 && !strcmp(argv[1], "fuzz")) {
		uint64_t seed = argc > 2 ? strtoull(argv[2], NULL, 0) : 1;
		long n = argc > 3 ? strtol(argv[3], NULL, 0) : 2000;

		srand((unsigned int)seed);
		test_fuzz(seed, n);
		printf("drvtest fuzz: %d passed, %d failed\n", passed, failed);
		return failed ? 1 : 0;
	}
	if (argc != 2) {
		fprintf(stderr, "usage: fpgray-drvtest [-d DEV] basic|concurrent|during|"
			"timeout|dropirq|signal|hold|policy|restart|dmaerror|unbind|"
			"lockstep|bench|fuzz [SEED [N]]\n       fpgray-drvtest engine-off BDF\n");
		return 2;
	}
	name = argv[1];
	if (!strcmp(name, "basic"))
		test_basic();
	else if (!strcmp(name, "concurrent"))
		test_concurrent();
	else if (!strcmp(name, "during"))
		test_during();
	else if (!strcmp(name, "timeout"))
		test_timeout();
	else if (!strcmp(name, "dropirq"))
		test_dropirq();
	else if (!strcmp(name, "signal"))
		test_signal();
	else if (!strcmp(name, "hold"))
		test_hold();
	else if (!strcmp(name, "policy"))
		test_policy();
	else if (!strcmp(name, "restart"))
		test_restart();
	else if (!strcmp(name, "dmaerror"))
		test_dmaerror();
	else if (!strcmp(name, "unbind"))
		test_unbind();
	else if (!strcmp(name, "lockstep"))
		test_lockstep();
	else if (!strcmp(name, "bench"))
		test_bench();
	else
		return 2;
	printf("drvtest %s: %d passed, %d failed\n", name, passed, failed);
	return failed ? 1 : 0;
}
