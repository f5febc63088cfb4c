"""The myCobot's wrist camera through OpenCV: one RGB frame per step, resized to the task's image
shape, as a float32 (3, H, W) array in [0, 1] (the layout of the ManiSkill image observations)."""

from __future__ import annotations

from typing import Any

import numpy as np

from harness.errors import UserError
from tasks.mycobot.config_types import CameraConfig


class WristCamera:
    def __init__(self, config: CameraConfig, image_shape: tuple[int, int, int]) -> None:
        try:
            import cv2
        except ImportError:
            raise UserError("the wrist camera needs OpenCV: pip install opencv-python-headless") from None
        self._cv2: Any = cv2
        self.image_shape = image_shape
        self.capture = cv2.VideoCapture(config.device)
        if not self.capture.isOpened():
            raise UserError(f"cannot open the wrist camera {config.device!r} (camera: device in the myCobot config)")
        for _ in range(config.warmup_frames):
            self.capture.read()

    def frame(self) -> np.ndarray:
        ok, bgr = self.capture.read()
        if not ok or bgr is None:
            raise RuntimeError("the wrist camera returned no frame (unplugged?)")
        _, height, width = self.image_shape
        rgb = self._cv2.cvtColor(self._cv2.resize(bgr, (width, height), interpolation=self._cv2.INTER_AREA), self._cv2.COLOR_BGR2RGB)
        return np.ascontiguousarray(rgb.transpose(2, 0, 1), dtype=np.float32) / 255.0

    def close(self) -> None:
        self.capture.release()
