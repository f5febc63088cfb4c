"""What the terminal shows: the command line's helpers, shared by every command.

usage.py        click usage errors as one line (exit 2, "did you mean"), plain flags in --help
tables.py       tables for an 80-column terminal or a log file: names are never cut
progress.py     progress bars with an ETA, silenced when a launcher runs many jobs at once
acknowledge.py  --acknowledge-stop: clear a real robot's latched safety stop, printing its reason
"""
