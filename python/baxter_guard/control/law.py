"""The avoidance control law of the paper's §4 (eq. 14-20) as pure numpy functions.

Shapes: n joints of one arm, m task components (m = 3 here: the end-effector position), vectors
in the robot base frame. Every function checks its inputs and raises ValueError naming the bad one.
"""

from __future__ import annotations

import numpy as np

# A singular value of J_e below this fraction of the largest one counts as zero in the projector.
PROJECTOR_RTOL = 1e-10
# The row of eq. 19/20 counts as vanishing below this fraction of |xdot| * |J_task|.
ROW_RTOL = 1e-10
# Below this distance (m) p_cr and p_co coincide and eq. 16 has no direction.
MIN_DISTANCE_M = 1e-9


def _finite(name: str, value, ndim: int) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} has non-finite entries: {array}")
    return array


def _vector3(name: str, value) -> np.ndarray:
    array = _finite(name, value, 1)
    if array.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {array.shape}")
    return array


def damped_pinv(J: np.ndarray, damping: float) -> np.ndarray:
    """J† = Jᵀ(JJᵀ + λ²I)⁻¹ (eq. 15; λ = damping). λ = 0 gives the paper's Jᵀ(JJᵀ)⁻¹, which needs
    J of full row rank; λ > 0 keeps J† bounded (≤ 1/(2λ)) near singularities at the price of a
    task error of order λ²/σ² per singular value σ."""
    J = _finite("J", J, 2)
    if not np.isfinite(damping) or damping < 0:
        raise ValueError(f"damping must be finite and >= 0, got {damping}")
    m = J.shape[0]
    gram = J @ J.T + damping**2 * np.eye(m)
    try:
        return np.linalg.solve(gram, J).T  # (JJᵀ + λ²I) is symmetric: solve(G, J)ᵀ = Jᵀ G⁻¹
    except np.linalg.LinAlgError:
        raise ValueError(f"JJᵀ + λ²I is singular (J of rank < {m} with damping {damping}); use damping > 0") from None


def null_space_projector(J: np.ndarray) -> np.ndarray:
    """N = I − J⁺J with J⁺ the exact (SVD) pseudo-inverse: the orthogonal projector onto the null
    space of J (eq. 15, 18), so J N = 0 and N² = N even where a damped J† would leak into the task."""
    J = _finite("J", J, 2)
    _, sigma, Vt = np.linalg.svd(J, full_matrices=False)
    rank = int(np.sum(sigma > PROJECTOR_RTOL * sigma[0])) if sigma.size and sigma[0] > 0 else 0
    V_range = Vt[:rank].T
    return np.eye(J.shape[1]) - V_range @ V_range.T


def lead_distance_m(closing_speed_mps: float, lead_time_s: float) -> float:
    """How much nearer the obstacle will be `lead_time_s` ahead at its closing speed (> 0
    approaching): lead_time_s · max(0, closing_speed_mps). A static or receding obstacle gives 0."""
    if not np.isfinite(closing_speed_mps):
        raise ValueError(f"closing_speed_mps must be finite, got {closing_speed_mps}")
    if not np.isfinite(lead_time_s) or lead_time_s < 0:
        raise ValueError(f"lead_time_s must be finite and >= 0, got {lead_time_s}")
    return float(lead_time_s) * max(0.0, float(closing_speed_mps))


def avoidance_velocity(
    p_robot: np.ndarray, p_obstacle: np.ndarray, d_o: float, d_c: float, v_max: float, lead_m: float = 0.0
) -> np.ndarray:
    """ẋ_o (3,), eq. 16, with unit direction (p_cr − p_co)/|p_cr − p_co| away from the obstacle
    and d = |p_cr − p_co| − lead_m the distance the law sees (lead_m = 0: the paper's law; with
    `lead_distance_m` the distance predicted ahead): 0 for d ≥ d_o; (d_o − d)/(d_o − d_c)·v_max
    along it for d_c < d < d_o; v_max along it for d ≤ d_c. Coincident points (|p_cr − p_co| < 1 nm)
    have no direction: ValueError."""
    p_robot = _vector3("p_robot", p_robot)
    p_obstacle = _vector3("p_obstacle", p_obstacle)
    if not 0 < d_c < d_o:
        raise ValueError(f"need 0 < d_c < d_o, got d_c = {d_c}, d_o = {d_o}")
    if not v_max > 0:
        raise ValueError(f"v_max must be > 0, got {v_max}")
    if not np.isfinite(lead_m) or lead_m < 0:
        raise ValueError(f"lead_m must be finite and >= 0, got {lead_m}")
    offset = p_robot - p_obstacle
    distance = float(np.linalg.norm(offset))
    d = distance - lead_m
    if d >= d_o:
        return np.zeros(3)
    if distance < MIN_DISTANCE_M:
        raise ValueError(
            f"p_robot {p_robot} and p_obstacle {p_obstacle} coincide (d = {distance:.3g} m): "
            "the avoidance direction of eq. 16 is undefined"
        )
    speed = v_max if d <= d_c else (d_o - d) / (d_o - d_c) * v_max
    return speed * offset / distance


