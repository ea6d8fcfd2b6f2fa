# a card that never finishes (fault-hang=on): fpgray.card_hang=N on the
# command line names it when the VM has several cards
n=$(sed -n 's/.*fpgray\.card_hang=\([0-9]*\).*/\1/p' /proc/cmdline)
fpgray-drvtest -d "/dev/fpgray${n:-0}" timeout
