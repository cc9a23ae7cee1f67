"""KDL forward kinematics through the bindings (eq. 2) against Pinocchio, and input checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

FRAMES_PER_ARM = [
    "upper_shoulder",
    "lower_shoulder",
    "upper_elbow",
    "lower_elbow",
    "upper_forearm",
    "lower_forearm",
    "wrist",
    "hand_link",
    "gripper",
]


def _random_configurations(robot, n: int, seed: int) -> np.ndarray:
    lo, hi = robot.kinematics.joint_lower, robot.kinematics.joint_upper
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)), "Baxter's joints are all limited"
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, len(lo)))


def test_kdl_matches_pinocchio_on_200_random_configurations(baxter):
    frames = [f"{arm}_{name}" for arm in ("left", "right") for name in FRAMES_PER_ARM] + ["head", "screen"]
    indices = [baxter.kinematics.core.frame_index(f) for f in frames]
    worst_position, worst_rotation = 0.0, 0.0
    for q in _random_configurations(baxter, 200, seed=7):
        poses_kdl = baxter.kinematics.forward_kinematics(q)
        q_pin = baxter.pinocchio.q_from(baxter.joint_names, q)
        for frame, index in zip(frames, indices):
            T_kdl = poses_kdl[index]
            T_pin = baxter.pinocchio.frame_pose(frame, q_pin)
            worst_position = max(worst_position, float(np.linalg.norm(T_kdl[:3, 3] - T_pin[:3, 3])))
            # Rotation angle of R_kdl^T R_pin from its rotation vector (arccos of the trace loses
            # half the digits near the identity).
            angle = Rotation.from_matrix(T_kdl[:3, :3].T @ T_pin[:3, :3]).magnitude()
            worst_rotation = max(worst_rotation, float(angle))
    assert worst_position < 1e-9
    assert worst_rotation < 1e-9


def test_joint_order_is_the_urdf_order(baxter):
    assert baxter.joint_names[:3] == ["head_pan", "left_s0", "left_s1"]
    assert len(baxter.joint_names) == 19
    assert baxter.joint_names == baxter.pinocchio.joint_names


def test_joint_vector_and_reorder(baxter):
    q = baxter.kinematics.joint_vector({"left_e1": 1.2, "right_w2": -0.5})
    assert q[baxter.joint_names.index("left_e1")] == 1.2
    assert q[baxter.joint_names.index("right_w2")] == -0.5
    assert np.count_nonzero(q) == 2
    names = list(reversed(baxter.joint_names))
    values = np.arange(19.0)
    reordered = baxter.kinematics.reorder(names, values)
    assert reordered[baxter.joint_names.index(names[0])] == 0.0
    assert reordered[baxter.joint_names.index(names[-1])] == 18.0


def test_reorder_refuses_unknown_missing_and_repeated_names(baxter):
    names = list(baxter.joint_names)
    with pytest.raises(ValueError, match="no movable joint 'left_elbow'"):
        baxter.kinematics.reorder(names[:-1] + ["left_elbow"], np.zeros(19))
    with pytest.raises(ValueError, match="lack"):
        baxter.kinematics.reorder(names[:-1], np.zeros(18))
    with pytest.raises(ValueError, match="named twice"):
        baxter.kinematics.reorder(names[:-1] + [names[0]], np.zeros(19))
    with pytest.raises(ValueError, match="positions of shape"):
        baxter.kinematics.reorder(names, np.zeros(18))


@pytest.mark.parametrize(
    "q, message",
    [
        (np.zeros(18), r"expected \(19,\) float64, got \(18,\) float64"),
        (np.zeros(19, dtype=np.float32), r"got \(19,\) float32"),
        (np.zeros((19, 1)), r"got \(19, 1\) float64"),
        (np.zeros(38)[::2], "C-contiguous"),
        ([0.0] * 19, "expected a numpy array"),
    ],
)
def test_forward_kinematics_refuses_bad_joint_arrays(baxter, q, message):
    with pytest.raises(ValueError, match=message):
        baxter.kinematics.core.forward_kinematics(q)


def test_forward_kinematics_refuses_nan(baxter):
    q = np.zeros(19)
    q[baxter.joint_names.index("left_s1")] = np.nan
    with pytest.raises(ValueError, match="'left_s1' is nan"):
        baxter.kinematics.forward_kinematics(q)


def test_bad_urdf_files_are_named(tmp_path):
    from baxter_guard.kinematics import Kinematics

    with pytest.raises(ValueError, match="cannot read URDF file '/nonexistent.urdf'"):
        Kinematics("/nonexistent.urdf")
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='r'><link name='a'/><joint")
    with pytest.raises(ValueError, match="broken.urdf"):
        Kinematics(broken)
