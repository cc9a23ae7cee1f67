"""Camera-to-robot calibration: `T_camera_base` from point pairs (paper section 2.3, eq. 3 and 4).

`T_camera_base` maps robot-base coordinates to camera (optical frame) coordinates,
X_camera = T_camera_base · X_base with augmented 4-vectors (eq. 3). Each pair is one point measured
in both frames: in the base frame by forward kinematics of the end-effector, in the camera frame by
picking the same point in the cloud (Remark 1).

Two estimators:
- `estimate_rigid`: rigid least squares over N >= 4 pairs (Kabsch/Umeyama without scale). The default.
- `solve_exact_four_point`: the paper's eq. 4 for exactly 4 non-coplanar pairs, projected to the
  nearest rigid transform.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from .io.textfile import read_text

Method = Literal["rigid", "exact4"]
METHODS: tuple[str, ...] = get_args(Method)
MIN_PAIRS = 4

# Degenerate geometry: a point set is collinear (or coplanar) when the second (third) singular value
# of its centred coordinates is below max(DEGENERATE_REL_TOL * first singular value,
# DEGENERATE_ABS_TOL_M); coincident when the first one is below DEGENERATE_ABS_TOL_M.
DEGENERATE_REL_TOL = 1e-6
DEGENERATE_ABS_TOL_M = 1e-9

# A coordinate beyond ±this is refused: no point the camera and the robot both reach is that far from
# either origin, and a number that large (millimetres for metres, a typo) would place the camera as far.
MAX_COORDINATE_M = 100.0
AXES = ("x", "y", "z")

# A loaded T_camera_base must have |R^T R - I| <= this (elementwise) and |det R - 1| <= this.
ORTHONORMAL_TOL = 1e-6

CSV_COLUMNS: tuple[str, ...] = ("x_base", "y_base", "z_base", "x_camera", "y_camera", "z_camera")


class CalibrationError(ValueError):
    """Calibration input or file content that cannot give a valid `T_camera_base`."""


@dataclass(frozen=True, eq=False)
class Calibration:
    """An estimated `T_camera_base` and how well it fits the pairs it came from."""

    T_camera_base: np.ndarray  # (4, 4) float64, rigid
    residuals_m: np.ndarray  # (N,) ||T · X_base - X_camera|| per pair, metres
    rms_m: float
    method: str

    def __post_init__(self) -> None:
        # Frozen means frozen: keep read-only float64 copies of the arrays.
        for name in ("T_camera_base", "residuals_m"):
            array = np.array(getattr(self, name), dtype=np.float64)
            array.flags.writeable = False
            object.__setattr__(self, name, array)
        object.__setattr__(self, "rms_m", float(self.rms_m))

    def to_json(self) -> dict[str, Any]:
        """The JSON object written to `calibration.json`."""
        return {
            "T_camera_base": self.T_camera_base.tolist(),
            "rms_m": self.rms_m,
            "residuals_m": self.residuals_m.tolist(),
            "method": self.method,
        }

    @classmethod
    def from_json(cls, data: Any, source: str = "calibration JSON") -> Calibration:
        """Validate a `to_json()` object; `source` (e.g. the file name) prefixes every error."""
        if not isinstance(data, Mapping):
            raise CalibrationError(f"{source}: expected a JSON object, got {type(data).__name__}")
        for key in ("T_camera_base", "rms_m", "residuals_m"):
            if key not in data:
                raise CalibrationError(f"{source}: missing field '{key}'")
        T = _validated_transform(data["T_camera_base"], f"{source}: field 'T_camera_base'")

        try:
            residuals = np.asarray(data["residuals_m"], dtype=np.float64)
        except (TypeError, ValueError, OverflowError) as e:  # OverflowError: an integer beyond float's range
            raise CalibrationError(f"{source}: field 'residuals_m' must be a list of numbers ({e})") from None
        if residuals.ndim != 1 or not np.all(np.isfinite(residuals)) or np.any(residuals < 0):
            raise CalibrationError(
                f"{source}: field 'residuals_m' must be a list of finite non-negative numbers, "
                f"got {data['residuals_m']!r}"
            )

        rms = data["rms_m"]
        if isinstance(rms, bool) or not isinstance(rms, (int, float)) or not _finite(rms) or rms < 0:
            raise CalibrationError(f"{source}: field 'rms_m' must be a finite non-negative number, got {rms!r}")

        method = data.get("method", "unknown")
        if not isinstance(method, str):
            raise CalibrationError(f"{source}: field 'method' must be a string, got {method!r}")
        return cls(T_camera_base=T, residuals_m=residuals, rms_m=float(rms), method=method)


def _finite(value: int | float) -> bool:
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer beyond the range of a float (JSON integers have no limit)
        return False


def load_calibration(path: str | os.PathLike[str]) -> Calibration:
    """Read and validate a calibration JSON file written by `Calibration.to_json`."""
    text = read_text(path, str(path), CalibrationError)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise CalibrationError(f"{path}: not valid JSON ({e})") from None
    except RecursionError:
        raise CalibrationError(f"{path}: not valid JSON (nested too deeply)") from None
    return Calibration.from_json(data, source=str(path))


def estimate_rigid(points_base: np.ndarray, points_camera: np.ndarray) -> np.ndarray:
    """Rigid least-squares `T_camera_base` from N >= 4 pairs of (N, 3) points in metres.

    Minimises sum_i ||R x_base_i + t - x_camera_i||^2 over rotations R (Kabsch/Umeyama, no scale).
    """
    base, camera = _validated_pairs(points_base, points_camera)
    return _kabsch(base, camera)


def solve_exact_four_point(points_base: np.ndarray, points_camera: np.ndarray) -> np.ndarray:
    """The paper's eq. 4: T = [X'_1 .. X'_4] [X_1 .. X_4]^-1 from exactly 4 non-coplanar pairs.

    X_i / X'_i are the augmented base / camera points as columns of 4x4 matrices. The paper asks
    for "non-collinear" points, but the 4x4 matrix is invertible only when they are non-coplanar.
    This is an affine solve: it fits all 4 pairs exactly (12 equations, 12 unknowns), so it is rigid
    only for noise-free data. The 3x3 block is therefore projected to the nearest rotation (SVD)
    and the translation refitted for that rotation, so the result is always rigid and its residuals
    honestly show the measurement noise instead of being zero by construction.
    """
    base, camera = _validated_pairs(points_base, points_camera, exact4=True)
    return _exact_four_point(base, camera)


def calibrate(points_base: np.ndarray, points_camera: np.ndarray, method: Method = "rigid") -> Calibration:
    """Estimate `T_camera_base` with `method` ("rigid" or "exact4") and report the per-pair residuals."""
    if method not in METHODS:
        raise CalibrationError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    base, camera = _validated_pairs(points_base, points_camera, exact4=method == "exact4")
    T = _kabsch(base, camera) if method == "rigid" else _exact_four_point(base, camera)
    residuals = np.linalg.norm(base @ T[:3, :3].T + T[:3, 3] - camera, axis=1)  # eq. 3 per pair
    return Calibration(
        T_camera_base=T,
        residuals_m=residuals,
        rms_m=float(np.sqrt(np.mean(residuals**2))),
        method=method,
    )


def read_pairs_csv(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """Read point pairs (metres) from a CSV whose header has exactly the columns in `CSV_COLUMNS`.

    Column order is free; whitespace around fields and blank lines are ignored; the file is UTF-8
    text (a byte-order mark is accepted); every value is finite and within ±MAX_COORDINATE_M.
    Returns `(points_base, points_camera)`, each (N, 3) float64.
    """
    rows: list[tuple[int, list[str]]] = []  # (line number, stripped fields), blank lines skipped
    reader = csv.reader(io.StringIO(read_text(path, str(path), CalibrationError), newline=""))
    for row in reader:
        fields = [field.strip() for field in row]
        if any(fields):
            rows.append((reader.line_num, fields))
    if not rows:
        raise CalibrationError(f"{path}: empty file, expected a header line {','.join(CSV_COLUMNS)}")

    header_line, header = rows[0]
    missing = [c for c in CSV_COLUMNS if c not in header]
    unexpected = [c for c in header if c not in CSV_COLUMNS]
    duplicated = sorted({c for c in header if header.count(c) > 1})
    if missing or unexpected or duplicated:
        problems = [
            f"{label} column(s) {', '.join(names)}"
            for label, names in (("missing", missing), ("unexpected", unexpected), ("duplicated", duplicated))
            if names
        ]
        raise CalibrationError(
            f"{path} line {header_line}: {'; '.join(problems)} (expected the columns {','.join(CSV_COLUMNS)})"
        )
    if len(rows) == 1:
        raise CalibrationError(f"{path}: no point pairs after the header line")

    order = [header.index(c) for c in CSV_COLUMNS]
    values = np.empty((len(rows) - 1, len(CSV_COLUMNS)))
    for i, (line, fields) in enumerate(rows[1:]):
        if len(fields) != len(CSV_COLUMNS):
            raise CalibrationError(f"{path} line {line}: expected {len(CSV_COLUMNS)} fields, got {len(fields)}")
        for j, k in enumerate(order):
            try:
                value = float(fields[k])
            except ValueError:
                raise CalibrationError(
                    f"{path} line {line}, column {CSV_COLUMNS[j]}: not a number: {fields[k]!r}"
                ) from None
            if not math.isfinite(value):
                raise CalibrationError(f"{path} line {line}, column {CSV_COLUMNS[j]}: not finite: {fields[k]!r}")
            if abs(value) > MAX_COORDINATE_M:
                raise CalibrationError(
                    f"{path} line {line}, column {CSV_COLUMNS[j]}: {fields[k]} is beyond "
                    f"±{MAX_COORDINATE_M:g} m (coordinates are metres)"
                )
            values[i, j] = value
    return values[:, :3].copy(), values[:, 3:].copy()


def _validated_pairs(points_base: Any, points_camera: Any, exact4: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Both point sets as (N, 3) float64 arrays, or a CalibrationError saying what is wrong."""
    sets: dict[str, np.ndarray] = {}
    for name, points in (("points_base", points_base), ("points_camera", points_camera)):
        try:
            array = np.asarray(points, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise CalibrationError(f"{name} must be an (N, 3) array of numbers ({e})") from None
        if array.ndim != 2 or array.shape[1] != 3:
            raise CalibrationError(f"{name} must be shaped (N, 3), got shape {array.shape}")
        sets[name] = array
    base, camera = sets["points_base"], sets["points_camera"]
    if len(base) != len(camera):
        raise CalibrationError(f"points_base has {len(base)} points but points_camera has {len(camera)}")
    if len(base) < MIN_PAIRS:
        raise CalibrationError(f"need at least {MIN_PAIRS} point pairs, got {len(base)}")
    if exact4 and len(base) != 4:
        raise CalibrationError(f"method exact4 (eq. 4) needs exactly 4 point pairs, got {len(base)}; use rigid")
    for name, array in sets.items():
        bad = np.flatnonzero(~np.all(np.isfinite(array), axis=1))
        if bad.size:
            raise CalibrationError(f"{name} row {bad[0]} is not finite: {array[bad[0]].tolist()}")
        far = np.argwhere(np.abs(array) > MAX_COORDINATE_M)
        if far.size:
            row, column = far[0]
            raise CalibrationError(
                f"{name} row {row}, column {AXES[column]}: {array[row, column]:g} is beyond "
                f"±{MAX_COORDINATE_M:g} m (coordinates are metres)"
            )
    for name, array in sets.items():
        _check_geometry(name, array, exact4)
    return base, camera


def _check_geometry(name: str, points: np.ndarray, exact4: bool) -> None:
    """Refuse point sets that do not fix the transform (see DEGENERATE_REL_TOL)."""
    s = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    if s[0] < DEGENERATE_ABS_TOL_M:
        raise CalibrationError(f"{name} are all coincident (spread {s[0]:.3g} m): the transform is not determined")
    tol = max(DEGENERATE_REL_TOL * s[0], DEGENERATE_ABS_TOL_M)
    if s[1] < tol:
        raise CalibrationError(
            f"{name} are collinear (singular values {s[0]:.3g}, {s[1]:.3g} m): "
            "the rotation about their line is not determined"
        )
    if exact4 and s[2] < tol:
        raise CalibrationError(
            f"{name} are coplanar (singular values {s[0]:.3g}, {s[1]:.3g}, {s[2]:.3g} m): "
            "eq. 4 needs 4 non-coplanar points; use rigid"
        )


def _kabsch(base: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """Rigid least-squares fit camera ~ R base + t of validated (N, 3) arrays, as a 4x4 matrix."""
    centroid_base, centroid_camera = base.mean(axis=0), camera.mean(axis=0)
    U, _, Vt = np.linalg.svd((base - centroid_base).T @ (camera - centroid_camera))
    return _rigid(_proper_rotation(Vt.T, U.T), centroid_base, centroid_camera)  # R = V D U^T


def _exact_four_point(base: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """Eq. 4 on validated (4, 3) arrays, projected to the nearest rigid transform."""
    X_base = np.vstack([base.T, np.ones(4)])  # columns X_1 .. X_4
    X_camera = np.vstack([camera.T, np.ones(4)])  # columns X'_1 .. X'_4
    T_affine = np.linalg.solve(X_base.T, X_camera.T).T  # T = X_camera X_base^-1, eq. 4
    U, _, Vt = np.linalg.svd(T_affine[:3, :3])
    return _rigid(_proper_rotation(U, Vt), base.mean(axis=0), camera.mean(axis=0))  # R = U D Vt


def _proper_rotation(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A D B for orthogonal A, B, with D = diag(1, 1, det(A B)) so that the result is a rotation, not a reflection."""
    D = np.diag([1.0, 1.0, 1.0 if np.linalg.det(A @ B) > 0 else -1.0])
    return A @ D @ B


def _rigid(R: np.ndarray, centroid_base: np.ndarray, centroid_camera: np.ndarray) -> np.ndarray:
    """4x4 [R t; 0 1] with the translation that is least squares for R: t = c_camera - R c_base."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = centroid_camera - R @ centroid_base
    return T


def _validated_transform(value: Any, what: str) -> np.ndarray:
    """`value` as a 4x4 rigid homogeneous matrix, or a CalibrationError starting with `what`."""
    try:
        T = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer beyond float's range
        raise CalibrationError(f"{what} must be a 4x4 matrix of numbers, got {value!r}") from None
    if T.shape != (4, 4):
        raise CalibrationError(f"{what} must be a 4x4 matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise CalibrationError(f"{what} has non-finite entries: {T.tolist()}")
    if not np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0]):
        raise CalibrationError(f"{what} last row must be 0, 0, 0, 1, got {T[3].tolist()}")
    R = T[:3, :3]
    error = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if error > ORTHONORMAL_TOL:
        raise CalibrationError(
            f"{what} rotation block is not orthonormal (max |R^T R - I| = {error:.3g} > {ORTHONORMAL_TOL:g})"
        )
    det = float(np.linalg.det(R))
    if abs(det - 1.0) > ORTHONORMAL_TOL:
        raise CalibrationError(f"{what} rotation block has determinant {det:.6g}, expected +1 (a reflection?)")
    return T
