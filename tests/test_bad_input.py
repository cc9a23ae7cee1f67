"""Bad input a user can give, each refused in one line naming the file, variable or key (exit code 2
on the command line), or accepted where it is valid after all (a byte-order mark, any memory layout)."""

from __future__ import annotations

import codecs
import json
import os
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

from baxter_guard.calibration import CSV_COLUMNS, CalibrationError, calibrate, load_calibration, read_pairs_csv
from baxter_guard.config import ConfigError, GuardConfig, config_from_dict, dump_config, load_config
from baxter_guard.guard import Guard
from baxter_guard.io.recording import Recording, RecordingError
from baxter_guard.skeleton import SkeletonError, load_skeleton_spec
from scenes import T_CAMERA_BASE
from test_cli import SCRIPT, run
from test_recording import write_small

UTF16 = "[roi]\nradius_m = 0.3\n".encode("utf-16")  # with its byte-order mark, as Windows editors save it
BINARY = bytes(range(256))
HEADER_LINE = ",".join(CSV_COLUMNS) + "\n"


def one_line_error(result: subprocess.CompletedProcess, *names: str) -> None:
    """The error a command printed: exit code 2, one line, no traceback, naming every `names`."""
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr
    for name in names:
        assert name in result.stderr, result.stderr


# --------------------------------------------------------------------------------------------
# Files that are not UTF-8 text


@pytest.mark.parametrize(
    "name, data, message",
    [
        ("guard.toml", UTF16, "is UTF-16 text"),
        ("guard.yaml", BINARY, r"is not UTF-8 text: byte 0x80 on line 2 \(offset 128\)"),
    ],
)
def test_an_undecodable_config_file_is_named(tmp_path, name, data, message):
    (tmp_path / name).write_bytes(data)
    with pytest.raises(ConfigError, match=rf"config file '.*{name}' {message}"):
        load_config(tmp_path / name)


def test_the_command_line_names_an_undecodable_config_file(tmp_path):
    (tmp_path / "guard.toml").write_bytes(UTF16)
    one_line_error(run("config", "--config", str(tmp_path / "guard.toml")), "guard.toml", "UTF-16", "save it as UTF-8")


@pytest.mark.parametrize(
    "name, text", [("guard.toml", "[roi]\nradius_m = 0.3\n"), ("guard.yaml", "roi:\n  radius_m: 0.3\n")]
)
def test_a_config_file_with_a_byte_order_mark_loads(tmp_path, name, text):
    (tmp_path / name).write_bytes(codecs.BOM_UTF8 + text.encode())
    assert load_config(tmp_path / name).roi.radius_m == 0.3


def test_the_command_line_accepts_a_config_file_with_a_byte_order_mark(tmp_path):
    (tmp_path / "guard.toml").write_bytes(codecs.BOM_UTF8 + b"[roi]\nradius_m = 0.3\n")
    result = run("config", "--config", str(tmp_path / "guard.toml"), "--dump")
    assert result.returncode == 0, result.stderr
    assert tomllib.loads(result.stdout)["roi"]["radius_m"] == 0.3


@pytest.mark.parametrize(
    "data, message",
    [
        (HEADER_LINE.encode("utf-16"), "is UTF-16 text"),
        (HEADER_LINE.encode() + BINARY, "is not UTF-8 text: byte 0x80 on line 3"),
    ],
)
def test_an_undecodable_pairs_csv_is_named(tmp_path, data, message):
    (tmp_path / "pairs.csv").write_bytes(data)
    with pytest.raises(CalibrationError, match=f"pairs.csv {message}"):
        read_pairs_csv(tmp_path / "pairs.csv")
    one_line_error(run("calibrate", str(tmp_path / "pairs.csv"), "-o", str(tmp_path / "c.json")), "pairs.csv")
    assert not (tmp_path / "c.json").exists()


def test_an_undecodable_calibration_or_skeleton_file_is_named(tmp_path):
    (tmp_path / "calibration.json").write_bytes(BINARY)
    with pytest.raises(CalibrationError, match="calibration.json is not UTF-8 text"):
        load_calibration(tmp_path / "calibration.json")
    (tmp_path / "skeleton.yaml").write_bytes(UTF16)
    with pytest.raises(SkeletonError, match="skeleton file '.*skeleton.yaml' is UTF-16 text"):
        load_skeleton_spec(tmp_path / "skeleton.yaml")


