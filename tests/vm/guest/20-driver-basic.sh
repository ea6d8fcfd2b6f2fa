fpgray-drvtest basic