def restoring_velocity(e_r: np.ndarray, K_r) -> np.ndarray:
    """ẋ_r = K_r e_r (eq. 17); K_r a positive scalar or a symmetric positive definite matrix."""
    e_r = _finite("e_r", e_r, 1)
    K = np.asarray(K_r, dtype=np.float64)
    if K.ndim == 0:
        if not K > 0:
            raise ValueError(f"K_r must be > 0, got {K_r}")
        return float(K) * e_r
    if K.shape != (e_r.size, e_r.size):
        raise ValueError(f"K_r must be a scalar or ({e_r.size}, {e_r.size}), got shape {K.shape}")
    if not np.allclose(K, K.T) or np.linalg.eigvalsh(K).min() <= 0:
        raise ValueError(f"K_r must be symmetric positive definite, got {K.tolist()}")
    return K @ e_r


def null_space_term(
    xdot: np.ndarray, J_task: np.ndarray, N: np.ndarray, Je_pinv: np.ndarray, xdot_e: np.ndarray
) -> np.ndarray:
    """z (n,) of eq. 19 (J_task = J_o, xdot = ẋ_o) or eq. 20 (J_task = J_r, xdot = ẋ_r):

        z = [ẋᵀ J N]† (ẋᵀẋ − ẋᵀ J J_e† ẋ_e),   N = I − J_e†J_e.

    ẋᵀJN is a 1×n row r, so z = rᵀ s / (r rᵀ) with the scalar s. With θ̇ = J_e†ẋ_e + N z and N a
    projector this makes ẋᵀ J θ̇ = ẋᵀẋ: the task point moves along ẋ at the speed asked for,
    using the null space only. z = 0 when ẋ = 0 or r vanishes (ẋ cannot be reached without
    disturbing the end-effector)."""
    xdot = _finite("xdot", xdot, 1)
    J_task = _finite("J_task", J_task, 2)
    N = _finite("N", N, 2)
    Je_pinv = _finite("Je_pinv", Je_pinv, 2)
    xdot_e = _finite("xdot_e", xdot_e, 1)
    n = N.shape[0]
    if J_task.shape != (xdot.size, n):
        raise ValueError(
            f"J_task must have shape ({xdot.size}, {n}) for xdot {xdot.shape} and N {N.shape}, got {J_task.shape}"
        )
    if N.shape != (n, n):
        raise ValueError(f"N must be square, got {N.shape}")
    if Je_pinv.shape != (n, xdot_e.size):
        raise ValueError(f"Je_pinv must have shape ({n}, {xdot_e.size}), got {Je_pinv.shape}")
    row = xdot @ J_task @ N
    row_norm = float(np.linalg.norm(row))
    if row_norm <= ROW_RTOL * np.linalg.norm(xdot) * np.linalg.norm(J_task, 2):
        return np.zeros(n)
    s = float(xdot @ xdot - xdot @ J_task @ Je_pinv @ xdot_e)
    return row * (s / row_norm**2)


def task_velocity(xdot_d: np.ndarray, e_x: np.ndarray, K_e) -> np.ndarray:
    """ẋ_e = ẋ_d + K_e e_x: the end-effector velocity the law asks for (eq. 18), K_e a scalar or (m, m)."""
    K = np.asarray(K_e, dtype=np.float64)
    if K.ndim and K.shape != (e_x.size, e_x.size):
        raise ValueError(f"K_e must be a scalar or ({e_x.size}, {e_x.size}), got shape {K.shape}")
    return xdot_d + (K @ e_x if K.ndim else float(K) * e_x)


def blend_weight(xdot_o: np.ndarray, blend: float) -> float:
    """α of eq. 18: `blend` while the avoidance is active (ẋ_o ≠ 0, an obstacle seen inside d_o),
    0 otherwise, so the restoring term z_r of eq. 20, built to realise ẋ_r exactly, acts in full
    once the obstacle has gone instead of scaled down by (1 − blend)."""
    xdot_o = _vector3("xdot_o", xdot_o)
    if not 0.0 <= blend <= 1.0:
        raise ValueError(f"blend must be in [0, 1], got {blend}")
    return float(blend) if np.any(xdot_o) else 0.0


def control_law(
    Je_pinv: np.ndarray,
    N: np.ndarray,
    xdot_d: np.ndarray,
    e_x: np.ndarray,
    K_e,
    z_o: np.ndarray,
    z_r: np.ndarray,
    alpha: float,
) -> np.ndarray:
    """θ̇_d = J_e†(ẋ_d + K_e e_x) + N[α z_o + (1 − α) z_r] (eq. 18), N = I − J_e†J_e.
    K_e is a scalar or an (m, m) matrix; alpha in [0, 1]."""
    Je_pinv = _finite("Je_pinv", Je_pinv, 2)
    N = _finite("N", N, 2)
    xdot_d = _finite("xdot_d", xdot_d, 1)
    e_x = _finite("e_x", e_x, 1)
    z_o = _finite("z_o", z_o, 1)
    z_r = _finite("z_r", z_r, 1)
    n, m = Je_pinv.shape
    if xdot_d.shape != (m,) or e_x.shape != (m,):
        raise ValueError(f"xdot_d and e_x must have shape ({m},), got {xdot_d.shape} and {e_x.shape}")
    if N.shape != (n, n) or z_o.shape != (n,) or z_r.shape != (n,):
        raise ValueError(f"N must be ({n}, {n}) and z_o, z_r ({n},), got {N.shape}, {z_o.shape}, {z_r.shape}")
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must be in [0, 1], got {alpha}")
    return Je_pinv @ task_velocity(xdot_d, e_x, K_e) + N @ (alpha * z_o + (1.0 - alpha) * z_r)
