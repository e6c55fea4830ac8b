"""Before take-off: the logger's live frame stream (stream.py, docs/PROTOCOL.md "LIVE"),
the terminal monitor fed by it (monitor.py), the checks (checks.py, pure) and the
preflight checklist (preflight.py). Uses link for the port and analysis for units."""
