"""Calibration (paper section 2.3, eq. 3 and 4): estimators, input validation, CSV and JSON files, CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import typer.main
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

import baxter_guard.cli.calibrate  # noqa: F401  (registers the subcommand on app)
from baxter_guard.calibration import (
    CSV_COLUMNS,
    Calibration,
    CalibrationError,
    calibrate,
    estimate_rigid,
    load_calibration,
    read_pairs_csv,
    solve_exact_four_point,
)
from baxter_guard.cli.app import app

SIGMA_M = 0.005


def camera_pose(position_base: np.ndarray, target_base: np.ndarray, roll_deg: float) -> np.ndarray:
    """T_camera_base of an optical frame (x right, y down, z forward) at `position_base` looking at `target_base`."""
    z = target_base - position_base
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    a = math.radians(roll_deg)
    roll = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    T_base_camera = np.eye(4)
    T_base_camera[:3, :3] = np.column_stack([x, y, z]) @ roll
    T_base_camera[:3, 3] = position_base
    return np.linalg.inv(T_base_camera)


# A Kinect ~2 m in front of the robot, 0.6 m above the base frame, looking back and down at it.
T_TRUE = camera_pose(np.array([2.1, -0.3, 0.6]), np.array([0.5, 0.0, 0.1]), roll_deg=5.0)


def apply(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Eq. 3 with augmented vectors: X' = T X, for (N, 3) points."""
    augmented = np.hstack([points, np.ones((len(points), 1))])
    return (T @ augmented.T).T[:, :3]


def reach_points(n: int, seed: int = 0) -> np.ndarray:
    """`n` points in a 1 m box in front of Baxter, inside the arms' reach (base frame, metres)."""
    return np.random.default_rng(seed).uniform([0.2, -0.6, -0.2], [1.2, 0.6, 0.8], size=(n, 3))


def rotation_error_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    return math.degrees(math.acos(np.clip((np.trace(R_a @ R_b.T) - 1.0) / 2.0, -1.0, 1.0)))


def assert_rigid(T: np.ndarray) -> None:
    np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(T[3], [0.0, 0.0, 0.0, 1.0])


def write_csv(path: Path, base: np.ndarray, camera: np.ndarray, columns: tuple[str, ...] = CSV_COLUMNS) -> Path:
    values = dict(zip(CSV_COLUMNS, np.hstack([base, camera]).T))
    lines = [", ".join(columns)] + [", ".join(repr(float(values[c][i])) for c in columns) for i in range(len(base))]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# --- estimators ----------------------------------------------------------------------------------


def test_noisy_pairs_recover_the_camera_pose():
    rng = np.random.default_rng(42)
    base = reach_points(8, seed=0)
    camera = apply(T_TRUE, base) + rng.normal(0.0, SIGMA_M, size=base.shape)

    result = calibrate(base, camera)

    # At 8 pairs and 5 mm noise the 1 cm / 1 degree bound is not a wide one: over random draws of
    # this geometry about 6 % exceed it (median 5 mm / 0.4 degree). The seed is fixed.
    assert_rigid(result.T_camera_base)
    assert np.linalg.norm(result.T_camera_base[:3, 3] - T_TRUE[:3, 3]) < 0.01
    assert rotation_error_deg(result.T_camera_base[:3, :3], T_TRUE[:3, :3]) < 1.0
    # E[rms^2] = sigma^2 * (3N - 6) / N for a 6-dof fit: 7.5 mm here.
    expected_rms = SIGMA_M * math.sqrt((3 * 8 - 6) / 8)
    assert 0.5 * expected_rms < result.rms_m < 1.5 * expected_rms
    assert result.method == "rigid"
    assert result.residuals_m.shape == (8,)


def test_noise_free_rigid_and_exact4_recover_the_transform():
    base = reach_points(8)
    camera = apply(T_TRUE, base)
    np.testing.assert_allclose(estimate_rigid(base, camera), T_TRUE, atol=1e-9)
    np.testing.assert_allclose(solve_exact_four_point(base[:4], camera[:4]), T_TRUE, atol=1e-9)
    assert calibrate(base, camera).rms_m < 1e-9


