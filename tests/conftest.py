"""Shared test configuration."""
import os

# As the ledl command does (host/ledl/__init__.py), before anything loads numpy: four
# test workers on two cores, each with OpenBLAS threads of its own, mostly wait.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# tests/firmware/ holds MicroPython scripts; test_firmware.py runs them on the unix port
collect_ignore_glob = ["firmware/*"]
