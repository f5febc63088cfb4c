"""Checkpoint files load as data, never as code: `torch.load(weights_only=True)` with a short
allow-list of the types a method's state bundle holds beyond tensors and plain Python data
(dicts, lists, tuples, str, int, float, bool, None): numpy arrays, scalars and dtypes (the numpy
RNG states), and `harness.dataset.Trajectory` (the DT family's replay buffers). A plugin method
that stores a type of its own in its bundle names it once with `allow_in_checkpoints`.

A file that names anything else (a crafted `last.pt` whose unpickling would call `os.system`,
a type no one allow-listed) is *not loadable*: `load_checkpoint_file` raises a one-line
UserError naming the file and what it names, and nothing of it runs. A file that cannot be read
at all (truncated, zeroed) is *damaged*: `DamagedCheckpoint`, and the run folder falls back to
its backup (harness/records/store.py).
"""

from __future__ import annotations

import io
import pickle
import re
from pathlib import Path
from typing import Any

import numpy as np
import torch

from harness.dataset import Trajectory
from harness.errors import UserError

try:  # numpy >= 2 pickles arrays by numpy._core; 1.x by numpy.core
    from numpy._core.multiarray import _reconstruct, scalar
except ImportError:  # pragma: no cover - numpy 1.x
    from numpy.core.multiarray import _reconstruct, scalar

# every fixed-size dtype (bool, ints, floats, complex) and str / bytes; not object or void dtypes
NUMPY_DTYPES = [type(np.dtype(code)) for code in "?bBhHiIlLqQefdgFDGUS"]
CHECKPOINT_TYPES: list[Any] = [_reconstruct, scalar, np.ndarray, np.dtype, *NUMPY_DTYPES, bytes, Trajectory]

_REFUSED = re.compile(r"unsupported GLOBAL (\S+)|add_safe_globals`, but got (<[^>]+>)")


class DamagedCheckpoint(Exception):
    """The file is not a readable torch checkpoint (truncated, zeroed, not a zip)."""


def allow_in_checkpoints(*types: type) -> None:
    """Let checkpoints hold instances of `types` (a plugin method's own dataclasses): they are
    rebuilt from their fields, without calling any code of theirs beyond `__setstate__`."""
    CHECKPOINT_TYPES.extend(t for t in types if t not in CHECKPOINT_TYPES)


def checkpoint_bytes(state: Any) -> bytes:
    buffer = io.BytesIO()
    torch.save(state, buffer)
    return buffer.getvalue()


def load_checkpoint_file(path: Path, map_location: Any = "cpu") -> Any:
    """The object in `path`, loaded with weights_only=True and CHECKPOINT_TYPES. Raises UserError
    (not loadable: it names code or types outside the allow-list) or DamagedCheckpoint."""
    with torch.serialization.safe_globals(CHECKPOINT_TYPES):
        refused = _names_beyond_allow_list(path)
        if refused:
            raise _not_loadable(path, refused)
        try:
            return torch.load(path, map_location=map_location, weights_only=True)
        except pickle.UnpicklingError as exc:
            match = _REFUSED.search(str(exc))
            if match:  # a global pushed dynamically, which the static scan does not see
                raise _not_loadable(path, [match.group(1) or match.group(2)]) from None
            raise DamagedCheckpoint(f"{path}: {type(exc).__name__}") from None
        except Exception as exc:  # noqa: BLE001 - any other failure to read: a damaged file
            raise DamagedCheckpoint(f"{path}: {type(exc).__name__}") from None


def check_loadable(path: Path) -> None:
    """Raises the not-loadable UserError if the file names code or types outside the allow-list
    (by disassembly only: cheap, for checks before a launch); a damaged file passes."""
    with torch.serialization.safe_globals(CHECKPOINT_TYPES):
        refused = _names_beyond_allow_list(path)
    if refused:
        raise _not_loadable(path, refused)


def _names_beyond_allow_list(path: Path) -> list[str]:
    """The pickle GLOBALs of a zip checkpoint outside the allow-list, found by disassembly
    (nothing is unpickled); [] where the file is no readable zip (torch.load then decides)."""
    try:
        return sorted(torch.serialization.get_unsafe_globals_in_checkpoint(path))
    except Exception:  # noqa: BLE001 - unreadable here: left to torch.load
        return []


def _not_loadable(path: Path, names: list[str]) -> UserError:
    types = sorted(t.__name__ for t in CHECKPOINT_TYPES if isinstance(t, type) and not t.__module__.startswith(("numpy", "builtins")))
    return UserError(
        f"checkpoint {path} is not loadable: it names {', '.join(names)} (a checkpoint holds tensors, numpy arrays, plain data and {', '.join(types)} only); "
        f"records never run code, so the run does not resume from it: move {path.parent} away to start the run over"
    )
