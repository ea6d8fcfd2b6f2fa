fpgray-drvtest signal