# --------------------------------------------------------------------------------------------
# The environment and recordings


@pytest.mark.parametrize("uri", ["garbage", "", "http://localhost:99999"])
def test_a_bad_ros_master_uri_is_named_by_sources(uri):
    pytest.importorskip("rosgraph", reason="needs Debian's ROS 1 Python packages")
    env = {**os.environ, "ROS_MASTER_URI": uri}
    result = subprocess.run([str(SCRIPT), "sources", "--json"], capture_output=True, text=True, env=env, timeout=120)
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr  # sources: exit code 0 either way
    ros = next(s for s in json.loads(result.stdout) if s["name"] == "ros")
    assert not ros["available"] and ros["detail"].startswith(f"ROS_MASTER_URI={uri!r} is not a ROS master URI")


def test_a_recording_camera_out_of_range_is_named_with_meta_json(tmp_path):
    rec = write_small(tmp_path / "rec")
    meta = json.loads((rec / "meta.json").read_text())
    (rec / "meta.json").write_text(json.dumps({**meta, "width": 100000}))
    with pytest.raises(RecordingError) as error:
        Recording.open(rec)
    assert str(error.value) == f"{rec / 'meta.json'}: width: Input should be less than or equal to 8192 (got 100000)"


# --------------------------------------------------------------------------------------------
# Configuration values that would make the guard blind or take minutes a frame


@pytest.mark.parametrize(
    "toml, key",
    [
        ("[camera]\nmax_depth_m = inf", r"camera\.max_depth_m: Input should be a finite number \(got inf\)"),
        ("[camera]\ncx = nan", r"camera\.cx: Input should be a finite number \(got nan\)"),
        ("[camera]\nfx = inf", r"camera\.fx: Input should be a finite number \(got inf\)"),
        ("[camera]\nfy = -inf", r"camera\.fy: Input should be a finite number"),
        ("[superpixels]\ncount = true", r"superpixels\.count: Input should be a valid integer \(got True\)"),
        ("[superpixels]\ncount = 30.0", r"superpixels\.count: Input should be a valid integer \(got 30\.0\)"),
        ("[roi]\nradius_m = true", r"roi\.radius_m: Input should be a valid number \(got True\)"),
        ('[roi]\nradius_m = "0.4"', r"roi\.radius_m: Input should be a valid number \(got '0\.4'\)"),
        ("[collision]\nconservative = 1", r"collision\.conservative: Input should be a valid boolean \(got 1\)"),
        ("[camera]\nmax_depth_m = 10.5", r"camera\.max_depth_m: Input should be less than or equal to 10"),
        ("[roi]\nradius_m = 50", r"roi\.radius_m: Input should be less than or equal to 2"),
        (
            "[obstacles]\nobstacle_radius_m = 2.5",
            r"obstacles\.obstacle_radius_m: Input should be less than or equal to 2",
        ),
        ("[superpixels]\ncount = 100000", r"superpixels\.count: Input should be less than or equal to 1000"),
        (
            "[superpixels]\nmax_iterations = 1000",
            r"superpixels\.max_iterations: Input should be less than or equal to 100",
        ),
        (
            "[superpixels]\ncount = 200\nmax_iterations = 10",
            r"superpixels: count x max_iterations \(200 x 10\) must be at most 1000",
        ),
        ("[skeleton]\nspacing_m = 1e-9", r"skeleton\.spacing_m: Input should be greater than or equal to 0\.005"),
        ("[avoidance]\nrestore_gain = 1e9", r"avoidance\.restore_gain: Input should be less than or equal to 100"),
        (
            "[watchdog]\nmax_joint_state_age_s = inf",
            r"watchdog\.max_joint_state_age_s: Input should be a finite number",
        ),
    ],
)
def test_a_value_outside_its_physical_range_is_refused_naming_the_key(tmp_path, toml, key):
    (tmp_path / "guard.toml").write_text(toml + "\n")
    with pytest.raises(ConfigError, match=rf"config file '.*guard\.toml': {key}"):
        load_config(tmp_path / "guard.toml")


