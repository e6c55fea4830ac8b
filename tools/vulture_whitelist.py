"""Names the dead-code check (vulture, `make lint`) cannot see used: click commands are
found by decorator, the sensor faults by name (getattr), the MicroPython stand-ins
implement the board's API, enums document the protocol's values."""
# ruff: noqa
verify  # click command (cli/data.py)
codec_cmd  # click command (cli/data.py)
frequency  # click command (cli/frequency.py)
catalog, campaign  # click commands (cli/campaign.py)
_stuck, _floating, _saturated, _noisy, _reversed, _drift  # sensorfaults: getattr(self, "_" + kind)
MarkSource, BUTTON, HOST  # formats: the mark event's source byte (FORMAT.md)
magnitude_db, phase_deg  # ledlmodel.response.Response: the noise-free truth the frequency tests read
