fpgray-drvtest concurrent
