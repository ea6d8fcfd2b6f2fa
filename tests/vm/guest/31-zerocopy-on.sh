# the pinned (zero-copy) path for the tests after this one: the driver reads
# its zerocopy parameter at every transfer, so this is loading it with
# zerocopy=1 (80-rmmod-insmod.sh loads it again as the command line says)
echo 1 > /sys/module/fpgray/parameters/zerocopy || exit 1
[ "$(cat /sys/module/fpgray/parameters/zerocopy)" = 1 ]
