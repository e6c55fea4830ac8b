"""Talking to a logger over a serial line: packet framing (framing.py), the port and its
timing (port.py), one method per command (client.py), a session that survives baud
changes and vanished ports (session.py), the data packet size (adapt.py) and fetching
pages over a faulty line (fetch.py). Imports formats and errors, nothing from store."""