def test_a_ten_metre_depth_and_two_metre_radii_are_accepted():
    config = config_from_dict(
        {"camera": {"max_depth_m": 10}, "roi": {"radius_m": 2}, "superpixels": {"count": 1000, "max_iterations": 1}}
    )
    assert (config.camera.max_depth_m, config.roi.radius_m, config.superpixels.count) == (10.0, 2.0, 1000)


# --------------------------------------------------------------------------------------------
# calibrate and config --dump


def write_pairs(path: Path, base: np.ndarray, camera: np.ndarray) -> Path:
    path.write_text(HEADER_LINE + "".join(",".join(f"{v:.6f}" for v in (*b, *c)) + "\n" for b, c in zip(base, camera)))
    return path


def reach_pairs(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    base = rng.uniform(-1.0, 1.0, (n, 3))
    camera = base @ T_CAMERA_BASE[:3, :3].T + T_CAMERA_BASE[:3, 3] + rng.normal(0.0, 0.002, (n, 3))
    return base, camera


def test_calibrate_refuses_absurd_coordinates_naming_row_and_column(tmp_path):
    base, camera = reach_pairs(6)
    camera[3, 1] = 1e30
    with pytest.raises(CalibrationError, match=r"points_camera row 3, column y: 1e\+30 is beyond ±100 m"):
        calibrate(base, camera)
    path = write_pairs(tmp_path / "pairs.csv", base, camera)
    one_line_error(
        run("calibrate", str(path), "-o", str(tmp_path / "c.json")),
        "pairs.csv line 5, column y_camera",
        "beyond ±100 m",
    )
    assert not (tmp_path / "c.json").exists()


def test_calibrate_on_many_pairs_prints_a_bounded_summary(tmp_path):
    base, camera = reach_pairs(5000)
    camera[1234] += 0.05  # the worst pair is shown
    result = run("calibrate", str(write_pairs(tmp_path / "pairs.csv", base, camera)), "-o", str(tmp_path / "c.json"))
    assert result.returncode == 0, result.stderr
    rows = [line for line in result.stdout.splitlines() if line.startswith("│")]
    assert len(rows) == 20 and any(row.split("│")[1].strip() == "1234" for row in rows)
    assert "5000 pairs (4980 not shown): median residual" in result.stdout
    assert len(result.stdout.splitlines()) < 40
    assert len(json.loads((tmp_path / "c.json").read_text())["residuals_m"]) == 5000


@pytest.mark.parametrize("name", ['my "robot"', "back\\slash", "tab\there", "new\nline", "del\x7f", "ünïcode ☃"])
def test_config_dump_is_valid_toml_for_any_name(name):
    config = config_from_dict({"robot": {"name": name}})
    assert config_from_dict(tomllib.loads(dump_config(config))) == config


def test_config_dump_on_the_command_line_escapes_a_quote(tmp_path):
    (tmp_path / "guard.toml").write_text("[robot]\nname = 'baxter \"left\"'\n")
    result = run("config", "--config", str(tmp_path / "guard.toml"), "--dump")
    assert result.returncode == 0, result.stderr
    assert tomllib.loads(result.stdout)["robot"]["name"] == 'baxter "left"'


# --------------------------------------------------------------------------------------------
# T_camera_base given to Guard


def test_a_fortran_ordered_transform_is_accepted(test_robot):
    fortran = np.asfortranarray(T_CAMERA_BASE)
    assert not fortran.flags.c_contiguous
    guard = Guard(GuardConfig(), test_robot, T_camera_base=fortran)
    np.testing.assert_array_equal(guard.T_camera_base, T_CAMERA_BASE)
    fortran[0, 3] += 1.0  # the guard keeps its own copy
    np.testing.assert_array_equal(guard.T_camera_base, T_CAMERA_BASE)
    assert guard.step(np.zeros((480, 640), np.uint16), np.zeros(6), 0.0).valid_points == 0


def test_a_reflection_is_named_by_its_determinant(test_robot):
    reflected = T_CAMERA_BASE @ np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match=r"T_camera_base: the rotation block is a reflection, det\(R\) = -1 "):
        Guard(GuardConfig(), test_robot, T_camera_base=reflected)
