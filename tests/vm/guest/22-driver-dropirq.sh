fpgray-drvtest dropirq
