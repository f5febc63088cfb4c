"""Deprecated path, kept for one release: moved to tasks/robosuite/replay.py (issue #29).

`python -m tasks.robosuite_replay FILE.hdf5` still works and warns; use
`python -m tasks.robosuite.replay FILE.hdf5` (and `from tasks.robosuite.replay import ...`).
"""

import warnings

from tasks.robosuite.replay import ReplayResult, main, make_env_from_args, replay_demo, replay_file, reset_to

__all__ = ["ReplayResult", "main", "make_env_from_args", "replay_demo", "replay_file", "reset_to"]

warnings.warn("tasks.robosuite_replay moved to tasks.robosuite.replay (python -m tasks.robosuite.replay FILE.hdf5)", DeprecationWarning, stacklevel=1 if __name__ == "__main__" else 2)

if __name__ == "__main__":
    main()
