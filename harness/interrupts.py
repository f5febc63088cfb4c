"""A stop signal that arrives while compiled code runs comes back wrapped.

The harness turns SIGTERM/SIGINT into a KeyboardInterrupt raised in the main thread. When the
signal lands inside a numba function (robosuite's operational-space controller, for example),
numba cannot let the KeyboardInterrupt through: it raises `SystemError: CPUDispatcher(...)
returned a result with an exception set` with the KeyboardInterrupt as its cause. Counted as a
failure, such a stop would let a launcher go on to the next job and exit 1 instead of 130."""

from __future__ import annotations


def interrupt_behind(exc: BaseException) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt that `exc` is, or that caused it (through __cause__ or
    __context__, at any depth); None when the exception was no stop at all."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return current
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return None
