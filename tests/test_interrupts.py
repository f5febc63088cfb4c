"""A stop signal wrapped by compiled code (numba's SystemError) is still found as a stop."""

from harness.interrupts import interrupt_behind


def _wrapped(stop: BaseException) -> SystemError:
    try:
        try:
            raise stop
        except KeyboardInterrupt as inner:
            raise SystemError("returned a result with an exception set") from inner
    except SystemError as outer:
        return outer


def test_finds_the_interrupt_behind_a_wrapping_error_at_any_depth():
    stop = KeyboardInterrupt("SIGTERM")
    inner = _wrapped(stop)
    try:
        raise RuntimeError("outer") from inner
    except RuntimeError as outer:
        assert interrupt_behind(outer) is stop
    assert interrupt_behind(stop) is stop


def test_an_error_with_no_interrupt_behind_it_is_no_stop():
    try:
        try:
            raise ValueError("first")
        except ValueError:
            raise RuntimeError("second")  # noqa: B904 - an implicit __context__ on purpose
    except RuntimeError as exc:
        assert interrupt_behind(exc) is None
    looped = RuntimeError("a cycle")
    looped.__context__ = RuntimeError("back")
    looped.__context__.__context__ = looped
    assert interrupt_behind(looped) is None
