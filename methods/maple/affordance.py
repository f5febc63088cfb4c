"""MAPLE's affordance score: how well a primitive's position parameter agrees with the task's
keypoints for that primitive (Nasiriany et al. 2022, Sec. IV-C).

    d     = || max(|point - keypoint| - box, 0) ||      (distance outside the keypoint's box)
    score = max over keypoints of 1 - tanh(SCALE * d)

1 inside the box, decaying with the distance outside it. A primitive without keypoints
(atomic, release) or without a position scores 1. The shaped reward of a primitive is
`r - lambda_aff * (1 - score)`.
"""

from __future__ import annotations

import numpy as np

SCALE = 10.0  # 1/m: 5 cm outside the box scores 1 - tanh(0.5) = 0.54


def affordance_score(point: np.ndarray | None, keypoints: np.ndarray | None, box: np.ndarray) -> float:
    if point is None or keypoints is None or len(keypoints) == 0:
        return 1.0
    outside = np.maximum(np.abs(np.asarray(keypoints) - np.asarray(point)) - np.asarray(box), 0.0)
    return float(np.max(1.0 - np.tanh(SCALE * np.linalg.norm(outside, axis=-1))))
