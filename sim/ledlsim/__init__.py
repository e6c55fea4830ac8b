"""The simulated ledl logger."""