def test_exact4_equals_rigid_on_four_noise_free_pairs():
    base = reach_points(4, seed=3)
    camera = apply(T_TRUE, base)
    exact = calibrate(base, camera, method="exact4")
    rigid = calibrate(base, camera, method="rigid")
    np.testing.assert_allclose(exact.T_camera_base, rigid.T_camera_base, atol=1e-9)
    np.testing.assert_allclose(exact.T_camera_base, T_TRUE, atol=1e-9)
    assert exact.method == "exact4"


def test_exact4_on_noisy_pairs_is_rigid_with_honest_residuals():
    # The affine eq. 4 fits 4 pairs exactly; after projection to a rigid T the residuals show the noise.
    base = reach_points(4, seed=3)
    camera = apply(T_TRUE, base) + np.random.default_rng(1).normal(0.0, SIGMA_M, size=base.shape)
    result = calibrate(base, camera, method="exact4")
    assert_rigid(result.T_camera_base)
    # Near the true pose: 4 pairs have no redundancy, so over draws of this noise the error is
    # 17 mm / 2.1 degrees at the median and below 5 cm / 4.2 degrees in 99 % (this draw: 3 mm / 0.4 degrees).
    assert np.linalg.norm(result.T_camera_base[:3, 3] - T_TRUE[:3, 3]) < 0.05
    assert rotation_error_deg(result.T_camera_base[:3, :3], T_TRUE[:3, :3]) < 5.0
    assert result.rms_m > 1e-4
    np.testing.assert_allclose(result.residuals_m, np.linalg.norm(apply(result.T_camera_base, base) - camera, axis=1))


