"""Shared test configuration."""

# tests/firmware/ holds MicroPython scripts; test_firmware.py runs them on the unix port
collect_ignore_glob = ["firmware/*"]
