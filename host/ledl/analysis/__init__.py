"""What the data is for, on downloaded flights (never on a port): engineering units
(calibration), manoeuvres and their quality, the debrief report, parameter estimation.
Reads what store writes; pure functions over arrays at the core."""
