# a card that drops its first interrupts (fault-drop-irqs=3): named by
# fpgray.card_dropirq=N when the VM has several cards
n=$(sed -n 's/.*fpgray\.card_dropirq=\([0-9]*\).*/\1/p' /proc/cmdline)
fpgray-drvtest -d "/dev/fpgray${n:-0}" dropirq
