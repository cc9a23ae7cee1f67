"""Named Baxter arm configurations used by the demo, the simulator and the tests."""

from __future__ import annotations

import numpy as np

# Baxter's usual "ready" pose: upper arms out and down, elbows bent, grippers in front of the torso.
BAXTER_READY = {
    "left_s0": 0.35,
    "left_s1": -0.55,
    "left_e0": -0.2,
    "left_e1": 1.4,
    "left_w0": 0.2,
    "left_w1": 0.75,
    "left_w2": 0.0,
    "right_s0": -0.35,
    "right_s1": -0.55,
    "right_e0": 0.2,
    "right_e1": 1.4,
    "right_w0": -0.2,
    "right_w1": 0.75,
    "right_w2": 0.0,
}


def baxter_ready(joint_names: list[str]) -> np.ndarray:
    """BAXTER_READY as a joint vector in `joint_names` order (other joints at 0)."""
    return np.array([BAXTER_READY.get(name, 0.0) for name in joint_names])
