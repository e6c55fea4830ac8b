"""The `ledl` command: thin click commands over the library, grouped by what they work
on (common.py: the group, its error edge and shared options; logger.py: commands that
talk to a logger; data.py: commands on files). Commands of other installed packages
(the simulator's `ledl sim`) are found through the `ledl.commands` entry points, so
the host imports and runs without them.

Library errors (LedlError) and OS errors become one-line messages and a non-zero exit
status here, and nowhere else.
"""
from . import calibration, campaign, data, estimate, frequency, live, logger, report  # noqa: F401,E501  (registers their commands)
from .common import cli


def main():
    cli(prog_name="ledl")


if __name__ == "__main__":
    main()
