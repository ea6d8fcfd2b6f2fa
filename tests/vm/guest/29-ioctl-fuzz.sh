# seeded random ioctls, valid and not, from 2 processes x 3 threads, with
# signals and unmaps meanwhile; the library suite runs after this one.
# fpgray.fuzz=SEED,N on the command line (make fuzz-guest) overrides 1,300:
# 300 calls a thread, 1,800 in all, make test's short fixed budget (about
# 50 s of a quiet debug guest; make fuzz-guest runs 20,000 a thread).
arg=$(sed -n 's/.*fpgray\.fuzz=\([^ ]*\).*/\1/p' /proc/cmdline)
seed=${arg%%,*}
n=${arg#*,}
fpgray-drvtest fuzz "${seed:-1}" "${n:-300}"
