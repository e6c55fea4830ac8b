# ledl logger firmware (MicroPython). See docs/ARCHITECTURE.md for the module map.
VERSION = "0.1.0"
