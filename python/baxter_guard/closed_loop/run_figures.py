"""Figures of a closed-loop run (paper Fig. 16-19): for each arm an obstacle goes for, distance
over time with d_o and d_c and the arm's joints; the end-effector errors; and an animation of the
depth with labels, the sphere model and each arm's collision pair."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from baxter_guard.camera import project
from baxter_guard.config import CameraConfig, GuardConfig
from baxter_guard.evaluation.figures import overlay, pyplot, save_figure
from baxter_guard.result import ARMS

from .simulation import LoopRun


def _series(run: LoopRun, field: str, arm: str) -> np.ndarray:
    return np.array([np.nan if getattr(s, field)[arm] is None else getattr(s, field)[arm] for s in run.steps])


def loop_figure(path: Path, run: LoopRun, config: GuardConfig) -> Path:
    """Per arm an obstacle goes for: its distances (true, visible truth, perceived) with d_o and
    d_c, and its joints' deviation from the start; then both end-effector errors."""
    plt = pyplot()
    t = np.array([s.t for s in run.steps])
    arms = run.scenario.arms
    fig, axes = plt.subplots(2 * len(arms) + 1, 1, figsize=(9, 2.8 * (2 * len(arms) + 1) + 0.1), sharex=True)
    q = np.array([s.q for s in run.steps])
    for row, arm in enumerate(arms):
        ax = axes[2 * row]
        ax.plot(t, _series(run, "true_distance", arm), color="black", lw=2, label="true (whole obstacles to arm mesh)")
        ax.plot(
            t, _series(run, "visible_truth", arm), color="0.5", lw=1, ls="--", label="true (visible obstacle points)"
        )
        ax.plot(t, _series(run, "reported", arm), color="tab:red", lw=1.4, label=f"perceived ({run.scenario.method})")
        for value, style, name in (
            (config.avoidance.start_distance_m, "--", "d_o"),
            (config.avoidance.critical_distance_m, "-.", "d_c"),
        ):
            ax.axhline(value, color="tab:blue", ls=style, lw=0.9)
            ax.text(t[-1], value, f" {name}", va="center", fontsize=8, color="tab:blue")
        ax.set_ylim(0, 0.6)
        ax.set_ylabel(f"{arm} arm distance (m)")
        ax.legend(fontsize=8, loc="upper right")
        joints_ax = axes[2 * row + 1]
        for i, name in enumerate(run.joint_names):
            if name.startswith(f"{arm}_"):
                joints_ax.plot(t, q[:, i] - run.q_start[i], lw=1.2, label=name)
        joints_ax.set_ylabel("joint − start (rad)")
        joints_ax.legend(fontsize=7, ncol=4, loc="upper right")
    ee_ax = axes[-1]
    for arm in ARMS:
        ee_ax.plot(t, 1000 * _series(run, "ee_error", arm), lw=1.2, label=f"{arm} end-effector")
    ee_ax.set_ylabel("task error (mm)")
    ee_ax.set_xlabel("t (s)")
    ee_ax.legend(fontsize=8)
    fig.suptitle(f"{run.scenario.name}: {run.scenario.description}", fontsize=10)
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)


def _frame_image(depth: np.ndarray, result, camera: CameraConfig, scale: float) -> Image.Image:
    image = Image.fromarray((overlay(depth, result.labels) * 255).astype(np.uint8))
    image = image.resize((int(camera.width * scale), int(camera.height * scale)), Image.BILINEAR)
    draw = ImageDraw.Draw(image)
    centres = result.sphere_centres_camera
    pixels = project(centres, camera) * scale
    radii_px = result.sphere_radii * camera.fx * scale / np.maximum(centres[:, 2], 1e-6)
    for (u, v), r in zip(pixels, radii_px):  # the sphere model (eq. 10)
        if r > 0.5:
            draw.ellipse([u - r, v - r, u + r, v + r], outline=(255, 255, 255))
    for arm in ARMS:  # the collision pair (§3.5, eq. 13)
        a = result.arms[arm]
        if a.distance is None:
            continue
        (u0, v0), (u1, v1) = project(np.array([a.p_robot_camera, a.p_obstacle_camera]), camera) * scale
        draw.line([u0, v0, u1, v1], fill=(255, 0, 255), width=2)
        draw.text((u1 + 4, v1 - 10), f"{a.distance:.2f} m", fill=(255, 255, 255))
    return image


def animation(path: Path, run: LoopRun, camera: CameraConfig, frame_ms: float, scale: float = 0.5) -> Path:
    """An animated GIF of the kept frames."""
    images = [_frame_image(depth, result, camera, scale) for depth, result in run.frames]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.gif")
    images[0].save(tmp, save_all=True, append_images=images[1:], duration=int(frame_ms), loop=0, optimize=True)
    tmp.replace(path)
    return path
