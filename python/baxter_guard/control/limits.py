"""Joint limits applied to a commanded joint velocity (the URDF's velocity and position limits)."""

from __future__ import annotations

import numpy as np


def limit_joint_velocity(
    theta_dot: np.ndarray, q: np.ndarray, lower: np.ndarray, upper: np.ndarray, velocity_limit: np.ndarray, dt: float
) -> np.ndarray:
    """θ̇ within the limits: first scaled uniformly (direction kept) so that |θ̇_i| ≤ velocity_limit_i,
    then every component that would take q_i past lower_i or upper_i within dt is set to 0.
    All arrays are (n,) for the same n joints."""
    arrays = {"theta_dot": theta_dot, "q": q, "lower": lower, "upper": upper, "velocity_limit": velocity_limit}
    arrays = {name: np.asarray(value, dtype=np.float64) for name, value in arrays.items()}
    n = arrays["theta_dot"].shape
    for name, value in arrays.items():
        if value.ndim != 1 or value.shape != n:
            raise ValueError(f"{name} must have shape {n} like theta_dot, got {value.shape}")
        if np.isnan(value).any() or (name in ("theta_dot", "q") and not np.all(np.isfinite(value))):
            raise ValueError(f"{name} has {'non-finite' if name in ('theta_dot', 'q') else 'NaN'} entries: {value}")
    if not np.all(arrays["velocity_limit"] > 0):
        raise ValueError(f"velocity_limit must be > 0, got {arrays['velocity_limit']}")
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    theta_dot, q = arrays["theta_dot"], arrays["q"]
    ratio = float(np.max(np.abs(theta_dot) / arrays["velocity_limit"], initial=0.0))
    limited = theta_dot / ratio if ratio > 1.0 else theta_dot.copy()
    q_next = q + limited * dt
    crossing = ((limited > 0) & (q_next > arrays["upper"])) | ((limited < 0) & (q_next < arrays["lower"]))
    limited[crossing] = 0.0
    return limited
