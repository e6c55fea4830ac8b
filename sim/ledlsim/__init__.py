"""The simulated ledl logger (docs/SIM.md).

line         paced serial line between two ptys, fault injection
logger_proc  the firmware under the MicroPython unix port, its UART pty and ADC FIFO
signals      signal sources (synthetic; the flight model's by scenario name)
server       SimLogger and `ledl sim`
demo         `make demo`
build_firmware  `make firmware`
"""
