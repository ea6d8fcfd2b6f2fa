# SPDX-License-Identifier: GPL-2.0
# Build fpgray.ko against a kernel's headers (never `uname -r` by default
# here: the guest runs another kernel than the host).
#   make -C driver KDIR=/usr/src/linux-headers-6.1.0-58-amd64
KDIR ?= /lib/modules/$(shell uname -r)/build

all: include/fpgray
	$(MAKE) -C $(KDIR) M=$(CURDIR) W=1 modules

# the contract headers, linked into the module's tree (DKMS copies them)
include/fpgray:
	mkdir -p include
	ln -sfn ../../include/fpgray include/fpgray

clean:
	$(MAKE) -C $(KDIR) M=$(CURDIR) clean
	rm -rf include

.PHONY: all clean