def best_rigid_fit(base: np.ndarray, camera: np.ndarray) -> tuple[np.ndarray, float]:
    """The least-squares rigid fit by numerical minimisation over rotation vector and translation
    from 24 starting rotations (independent of the SVD): (T, rms)."""

    def residuals(x: np.ndarray) -> np.ndarray:
        return (base @ Rotation.from_rotvec(x[:3]).as_matrix().T + x[3:] - camera).ravel()

    best = None
    for start in Rotation.random(24, random_state=5).as_rotvec():
        fit = least_squares(
            residuals,
            np.concatenate([start, camera.mean(axis=0) - base.mean(axis=0)]),
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        if best is None or fit.cost < best.cost:
            best = fit
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = Rotation.from_rotvec(best.x[:3]).as_matrix(), best.x[3:]
    return T, math.sqrt(2.0 * best.cost / len(base))


def test_reflected_camera_points_give_the_best_rotation():
    base = reach_points(6)
    mirror = np.diag([1.0, 1.0, -1.0])
    camera = apply(T_TRUE, base) @ mirror  # a mirror image: no rotation fits exactly
    # rigid: the least-squares rotation and translation, as a numerical minimisation finds them
    rigid = calibrate(base, camera, method="rigid")
    assert_rigid(rigid.T_camera_base)
    T_best, rms_best = best_rigid_fit(base, camera)
    assert rigid.rms_m == pytest.approx(rms_best, abs=1e-9)
    np.testing.assert_allclose(rigid.T_camera_base, T_best, atol=1e-6)
    # exact4: eq. 4 fits the mirror map A = M R_true exactly; every rotation nearest an orthogonal
    # A with det -1 (A times a reflection) is 2 from it in the Frobenius norm, and the translation
    # takes the base centroid to the camera centroid
    exact = calibrate(base[:4], camera[:4], method="exact4").T_camera_base
    assert_rigid(exact)
    assert np.linalg.norm(exact[:3, :3] - mirror @ T_TRUE[:3, :3]) == pytest.approx(2.0, abs=1e-9)
    np.testing.assert_allclose(apply(exact, base[:4].mean(axis=0)[None])[0], camera[:4].mean(axis=0), atol=1e-12)


def test_residuals_match_an_independent_recomputation():
    base = reach_points(10, seed=7)
    camera = apply(T_TRUE, base) + np.random.default_rng(7).normal(0.0, SIGMA_M, size=base.shape)
    result = calibrate(base, camera)
    expected = np.array([np.linalg.norm(apply(result.T_camera_base, b[None])[0] - c) for b, c in zip(base, camera)])
    np.testing.assert_allclose(result.residuals_m, expected, rtol=1e-12, atol=1e-15)
    assert result.rms_m == pytest.approx(math.sqrt(float(np.mean(expected**2))), rel=1e-12)


# --- refused inputs ------------------------------------------------------------------------------


def pairs(n: int = 6) -> tuple[np.ndarray, np.ndarray]:
    base = reach_points(n)
    return base, apply(T_TRUE, base)


def with_value(points: np.ndarray, row: int, col: int, value: float) -> np.ndarray:
    points = points.copy()
    points[row, col] = value
    return points


def test_refuses_three_pairs():
    base, camera = pairs(3)
    with pytest.raises(CalibrationError, match="need at least 4 point pairs, got 3"):
        calibrate(base, camera)


def test_refuses_nan():
    base, camera = pairs()
    with pytest.raises(CalibrationError, match=r"points_camera row 2 is not finite"):
        calibrate(base, with_value(camera, 2, 1, math.nan))


def test_refuses_inf():
    base, camera = pairs()
    with pytest.raises(CalibrationError, match=r"points_base row 4 is not finite: .*inf"):
        estimate_rigid(with_value(base, 4, 0, math.inf), camera)


def test_refuses_collinear_base_points():
    t = np.linspace(0.0, 1.0, 5)[:, None]
    base = np.array([0.3, -0.2, 0.1]) + t * np.array([0.4, 0.5, 0.3])
    with pytest.raises(CalibrationError, match=r"points_base are collinear.*rotation about their line"):
        calibrate(base, apply(T_TRUE, base))


def test_refuses_collinear_camera_points():
    base, camera = pairs(5)
    camera = np.linspace(0.0, 1.0, 5)[:, None] * np.array([0.1, 0.2, 1.0])
    with pytest.raises(CalibrationError, match=r"points_camera are collinear"):
        calibrate(base, camera)


def test_refuses_coincident_points():
    base = np.tile([0.8, 0.1, 0.3], (5, 1))
    with pytest.raises(CalibrationError, match=r"points_base are all coincident"):
        calibrate(base, apply(T_TRUE, base))


def test_exact4_refuses_coplanar_points():
    base = np.array([[0.5, 0.0, 0.0], [0.9, 0.1, 0.0], [0.6, 0.5, 0.0], [1.0, -0.4, 0.0]])  # all at z = 0
    with pytest.raises(CalibrationError, match=r"points_base are coplanar.*eq. 4 needs 4 non-coplanar points"):
        calibrate(base, apply(T_TRUE, base), method="exact4")
    np.testing.assert_allclose(calibrate(base, apply(T_TRUE, base)).T_camera_base, T_TRUE, atol=1e-9)  # rigid copes


def test_exact4_refuses_five_pairs():
    base, camera = pairs(5)
    with pytest.raises(CalibrationError, match=r"exact4 \(eq. 4\) needs exactly 4 point pairs, got 5"):
        calibrate(base, camera, method="exact4")
    with pytest.raises(CalibrationError, match="needs exactly 4 point pairs, got 5"):
        solve_exact_four_point(base, camera)


@pytest.mark.parametrize(
    ("base_shape", "camera_shape", "message"),
    [
        ((6, 3), (5, 3), r"points_base has 6 points but points_camera has 5"),
        ((6, 2), (6, 2), r"points_base must be shaped \(N, 3\), got shape \(6, 2\)"),
        ((6, 3), (18,), r"points_camera must be shaped \(N, 3\), got shape \(18,\)"),
    ],
)
def test_refuses_mismatched_shapes(base_shape, camera_shape, message):
    with pytest.raises(CalibrationError, match=message):
        calibrate(np.ones(base_shape), np.ones(camera_shape))


def test_refuses_unknown_method():
    with pytest.raises(CalibrationError, match=r"method must be one of rigid, exact4, got 'svd'"):
        calibrate(*pairs(), method="svd")  # type: ignore[arg-type]


# --- CSV -----------------------------------------------------------------------------------------


def test_csv_with_reordered_columns_and_whitespace(tmp_path):
    base, camera = pairs(5)
    columns = ("z_camera", "x_base", "y_camera", "z_base", "x_camera", "y_base")
    path = write_csv(tmp_path / "pairs.csv", base, camera, columns)
    path.write_text("  " + path.read_text().replace(",", " ,\t") + "\n\n")  # extra whitespace, blank lines
    read_base, read_camera = read_pairs_csv(path)
    np.testing.assert_array_equal(read_base, base)
    np.testing.assert_array_equal(read_camera, camera)


def test_csv_missing_column(tmp_path):
    path = tmp_path / "pairs.csv"
    path.write_text("x_base,y_base,z_base,x_camera,y_camera\n0,0,0,0,0\n")
    with pytest.raises(CalibrationError, match=r"pairs\.csv line 1: missing column\(s\) z_camera"):
        read_pairs_csv(path)


def test_csv_unexpected_column(tmp_path):
    path = tmp_path / "pairs.csv"
    path.write_text(",".join(CSV_COLUMNS) + ",note\n" + "0,0,0,0,0,0,a\n")
    with pytest.raises(CalibrationError, match=r"pairs\.csv line 1: unexpected column\(s\) note"):
        read_pairs_csv(path)


def test_csv_bad_number_names_the_line(tmp_path):
    path = write_csv(tmp_path / "pairs.csv", *pairs(5))
    lines = path.read_text().splitlines()
    fields = lines[3].split(",")
    fields[CSV_COLUMNS.index("y_camera")] = " 0.4O1"  # letter O for zero
    lines[3] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(CalibrationError, match=r"pairs\.csv line 4, column y_camera: not a number: '0\.4O1'"):
        read_pairs_csv(path)


def test_csv_wrong_field_count(tmp_path):
    path = tmp_path / "pairs.csv"
    path.write_text(",".join(CSV_COLUMNS) + "\n0,0,0,0,0,0\n1,2,3,4,5\n")
    with pytest.raises(CalibrationError, match=r"pairs\.csv line 3: expected 6 fields, got 5"):
        read_pairs_csv(path)


def test_csv_nan_names_the_line(tmp_path):
    path = tmp_path / "pairs.csv"
    path.write_text(",".join(CSV_COLUMNS) + "\n0,0,0,0,0,0\n1,nan,3,4,5,6\n")
    with pytest.raises(CalibrationError, match=r"pairs\.csv line 3, column y_base: not finite"):
        read_pairs_csv(path)


@pytest.mark.parametrize(
    ("text", "message"),
    [("", "empty file"), ("\n  \n", "empty file"), (",".join(CSV_COLUMNS) + "\n", "no point pairs after the header")],
)
def test_csv_empty(tmp_path, text, message):
    path = tmp_path / "pairs.csv"
    path.write_text(text)
    with pytest.raises(CalibrationError, match=rf"pairs\.csv: {message}"):
        read_pairs_csv(path)


# --- JSON ----------------------------------------------------------------------------------------


def noisy_calibration() -> Calibration:
    base = reach_points(8)
    return calibrate(base, apply(T_TRUE, base) + np.random.default_rng(5).normal(0.0, SIGMA_M, size=base.shape))


def test_json_round_trip(tmp_path):
    original = noisy_calibration()
    data = original.to_json()
    assert {"T_camera_base", "rms_m", "residuals_m"} <= data.keys()
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps(data))
    loaded = load_calibration(path)
    np.testing.assert_array_equal(loaded.T_camera_base, original.T_camera_base)
    np.testing.assert_array_equal(loaded.residuals_m, original.residuals_m)
    assert loaded.rms_m == original.rms_m
    assert loaded.method == "rigid"


