"""The skeleton (eq. 3, 5): spacing, tagging of arms and movable links, definition file checks."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.camera import default_T_camera_base
from baxter_guard.kinematics import SkeletonModel
from baxter_guard.sim.poses import baxter_ready
from baxter_guard.skeleton import SkeletonError, load_skeleton_spec
from conftest import URDF_DIR


def _steps(frame):
    same = frame.point_segment[1:] == frame.point_segment[:-1]
    return np.linalg.norm(np.diff(frame.points_camera, axis=0), axis=1)[same]


@pytest.mark.parametrize("spacing", [0.05, 0.02, 0.11])
def test_baxter_points_are_within_spacing_and_on_their_segments(baxter, spacing):
    model = SkeletonModel(baxter.kinematics, baxter.skeleton.spec, spacing)
    frame = model.compute(baxter_ready(baxter.joint_names), default_T_camera_base())
    steps = _steps(frame)
    assert steps.max() <= spacing + 1e-12
    # Equal division (eq. 5): all steps on one segment are equal.
    for s in range(len(frame.segment_names)):
        on = frame.points_camera[frame.point_segment == s]
        if len(on) > 2:
            d = np.linalg.norm(np.diff(on, axis=0), axis=1)
            assert np.ptp(d) < 1e-12
    a = frame.segment_start_camera[frame.point_segment]
    b = frame.segment_end_camera[frame.point_segment]
    x = frame.points_camera
    on_segment = np.linalg.norm(x - a, axis=1) + np.linalg.norm(b - x, axis=1) - np.linalg.norm(b - a, axis=1)
    assert np.abs(on_segment).max() < 1e-12


def test_baxter_segments_are_tagged_by_arm_and_movable_link(baxter):
    frame = baxter.skeleton.compute(baxter_ready(baxter.joint_names), np.eye(4))
    names = frame.segment_names
    by_name = {n: i for i, n in enumerate(names)}
    elbow = by_name["left_arm: left_upper_elbow -> left_lower_elbow"]
    assert frame.segment_arm[elbow] == 1 and frame.segment_movable[elbow]
    mount = by_name["right_arm: right_arm_mount -> right_upper_shoulder"]
    assert frame.segment_arm[mount] == 2 and not frame.segment_movable[mount]
    assert not frame.segment_movable[frame.segment_arm == 0].any()
    # Every movable segment moves with its arm's joints, and only with them.
    q = baxter_ready(baxter.joint_names)
    q2 = q.copy()
    q2[baxter.joint_names.index("left_s0")] += 0.3
    moved = (
        np.linalg.norm(baxter.skeleton.compute(q2, np.eye(4)).segment_end_camera - frame.segment_end_camera, axis=1)
        > 1e-9
    )
    left_movable = (frame.segment_arm == 1) & frame.segment_movable
    assert np.array_equal(moved, left_movable)
    # End-effectors are the gripper frames (eq. 11).
    T = baxter.kinematics.frame_pose("left_gripper", q)
    np.testing.assert_allclose(frame.end_effectors_camera[0], T[:3, 3], atol=1e-12)


def test_camera_frame_is_T_camera_base_applied(baxter):
    q = baxter_ready(baxter.joint_names)
    T = default_T_camera_base()
    base = baxter.skeleton.compute(q, np.eye(4))  # the camera frame on the base frame
    camera = baxter.skeleton.compute(q, T)
    np.testing.assert_allclose(camera.points_camera, base.points_camera @ T[:3, :3].T + T[:3, 3], atol=1e-12)
    # The default camera sees the whole robot in front of it.
    assert (camera.points_camera[:, 2] > 1.0).all()


def test_test_robot_point_count_is_exact(test_robot):
    frame = test_robot.skeleton.compute(np.zeros(6), np.eye(4))
    # Segment lengths 0.5 | 0.2 0.3 0.3 0.2 | 0.3 0.3 0.2 m at 5 cm, plus each chain's end point.
    assert len(frame.points_camera) == (10 + 1) + (4 + 6 + 6 + 4 + 1) + (6 + 6 + 4 + 1)
    assert frame.segment_movable.tolist() == [False, False, True, True, True, True, True, True]


def test_refuses_bad_spacing(test_robot):
    with pytest.raises(ValueError, match="spacing"):
        SkeletonModel(test_robot.kinematics, test_robot.skeleton.spec, 0.0)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda t: t.replace("left_link2", "left_elbow"), "no link frame 'left_elbow'"),
        (lambda t: t.replace("movable_from: 1", "movable_from: 9"), "movable_from 9 but only 4 segments"),
        (lambda t: t.replace("arm: left", "arm: middle"), "chains.1.arm"),
        (lambda t: t + "colour: red\n", "colour: unknown key"),
        (lambda t: t.replace("    points: [base, torso]", "    points: [base]"), "chains.0.points"),
        (lambda t: t.replace("    movable_from: 0\n", ""), "no chain of the right arm has movable links"),
        (lambda t: t.replace("left: left_tool", "left: [oops"), "not valid YAML"),
        (lambda t: t + "end_effector_approach: {left: [0, 0, 0], right: [0, 0, 1]}\n", "finite non-zero vector"),
    ],
)
def test_skeleton_definition_errors_name_the_entry(test_robot, tmp_path, edit, message):
    path = tmp_path / "bad_skeleton.yaml"
    path.write_text(edit((URDF_DIR / "test_dual_arm_skeleton.yaml").read_text()))
    with pytest.raises((SkeletonError, ValueError), match=message) as error:
        SkeletonModel(test_robot.kinematics, load_skeleton_spec(path))
    if isinstance(error.value, SkeletonError):
        assert "bad_skeleton.yaml" in str(error.value)


def test_undeclared_approach_axes_are_zero(test_robot):
    s = test_robot.skeleton.core.compute(test_robot.kinematics.core, np.zeros(len(test_robot.joint_names)), np.eye(4))
    assert not s.end_effector_axes_camera.any()


def test_end_effector_axes_are_the_gripper_frames_z_in_the_camera_frame(baxter):
    q = baxter_ready(baxter.joint_names)
    q[baxter.joint_names.index("right_w1")] += 0.4
    T_camera_base = default_T_camera_base()
    s = baxter.skeleton.core.compute(baxter.kinematics.core, q, T_camera_base)
    for row, frame in enumerate(("left_gripper", "right_gripper")):
        T_base_gripper = baxter.kinematics.frame_pose(frame, q)
        np.testing.assert_allclose(
            s.end_effector_axes_camera[row], T_camera_base[:3, :3] @ T_base_gripper[:3, 2], atol=1e-12
        )


def test_segment_start_frames_follow_the_segments(baxter, test_robot):
    for robot in (baxter, test_robot):
        names = robot.skeleton.segment_names
        starts = robot.skeleton.segment_start_frames
        assert len(starts) == len(names)
        assert all(name.split(": ", 1)[1].startswith(f"{start} -> ") for name, start in zip(names, starts))
