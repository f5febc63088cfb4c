"""The sim twin's wrist camera: the MJCF's `wrist` camera (tasks/twin/model.py) rendered off-screen
as one RGB frame per step, a float32 (3, H, W) array in [0, 1], the layout of the real arm's
camera (tasks/mycobot/camera.py).

The OpenGL context is made here rather than through `mujoco.Renderer`, whose backend is fixed
when `mujoco` is first imported (from MUJOCO_GL, else GLFW, which needs a display): this picks
MUJOCO_GL if it names egl or osmesa, else EGL, so the rgb twins render headless on a CPU machine
(Mesa's EGL with llvmpipe; `libegl1`, installed by .ci/mesa_system_deps.sh) whatever imported MuJoCo first.
"""

from __future__ import annotations

import os
from typing import Any

import mujoco
import numpy as np

from harness.errors import UserError

CAMERA = "wrist"
BACKENDS = ("egl", "osmesa")


def gl_context(width: int, height: int) -> Any:
    backend = os.environ.get("MUJOCO_GL", "").lower().strip() or "egl"
    if backend not in BACKENDS:
        backend = "egl"
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        else:
            from mujoco.osmesa import GLContext
        context = GLContext(width, height)
    except Exception as error:  # a missing libEGL / libOSMesa, no EGL device
        raise UserError(
            f"the twin's wrist camera needs off-screen OpenGL ({backend}): {type(error).__name__}: {error}; "
            "run `bash .ci/mesa_system_deps.sh` (it installs libegl1 libegl-mesa0 from the same Mesa as the Vulkan driver) or set MUJOCO_GL=osmesa with libosmesa6"
        ) from None
    return context


class WristCamera:
    """Renders the `wrist` camera of `model` at `image_shape` (3, H, W)."""

    def __init__(self, model: mujoco.MjModel, image_shape: tuple[int, int, int]) -> None:
        channels, height, width = (int(x) for x in image_shape)
        if channels != 3:
            raise ValueError(f"the wrist camera gives RGB (3 channels), asked for {image_shape}")
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(f"image {width}x{height} is larger than the model's off-screen buffer")
        self.model = model
        self._context = gl_context(width, height)
        self._context.make_current()
        self._scene = mujoco.MjvScene(model, maxgeom=1000)
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = model.camera(CAMERA).id
        self._render_context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._render_context)
        self._viewport = mujoco.MjrRect(0, 0, width, height)
        self._pixels = np.zeros((height, width, 3), dtype=np.uint8)

    def frame(self, data: mujoco.MjData) -> np.ndarray:
        self._context.make_current()
        mujoco.mjv_updateScene(self.model, data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        mujoco.mjr_render(self._viewport, self._scene, self._render_context)
        mujoco.mjr_readPixels(self._pixels, None, self._viewport, self._render_context)
        # OpenGL's rows run bottom-up
        return np.ascontiguousarray(self._pixels[::-1].transpose(2, 0, 1), dtype=np.float32) / 255.0

    def close(self) -> None:
        if self._context is not None:
            self._render_context.free()
            self._context.free()
            self._context = None
