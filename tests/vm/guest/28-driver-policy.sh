fpgray-drvtest policy
