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
 *   fpgray-drvtest [-d DEV] bench        NOP GB/s and one-unit latency
 * The last line is "drvtest NAME: N passed, N failed".
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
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

	/* every operation with its unit sizes: results come back, nothing hangs */
	for (i = 0; i < sizeof(ops) / sizeof(ops[0]); i++) {
		uint32_t units = 3, k;

		memset(in, 0, 64 * 16);
		for (k = 0; k < units * ops[i].in * 4; k++)
			in[k] = 0x3f800000u;	/* 1.0f everywhere */
		memset(out, 0, 64 * 16);
		CHECK(xfer(fd, ops[i].op, units, 0, in, out, ops[i].in, ops[i].out,
			   1, 0) == 0, "op 0x%x", ops[i].op);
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
	const uint32_t n = 1024000;
	pid_t kid = fork();

	if (kid == 0) {
		uint32_t *in = blocks(n), *out = blocks(n);

		int r;

		fill(in, n * 4, 9);
		r = xfer(fd, FPG_OP_NOP, n, 0, in, out, 1, 1, 1, 0);
		if (r || memcmp(in, out, (size_t)n * 16)) {
			printf("long transfer: %s\n", r ? strerror(-r) : "wrong data");
			fflush(stdout);
			_exit(1);
		}
		_exit(0);
	}
	usleep(100000);
	{
		double t0 = now();
		uint32_t id = reg(fd2, FPG_REG_ID);

		CHECK(id == FPG_ID_MAGIC, "register read during a transfer");
		CHECK(now() - t0 < 0.5, "register read did not wait for the transfer");
	}
	/* O_NONBLOCK: busy rather than waiting */
	{
		int nb = open_dev(O_NONBLOCK);
		uint32_t *in = blocks(1), *out = blocks(1);
		int r = xfer(nb, FPG_OP_NOP, 1, 0, in, out, 1, 1, 1, 0);

		CHECK(r == -EBUSY || r == 0, "O_NONBLOCK during a transfer: %d", r);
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

static void test_bench(void)
{
	int fd = open_dev(0), k;
	size_t sizes[] = { 1u << 16, 1u << 22 };	/* 1 MiB, 64 MiB */

	for (k = 0; k < 2; k++) {
		size_t n = sizes[k];
		uint32_t *in = blocks(n), *out = blocks(n);
		double t0, best = 1e30;
		int rep;

		fill(in, n * 4, 1);
		for (rep = 0; rep < 3; rep++) {
			t0 = now();
			CHECK(xfer(fd, FPG_OP_NOP, (uint32_t)n, 0, in, out, 1, 1, 1, 0) == 0,
			      "bench NOP");
			if (now() - t0 < best)
				best = now() - t0;
		}
		printf("bench: NOP %zu MiB: %.3f GB/s (each way)\n", n * 16 >> 20,
		       n * 16 / best / 1e9);
		free(in);
		free(out);
	}
	{
		uint32_t *in = blocks(1), *out = blocks(1);
		double t0 = now();
		int i;

		fill(in, 4, 2);
		for (i = 0; i < 200; i++)
			xfer(fd, FPG_OP_NOP, 1, 0, in, out, 1, 1, 1, 0);
		printf("bench: one-unit round trip %.1f us\n", (now() - t0) / 200 * 1e6);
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
	if (argc != 2) {
		fprintf(stderr, "usage: fpgray-drvtest [-d DEV] basic|concurrent|during|"
			"timeout|dropirq|signal|hold|bench\n");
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
	else if (!strcmp(name, "bench"))
		test_bench();
	else
		return 2;
	printf("drvtest %s: %d passed, %d failed\n", name, passed, failed);
	return failed ? 1 : 0;
}
