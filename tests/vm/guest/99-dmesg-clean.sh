# after everything: no BUG, Oops, WARNING, Call Trace or KASAN report
if dmesg | grep -E "BUG|Oops|WARNING|Call Trace|KASAN"; then exit 1; fi
dmesg | grep -c fpgray
