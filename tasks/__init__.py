"""Task adapters, one package per simulator or robot family; importing this package registers every task.

    robosuite/   the robosuite suite: env adapter, the five tasks, stage labels, goal and primitive views, replay, experts/
    maniskill/   the ManiSkill 3 suite: env and vector env adapters, tasks, stage labels, experts/ (README.md)
    mycobot/     the real myCobot 280: config, SafeArm (the only code that moves it), camera, env, task logic, expert (README.md)
    twin/        the real tasks' simulated twins in MuJoCo: model, camera, env, tasks, experts
    rgb_variant.py   what families share: a task registered as `<name>` and `<name>_rgb` (mycobot, twin)

A family imports harness (task_api, registry, errors, primitive_view), its own modules and the
shared ones here, never another family (tests/test_import_walls.py).
"""

import tasks.maniskill.tasks  # noqa: F401
import tasks.mycobot.tasks  # noqa: F401
import tasks.robosuite.tasks  # noqa: F401
import tasks.twin.tasks  # noqa: F401
