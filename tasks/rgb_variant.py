"""Register a task class under its name (state observations) and `<name>_rgb`, a subclass with an
`image_shape`: the wrist camera's RGB (the myCobot tasks and their sim twins)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from harness.registry import register_task
from harness.task_api import Task

T = TypeVar("T", bound=type[Task])


def register_with_rgb(name: str, image_shape: tuple[int, int, int]) -> Callable[[T], T]:
    def decorator(cls: T) -> T:
        cls.obs_variants = {"state": name, "rgb": f"{name}_rgb"}
        register_task(name)(cls)
        rgb = type(f"{cls.__name__}RGB", (cls,), {"image_shape": image_shape, "__doc__": f"{cls.__doc__} (wrist-camera RGB observations)"})
        register_task(f"{name}_rgb")(rgb)
        return cls

    return decorator
