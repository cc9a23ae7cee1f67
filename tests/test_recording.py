"""The recording format (docs/formats.md): exact round trips, atomic writing, and errors naming the
file and line for every kind of damage."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from baxter_guard.camera import invert_transform
from baxter_guard.config import CameraConfig, GuardConfig
from baxter_guard.io.outputs import MANIFEST_FILE
from baxter_guard.io.recording import FORMAT, Recording, RecordingError, RecordingMeta, RecordingWriter
from baxter_guard.result import ARMS
from baxter_guard.testing.analytic import ARM_LEFT, ARM_RIGHT, true_arm_distance
from scenes import T_CAMERA_BASE, joints, rendered

GAPS = (0.15, 0.12, 0.09, 0.06)


# --------------------------------------------------------------------------------------------
# Recordings of the analytic scenes (also used by test_replay.py)


def scene_meta(robot, camera: CameraConfig, joint_names: list[str] | None = None) -> RecordingMeta:
    return RecordingMeta(
        width=camera.width,
        height=camera.height,
        fx=camera.fx,
        fy=camera.fy,
        cx=camera.cx,
        cy=camera.cy,
        depth_unit_m=camera.depth_unit_m,
        T_camera_base=T_CAMERA_BASE,
        joint_names=joint_names or list(robot.joint_names),
        robot="test_dual_arm",
    )


def _truth_arms(scene) -> dict:
    T_base_camera = invert_transform(T_CAMERA_BASE)
    arms = {}
    for name, arm in zip(ARMS, (ARM_LEFT, ARM_RIGHT)):
        d, p_obstacle, p_robot = true_arm_distance(scene, arm)
        if not np.isfinite(d):
            arms[name] = {"distance": None, "p_robot": None, "p_obstacle": None}
            continue
        arms[name] = {
            "distance": d,
            "p_robot": (T_base_camera[:3, :3] @ p_robot + T_base_camera[:3, 3]).tolist(),
            "p_obstacle": (T_base_camera[:3, :3] @ p_obstacle + T_base_camera[:3, 3]).tolist(),
        }
    return arms


def scene_frames(robot, gaps=GAPS) -> list[dict]:
    """The hand approaching the left upper arm, one frame per gap: RecordingWriter.add arguments."""
    camera = GuardConfig().camera
    frames = []
    for i, gap in enumerate(gaps):
        scene, _, image = rendered(robot, camera, gap_m=gap)
        frames.append(
            {
                "t": i / 30,
                "depth": image.depth,
                "joints": joints(robot),
                "truth_labels": image.kind,
                "truth_arms": _truth_arms(scene),
            }
        )
    return frames


def write_scene_recording(directory: Path, robot, frames: list[dict], joint_names: list[str] | None = None) -> Path:
    """`frames` (scene_frames) as a recording; joints stored in `joint_names` order if given."""
    meta = scene_meta(robot, GuardConfig().camera, joint_names)
    order = [list(robot.joint_names).index(name) for name in meta.joint_names]
    with RecordingWriter(directory, meta) as writer:
        for frame in frames:
            writer.add(**{**frame, "joints": frame["joints"][order]})
    return directory


# --------------------------------------------------------------------------------------------
# Small synthetic recordings for the format itself

JOINT_NAMES = ["a", "b", "c"]
W, H = 64, 48


def small_meta() -> RecordingMeta:
    return RecordingMeta(
        width=W,
        height=H,
        fx=50.0,
        fy=51.0,
        cx=31.5,
        cy=23.5,
        depth_unit_m=0.001,
        T_camera_base=T_CAMERA_BASE,
        joint_names=JOINT_NAMES,
        robot="test_dual_arm",
    )


def small_frames(n: int = 3) -> list[dict]:
    rng = np.random.default_rng(7)
    frames = []
    for i in range(n):
        depth = rng.integers(0, 65536, (H, W), dtype=np.uint16)
        depth[0, :4] = [0, 32767, 32768, 65535]
        arms = {
            "left": {"distance": 0.1 + i / 7, "p_robot": [0.1, 0.2 / 3, i / 9], "p_obstacle": [1.0, -2.0, 1 / 3]},
            "right": {"distance": None, "p_robot": None, "p_obstacle": None},
        }
        frames.append(
            {
                "t": i / 30,
                "depth": depth,
                "joints": rng.normal(size=3),
                "truth_labels": rng.integers(0, 5, (H, W), dtype=np.uint8),
                "truth_arms": arms,
            }
        )
    return frames


def write_small(directory: Path, frames: list[dict] | None = None) -> Path:
    with RecordingWriter(directory, small_meta()) as writer:
        for frame in frames or small_frames():
            writer.add(**frame)
    return directory


def read_all(directory: Path) -> list:
    return list(Recording.open(directory))


def test_round_trip_is_exact(tmp_path):
    frames = small_frames()
    write_small(tmp_path / "rec", frames)
    recording = Recording.open(tmp_path / "rec")
    assert len(recording) == 3 and recording.has_truth and recording.has_truth_labels
    assert recording.meta.to_json() == small_meta().to_json()
    assert recording.meta.to_json()["format"] == FORMAT
    for i, (written, read) in enumerate(zip(frames, recording)):
        assert read.index == i and read.t == written["t"]
        assert read.depth.dtype == np.uint16 and np.array_equal(read.depth, written["depth"])
        assert read.depth[0, :4].tolist() == [0, 32767, 32768, 65535]
        assert read.joints.dtype == np.float64 and np.array_equal(read.joints, written["joints"])
        assert read.truth_labels.dtype == np.uint8 and np.array_equal(read.truth_labels, written["truth_labels"])
        assert read.truth_arms == written["truth_arms"]
    assert np.array_equal(recording.frame(2).depth, frames[2]["depth"])
    with pytest.raises(IndexError):
        recording.frame(3)


def test_the_files_are_those_of_design_section_4(tmp_path):
    write_small(tmp_path / "rec")
    meta = json.loads((tmp_path / "rec" / "meta.json").read_text())
    assert set(meta) == {
        "format",
        "width",
        "height",
        "fx",
        "fy",
        "cx",
        "cy",
        "depth_unit_m",
        "T_camera_base",
        "joint_names",
        "robot",
    }
    line = json.loads((tmp_path / "rec" / "frames.jsonl").read_text().splitlines()[1])
    assert line["index"] == 1 and line["depth"] == "depth/000001.png" and len(line["joints"]) == 3
    truth = json.loads((tmp_path / "rec" / "truth.jsonl").read_text().splitlines()[1])
    assert set(truth) == {"index", "arms"} and set(truth["arms"]) == {"left", "right"}
    with Image.open(tmp_path / "rec" / "depth" / "000001.png") as image:
        assert image.mode == "I;16"
    with Image.open(tmp_path / "rec" / "truth" / "000001.png") as image:
        assert image.mode == "L"


def test_a_recording_without_truth(tmp_path):
    write_small(tmp_path / "rec", [{k: f[k] for k in ("t", "depth", "joints")} for f in small_frames(2)])
    recording = Recording.open(tmp_path / "rec")
    assert not recording.has_truth and not recording.has_truth_labels
    assert all(f.truth_labels is None and f.truth_arms is None for f in recording)
    assert sorted(p.name for p in (tmp_path / "rec").iterdir()) == [MANIFEST_FILE, "depth", "frames.jsonl", "meta.json"]


def test_camera_config_takes_the_intrinsics_from_meta_and_the_range_from_base():
    camera = small_meta().camera_config(CameraConfig(min_depth_m=0.3, max_depth_m=2.0))
    assert (camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy) == (W, H, 50.0, 51.0, 31.5, 23.5)
    assert (camera.min_depth_m, camera.max_depth_m) == (0.3, 2.0)


def test_joints_for_reorders_and_names_missing_joints():
    meta = small_meta()
    assert meta.joints_for(["c", "a"], np.array([1.0, 2.0, 3.0])).tolist() == [3.0, 1.0]
    with pytest.raises(ValueError, match=r"\['x'\]"):
        meta.joints_for(["a", "x"], np.array([1.0, 2.0, 3.0]))


# --------------------------------------------------------------------------------------------
# Atomic writing


def test_an_exception_inside_the_writer_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError):
        with RecordingWriter(tmp_path / "rec", small_meta()) as writer:
            writer.add(**small_frames(1)[0])
            raise RuntimeError("recording interrupted")
    assert list(tmp_path.iterdir()) == []


def test_the_recording_appears_only_at_close(tmp_path):
    writer = RecordingWriter(tmp_path / "rec", small_meta())
    writer.add(**small_frames(1)[0])
    assert not (tmp_path / "rec").exists()
    assert writer.close() == tmp_path / "rec"
    assert [p.name for p in tmp_path.iterdir()] == ["rec"]
    with pytest.raises(ValueError, match="closed"):
        writer.add(**small_frames(1)[0])


def test_an_empty_recording_is_refused(tmp_path):
    with pytest.raises(ValueError, match="at least one frame"):
        with RecordingWriter(tmp_path / "rec", small_meta()):
            pass
    assert list(tmp_path.iterdir()) == []


def test_overwrite_protection(tmp_path):
    write_small(tmp_path / "rec", small_frames(3))
    before = (tmp_path / "rec" / "frames.jsonl").read_bytes()
    with pytest.raises(FileExistsError, match="rec"):
        RecordingWriter(tmp_path / "rec", small_meta())
    # overwrite=True replaces it at close, and not before: a failure keeps the old one.
    with pytest.raises(RuntimeError):
        with RecordingWriter(tmp_path / "rec", small_meta(), overwrite=True) as writer:
            writer.add(**small_frames(1)[0])
            raise RuntimeError
    assert (tmp_path / "rec" / "frames.jsonl").read_bytes() == before
    writer = RecordingWriter(tmp_path / "rec", small_meta(), overwrite=True)
    writer.add(**small_frames(1)[0])
    writer.close()
    assert len(Recording.open(tmp_path / "rec")) == 1
    assert [p.name for p in tmp_path.iterdir()] == ["rec"]  # no temporary or old directories left


def test_a_directory_that_is_not_a_recording_is_refused_naming_it(tmp_path):
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "thesis.tex").write_text("precious")
    with pytest.raises(FileExistsError, match=f"{tmp_path / 'notes'} exists and is not a recording"):
        RecordingWriter(tmp_path / "notes", small_meta())
    assert (tmp_path / "notes" / "thesis.tex").read_text() == "precious"


@pytest.mark.parametrize(
    "change, message",
    [
        ({"depth": np.zeros((H, W + 1), np.uint16)}, "frame 0: depth must be a (48, 64) uint16"),
        (
            {"depth": np.zeros((H, W), np.float32)},
            "frame 0: depth must be a (48, 64) uint16 array (meta 64x48), got float32",
        ),
        ({"joints": np.zeros(4)}, "frame 0: joints (meta.joint_names order) must be a list of 3 numbers, got 4 values"),
        (
            {"joints": np.array([0.0, np.nan, 0.0])},
            "frame 0: joints (meta.joint_names order)[1] must be a finite number",
        ),
        ({"t": float("inf")}, "frame 0: t must be a finite number"),
        ({"truth_labels": np.full((H, W), 9, np.uint8)}, "truth_labels has code 9"),
        ({"truth_arms": {"left": {}}}, "truth_arms must be an object with keys ['left', 'right']"),
    ],
)
def test_the_writer_names_a_bad_input(tmp_path, change, message):
    with pytest.raises(ValueError) as error:
        with RecordingWriter(tmp_path / "rec", small_meta()) as writer:
            writer.add(**{**small_frames(1)[0], **change})
    assert message in str(error.value)
    assert list(tmp_path.iterdir()) == []


def test_truth_for_some_frames_only_is_refused(tmp_path):
    first, second = small_frames(2)
    with pytest.raises(ValueError, match="frame 1: truth_labels must be given for every frame or for none"):
        with RecordingWriter(tmp_path / "rec", small_meta()) as writer:
            writer.add(**first)
            writer.add(**{**second, "truth_labels": None})


def test_time_must_not_go_back(tmp_path):
    first, second = small_frames(2)
    with pytest.raises(ValueError, match="frame 1: t = 0.0 is before"):
        with RecordingWriter(tmp_path / "rec", small_meta()) as writer:
            writer.add(**{**first, "t": 1.0})
            writer.add(**{**second, "t": 0.0})


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("width", 0, "width must be a positive integer"),
        ("fx", -1.0, "fx must be positive"),
        ("T_camera_base", np.eye(3), "T_camera_base must be a 4x4 matrix"),
        ("T_camera_base", np.diag([1.0, 1.0, 2.0, 1.0]), "T_camera_base is not a rigid transform"),
        ("joint_names", ["a", "a", "b"], "joint_names lists ['a'] more than once"),
        ("robot", "", "robot must be a non-empty string"),
    ],
)
def test_meta_names_a_bad_field(field, value, message):
    fields = {**small_meta().__dict__, field: value}
    with pytest.raises(ValueError) as error:
        RecordingMeta(**fields)
    assert message in str(error.value)


# --------------------------------------------------------------------------------------------
# Damaged recordings: RecordingError naming the file and line


def _edit_line(path: Path, number: int, edit) -> None:
    lines = path.read_text().splitlines()
    lines[number - 1] = edit(lines[number - 1])
    path.write_text("\n".join(lines) + "\n")


def _edit_json_line(path: Path, number: int, edit) -> None:
    _edit_line(path, number, lambda text: json.dumps(edit(json.loads(text))))


def _edit_meta(rec: Path, **changes) -> None:
    meta = json.loads((rec / "meta.json").read_text())
    (rec / "meta.json").write_text(json.dumps({**meta, **changes}))


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _edit_meta_drop(rec: Path, key: str) -> None:
    meta = json.loads((rec / "meta.json").read_text())
    del meta[key]
    (rec / "meta.json").write_text(json.dumps(meta))


def _drop_last_line(path: Path) -> None:
    path.write_text("\n".join(path.read_text().splitlines()[:-1]) + "\n")


DAMAGE = {
    "missing depth PNG": (
        lambda rec: (rec / "depth/000001.png").unlink(),
        ["frames.jsonl line 2", "depth/000001.png is missing"],
    ),
    "truncated depth PNG": (
        lambda rec: _truncate(rec / "depth/000002.png"),
        ["depth/000002.png (frames.jsonl line 3): cannot decode the PNG"],
    ),
    "bad JSON line": (
        lambda rec: _edit_line(rec / "frames.jsonl", 2, lambda text: text[:25]),
        ["frames.jsonl line 2: not valid JSON"],
    ),
    "wrong image size": (
        lambda rec: Image.fromarray(np.zeros((24, 32), np.uint16)).save(rec / "depth/000001.png"),
        ["depth/000001.png (frames.jsonl line 2): image is 32x24, meta.json says 64x48"],
    ),
    "8-bit depth PNG": (
        lambda rec: Image.fromarray(np.zeros((H, W), np.uint8)).save(rec / "depth/000000.png"),
        ["depth/000000.png (frames.jsonl line 1): expected a 16-bit grayscale PNG, got PNG mode L"],
    ),
    "not a PNG": (
        lambda rec: (rec / "depth/000000.png").write_bytes(b"this is not an image"),
        ["depth/000000.png (frames.jsonl line 1): cannot decode the PNG"],
    ),
    "wrong joint count": (
        lambda rec: _edit_json_line(rec / "frames.jsonl", 3, lambda d: {**d, "joints": d["joints"][:2]}),
        ["frames.jsonl line 3: joints (meta.json joint_names order) must be a list of 3 numbers, got 2 values"],
    ),
    "indices out of order": (
        lambda rec: _edit_json_line(rec / "frames.jsonl", 2, lambda d: {**d, "index": 5}),
        ["frames.jsonl line 2: index 5, expected 1"],
    ),
    "time going back": (
        lambda rec: _edit_json_line(rec / "frames.jsonl", 3, lambda d: {**d, "t": -1.0}),
        ["frames.jsonl line 3: t = -1.0 is before"],
    ),
    "depth path outside": (
        lambda rec: _edit_json_line(rec / "frames.jsonl", 1, lambda d: {**d, "depth": "../x.png"}),
        ["frames.jsonl line 1: depth must be a path relative to the recording, got '../x.png'"],
    ),
    "missing key": (
        lambda rec: _edit_json_line(rec / "frames.jsonl", 2, lambda d: {k: v for k, v in d.items() if k != "t"}),
        ["frames.jsonl line 2: missing ['t']"],
    ),
    "bad meta format": (
        lambda rec: _edit_meta(rec, format="baxter-guard-recording/2"),
        ["meta.json: format is 'baxter-guard-recording/2', expected 'baxter-guard-recording/1'"],
    ),
    "meta not rigid": (
        lambda rec: _edit_meta(rec, T_camera_base=(2 * np.eye(4)).tolist()),
        ["meta.json: T_camera_base is not a rigid transform"],
    ),
    "meta field missing": (lambda rec: _edit_meta_drop(rec, "fy"), ["meta.json: missing ['fy']"]),
    "meta not JSON": (lambda rec: (rec / "meta.json").write_text("{"), ["meta.json: not valid JSON"]),
    "missing meta.json": (lambda rec: (rec / "meta.json").unlink(), ["meta.json: missing"]),
    "missing frames.jsonl": (lambda rec: (rec / "frames.jsonl").unlink(), ["frames.jsonl: missing"]),
    "truth line missing": (
        lambda rec: _drop_last_line(rec / "truth.jsonl"),
        ["truth.jsonl: 2 lines for the 3 frames of frames.jsonl"],
    ),
    "truth index wrong": (
        lambda rec: _edit_json_line(rec / "truth.jsonl", 2, lambda d: {**d, "index": 0}),
        ["truth.jsonl line 2: index 0, expected 1"],
    ),
    "truth arms bad": (
        lambda rec: _edit_json_line(rec / "truth.jsonl", 3, lambda d: {**d, "arms": {"left": None, "right": None}}),
        ["truth.jsonl line 3: arms.left must be an object"],
    ),
    "truth label PNG missing": (
        lambda rec: (rec / "truth/000002.png").unlink(),
        ["truth/000002.png (frame 2, frames.jsonl line 3): missing"],
    ),
    "truth label PNG truncated": (
        lambda rec: _truncate(rec / "truth/000001.png"),
        ["truth/000001.png (frame 1): cannot decode the PNG"],
    ),
}


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    return write_small(tmp_path_factory.mktemp("pristine") / "rec")


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_damage_is_reported_naming_the_file_and_line(tmp_path, pristine, damage):
    rec = tmp_path / "rec"
    shutil.copytree(pristine, rec)
    corrupt, messages = DAMAGE[damage]
    corrupt(rec)
    with pytest.raises(RecordingError) as error:
        read_all(rec)
    for message in messages:
        assert message in str(error.value)
    assert str(rec) in str(error.value)


def test_not_a_directory(tmp_path):
    with pytest.raises(RecordingError, match="not a recording directory"):
        Recording.open(tmp_path / "nowhere")
