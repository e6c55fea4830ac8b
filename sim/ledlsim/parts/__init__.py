"""Simulated parts of the logger board, for running firmware/ledlfw/board_rp2.py unchanged
on the MicroPython unix port (docs/HARDWARE.md, "The simulated board").

Layout (every module here also runs under MicroPython):

- `mcp3208.py`, `mb85rs4mt.py`: byte-level models of the two SPI chips (plain Python,
  importable from CPython as `ledlsim.parts.mcp3208` too);
- `mpy/`: MicroPython-only stand-ins, put first on MICROPYPATH (or the script's own
  directory) so that they shadow the built-ins: `machine.py` (Pin, SPI, UART, Timer, ADC,
  unique_id, disable_irq/enable_irq, reset), `time.py` (ticks that wrap at 2**30, with a
  forced offset, on a simulated or scaled real-time clock), `rp2sim.py` (the simulated
  Pico they act on: clock, interrupts, pins, SPI buses, UART ports, analog inputs) and
  `main_rp2sim.py` (the entry the simulator runs: firmware/main.py on simulated parts).
"""

from pathlib import Path

RP2_FIRMWARE = Path(__file__).resolve().parent / "mpy" / "main_rp2sim.py"
