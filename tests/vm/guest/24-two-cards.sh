# both cards work, independently
fpgray-drvtest -d /dev/fpgray0 basic > /tmp/a && fpgray-drvtest -d /dev/fpgray1 basic > /tmp/b || { cat /tmp/a /tmp/b; exit 1; }
tail -n 1 /tmp/a /tmp/b