def test_calibration_is_immutable():
    result = noisy_calibration()
    with pytest.raises(ValueError):
        result.T_camera_base[0, 0] = 2.0


def scaled(T: np.ndarray, factor: float) -> np.ndarray:
    T = T.copy()
    T[:3, :3] *= factor
    return T


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.update(T_camera_base=scaled(T_TRUE, 1.01).tolist()), r"rotation block is not orthonormal"),
        (lambda d: d.update(T_camera_base=(T_TRUE @ np.diag([1.0, 1.0, -1.0, 1.0])).tolist()), r"determinant -1"),
        (lambda d: d.update(T_camera_base=T_TRUE[:3].tolist()), r"must be a 4x4 matrix, got shape \(3, 4\)"),
        (lambda d: d["T_camera_base"][3].__setitem__(0, 0.1), r"last row must be 0, 0, 0, 1"),
        (lambda d: d["T_camera_base"][0].__setitem__(3, "x"), r"must be a 4x4 matrix of numbers"),
        (lambda d: d.pop("T_camera_base"), r"missing field 'T_camera_base'"),
        (lambda d: d.update(rms_m=-1.0), r"field 'rms_m' must be a finite non-negative number"),
    ],
)
def test_load_rejects_bad_content(tmp_path, change, message):
    data = noisy_calibration().to_json()
    change(data)
    path = tmp_path / "bad-calibration.json"
    path.write_text(json.dumps(data))
    with pytest.raises(CalibrationError, match=rf"bad-calibration\.json: .*{message}"):
        load_calibration(path)


