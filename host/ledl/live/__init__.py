"""Before take-off: the logger's live frame stream, the terminal monitor fed by it, and
the preflight checks. Uses link for the port and analysis for units and checks."""
