fpgray-drvtest timeout