def test_load_rejects_invalid_json(tmp_path):
    path = tmp_path / "calibration.json"
    path.write_text("{not json")
    with pytest.raises(CalibrationError, match=r"calibration\.json: not valid JSON"):
        load_calibration(path)


# --- CLI -----------------------------------------------------------------------------------------


def run_cli(*args: str):
    # Typer collapses an app with a single command and no callback into that command; only a
    # group takes the subcommand's name.
    prefix = ["calibrate"] if hasattr(typer.main.get_command(app), "commands") else []
    return CliRunner().invoke(app, [*prefix, *args], env={"COLUMNS": "300"})


def test_cli_writes_the_calibration(tmp_path):
    base = reach_points(8)
    camera = apply(T_TRUE, base) + np.random.default_rng(42).normal(0.0, SIGMA_M, size=base.shape)
    pairs_csv = write_csv(tmp_path / "pairs.csv", base, camera)
    output = tmp_path / "out" / "calibration.json"

    result = run_cli(str(pairs_csv), "-o", str(output))

    assert result.exit_code == 0, result.output
    data = json.loads(output.read_text())
    assert {"T_camera_base", "rms_m", "residuals_m"} <= data.keys()
    T = np.array(data["T_camera_base"])
    assert np.linalg.norm(T[:3, 3] - T_TRUE[:3, 3]) < 0.01
    assert rotation_error_deg(T[:3, :3], T_TRUE[:3, :3]) < 1.0
    assert len(data["residuals_m"]) == 8
    assert f"RMS: {data['rms_m'] * 1e3:.2f} mm" in result.output
    assert f"{data['residuals_m'][7] * 1e3:.2f}" in result.output
    assert "warning" not in result.output
    np.testing.assert_array_equal(load_calibration(output).T_camera_base, T)


def test_cli_exact4_and_default_output(tmp_path, monkeypatch):
    base, camera = pairs(4)
    pairs_csv = write_csv(tmp_path / "pairs.csv", base, camera)
    monkeypatch.chdir(tmp_path)
    result = run_cli(str(pairs_csv), "--method", "exact4")
    assert result.exit_code == 0, result.output
    data = json.loads((tmp_path / "calibration.json").read_text())
    np.testing.assert_allclose(data["T_camera_base"], T_TRUE, atol=1e-9)
    assert data["method"] == "exact4"


def test_cli_warns_on_large_rms(tmp_path):
    base = reach_points(8)
    camera = apply(T_TRUE, base) + np.random.default_rng(0).normal(0.0, 0.03, size=base.shape)
    result = run_cli(str(write_csv(tmp_path / "pairs.csv", base, camera)), "-o", str(tmp_path / "c.json"))
    assert result.exit_code == 0, result.output
    assert "warning: RMS" in result.output and "exceeds 10 mm" in result.output


def test_cli_bad_csv_exits_2_naming_the_file(tmp_path):
    path = tmp_path / "broken.csv"
    path.write_text(",".join(CSV_COLUMNS) + "\n0,0,0,0,0,zero\n")
    output = tmp_path / "calibration.json"
    result = run_cli(str(path), "-o", str(output))
    assert result.exit_code == 2
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert f"{path} line 2, column z_camera: not a number: 'zero'" in result.output
    assert "Traceback" not in result.output
    assert not output.exists()


def test_cli_degenerate_pairs_and_missing_file_exit_2(tmp_path):
    base = np.tile([0.8, 0.1, 0.3], (4, 1))
    path = write_csv(tmp_path / "same.csv", base, apply(T_TRUE, base))
    result = run_cli(str(path), "-o", str(tmp_path / "c.json"))
    assert result.exit_code == 2
    assert f"{path}: points_base are all coincident" in result.output

    missing = tmp_path / "missing.csv"
    result = run_cli(str(missing))
    assert result.exit_code == 2
    assert f"cannot read {missing}" in result.output
