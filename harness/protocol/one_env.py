"""The one env of a single-instance task's run (`Task.single_instance`: e.g. a real arm, which one
commander drives): training and evaluation share it, episode after episode, instead of each
opening its own (a second env of such a task would command the same device at the same time).

`OneEnv.view()` opens the env on first use and returns a view of it whose `close()` leaves it
open (a method or the evaluator closing its env must not end the run's); `OneEnv.close()` closes
it, once the run is over."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym


class SharedView(gym.Wrapper):
    """The run's one env as a method or the evaluator sees it: closing the view keeps the env."""

    def close(self) -> None:
        return None


class OneEnv:
    def __init__(self, make: Callable[[], gym.Env]) -> None:
        self._make = make
        self.env: gym.Env | None = None

    def view(self) -> gym.Env:
        if self.env is None:
            self.env = self._make()
        return SharedView(self.env)

    def close(self) -> None:
        if self.env is not None:
            env, self.env = self.env, None
            env.close()
