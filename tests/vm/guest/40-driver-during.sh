fpgray-drvtest during
