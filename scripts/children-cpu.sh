# Sourced by scripts/run-tests.sh and tests/vm/boot.sh.
# children_cpu VAR FILE: the CPU seconds (user + sys) of every finished
# child of the calling shell so far, into VAR (FILE: scratch space). What
# a step or a VM costs whatever else the machine runs. Call it in that
# shell itself: `times` in a $(...) subshell sees only the subshell's own.
children_cpu() {
  times > "$2"
  printf -v "$1" '%s' "$(sed -n 2p "$2" |
    awk '{ n = 0; for (i = 1; i <= 2; i++) { split($i, t, /[ms]/); n += t[1] * 60 + t[2] } printf "%d", n }')"
  rm -f "$2"
}
