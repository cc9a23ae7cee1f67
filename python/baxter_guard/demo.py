"""The embedded demo. For now it shows the foundation: Baxter's skeleton from KDL forward
kinematics, placed in the simulated Kinect's image, with Pinocchio cross-checking the FK."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .atomic import write_json_atomic, write_text_atomic
from .camera import default_T_camera_base, project
from .config import GuardConfig, dump_config
from .poses import baxter_ready
from .robot import load_robot


def run_skeleton_demo(config: GuardConfig, out_dir: Path) -> dict:
    """Compute the skeleton at the ready pose, check KDL against Pinocchio, and write
    summary.json, config.toml and skeleton.png into `out_dir`. Returns the summary."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robot = load_robot(config.robot, config.skeleton.spacing_m)
    q = baxter_ready(robot.joint_names)
    T_camera_base = default_T_camera_base()
    skeleton = robot.skeleton.compute(q, T_camera_base)

    q_pin = robot.pinocchio.q_from(robot.joint_names, q)
    fk_error = max(
        float(np.abs(robot.kinematics.frame_pose(f, q) - robot.pinocchio.frame_pose(f, q_pin)).max())
        for f in ("left_gripper", "right_gripper", "left_lower_elbow", "right_lower_elbow")
    )

    pixels = project(skeleton.points_camera, config.camera)
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    colours = np.array(["0.3", "tab:blue", "tab:red"])[skeleton.point_arm]
    ax.scatter(pixels[:, 0], pixels[:, 1], c=colours, s=np.where(skeleton.point_movable, 14, 6))
    ee = project(skeleton.end_effectors_camera, config.camera)
    ax.scatter(ee[:, 0], ee[:, 1], marker="x", s=80, c=["tab:blue", "tab:red"], label="end-effectors (eq. 11)")
    ax.set_xlim(0, config.camera.width)
    ax.set_ylim(config.camera.height, 0)
    ax.set_aspect("equal")
    ax.set_title(f"Baxter skeleton in the Kinect image: {len(pixels)} points x_k (eq. 5)")
    ax.legend(loc="lower right", fontsize=8)
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = out_dir / ".skeleton.png.tmp.png"
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(out_dir / "skeleton.png")

    summary = {
        "robot": robot.name,
        "urdf": str(robot.urdf_path),
        "joints": len(robot.joint_names),
        "skeleton_segments": len(skeleton.segment_names),
        "skeleton_points": int(len(skeleton.points_camera)),
        "movable_points": {"left": int(((skeleton.point_arm == 1) & skeleton.point_movable).sum()),
                           "right": int(((skeleton.point_arm == 2) & skeleton.point_movable).sum())},
        "kdl_vs_pinocchio_max_abs_error": fk_error,
        "T_camera_base": T_camera_base.tolist(),
    }
    write_json_atomic(out_dir / "summary.json", summary)
    write_text_atomic(out_dir / "config.toml", dump_config(config))
    return summary
