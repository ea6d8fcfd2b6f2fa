# The devices of the QEMU that make test and the guests run
# (emulator/qemu/build.sh copies this to
# configs/devices/x86_64-softmmu/fpgray-guest.mak; configure gets
# --without-default-devices --with-devices-x86_64=fpgray-guest): the q35
# machine the guests boot, the pc machine of the qtest, PCIe root ports
# for device_del (pci-bridge is always built with PCI), the isa-debug-exit
# port the guest's init powers off through, and the card. Everything these
# select comes with them (Kconfig); what they only imply (e1000e, VGA,
# IOMMUs, ...) stays out: a sixth fewer compile steps than the default
# device set, which is most of a cold QEMU build.
CONFIG_Q35=y
CONFIG_I440FX=y
CONFIG_PCIE_PORT=y
CONFIG_ISA_DEBUG=y
CONFIG_FPGRAY=y
