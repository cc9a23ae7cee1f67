"""Figures people would rather look at than read: segmentation overlays (the paper's Fig. 8, 11,
13) and distance over time against the truth. Written atomically as PNG with matplotlib (Agg)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from baxter_guard.result import ARMS, LABEL_OBJECT, LABEL_OBSTACLE, LABEL_OTHER, LABEL_ROBOT

# RGB per label code; LABEL_NONE shows the depth image underneath.
LABEL_COLOURS = {
    LABEL_ROBOT: (0.10, 0.75, 0.25),
    LABEL_OBSTACLE: (0.90, 0.15, 0.15),
    LABEL_OBJECT: (0.15, 0.35, 0.95),
    LABEL_OTHER: (0.95, 0.80, 0.20),
}
LABEL_NAMES = {LABEL_ROBOT: "robot", LABEL_OBSTACLE: "obstacle", LABEL_OBJECT: "object", LABEL_OTHER: "other ROI"}


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.png")
    fig.savefig(tmp, dpi=100, bbox_inches="tight")
    tmp.replace(path)
    return path


def overlay(depth: np.ndarray, labels: np.ndarray, alpha: float = 0.6) -> np.ndarray:
    """RGB image: the depth in grey (near is light), labelled pixels tinted by their label."""
    valid = depth > 0
    grey = np.zeros(depth.shape)
    if valid.any():
        lo, hi = np.percentile(depth[valid], [1, 99])
        grey[valid] = 1.0 - np.clip((depth[valid] - lo) / max(hi - lo, 1), 0, 1) * 0.8
    rgb = np.repeat(grey[..., None], 3, axis=2)
    for code, colour in LABEL_COLOURS.items():
        mask = labels == code
        rgb[mask] = (1 - alpha) * rgb[mask] + alpha * np.array(colour)
    return rgb


def segmentation_figure(
    path: Path, depth: np.ndarray, truth_labels: np.ndarray | None, labels_by_method: dict[str, np.ndarray], title: str
) -> Path:
    """One panel per method (plus the truth when known) of the same frame."""
    plt = pyplot()
    panels = ([("truth", truth_labels)] if truth_labels is not None else []) + list(labels_by_method.items())
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6), squeeze=False)
    for ax, (name, labels) in zip(axes[0], panels):
        ax.imshow(overlay(depth, labels))
        ax.set_title(name, fontsize=10)
        ax.axis("off")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in LABEL_COLOURS.values()]
    fig.legend(handles, list(LABEL_NAMES.values()), loc="lower center", ncol=4, fontsize=9, frameon=False)
    fig.suptitle(title, fontsize=11)
    fig.subplots_adjust(bottom=0.1)
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)


def distance_figure(
    path: Path,
    t: np.ndarray,
    truth: dict[str, list],
    reported: dict[str, dict[str, list]],
    obstacle_radius_m: float,
    start_distance_m: float,
    critical_distance_m: float,
    title: str,
) -> Path:
    """Per arm: the true distance and each method's reported (filtered) distance over time, with
    d_obs (detection range), d_o (avoidance starts) and d_c (critical). None is drawn as a gap."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
    as_array = lambda values: np.array([np.nan if v is None else v for v in values], dtype=float)  # noqa: E731
    for ax, arm in zip(axes, ARMS):
        ax.plot(t, as_array(truth[arm]), color="black", lw=2.2, label="truth")
        for method, series in reported.items():
            ax.plot(t, as_array(series[arm]), lw=1.3, label=method)
        for value, style, name in (
            (obstacle_radius_m, ":", "d_obs"),
            (start_distance_m, "--", "d_o"),
            (critical_distance_m, "-.", "d_c"),
        ):
            ax.axhline(value, color="0.5", ls=style, lw=0.9)
            ax.text(t[-1] if len(t) else 0, value, f" {name}", va="center", fontsize=8, color="0.4")
        ax.set_title(f"{arm} arm", fontsize=10)
        ax.set_xlabel("t (s)")
        ax.set_ylim(0, max(0.5, obstacle_radius_m * 1.6))
    axes[0].set_ylabel("distance to the arm (m)")
    axes[0].legend(fontsize=8, loc="upper left")
    fig.suptitle(title, fontsize=11)
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)


def summary_figure(path: Path, methods: dict[str, dict]) -> Path:
    """Horizontal bars of detection accuracy and robot IoU per method, one row per method in table
    order (the Table 1 analogue at a glance; ablation rows of the guard method in grey)."""
    plt = pyplot()
    names = list(methods)
    fig, axes = plt.subplots(1, 2, figsize=(10, 0.9 + 0.32 * len(names)), sharey=True)
    palette = ["tab:green", "tab:olive", "tab:orange", "tab:red", "tab:purple", "tab:brown"]
    colours = ["0.6" if n.startswith("guard-") else palette[i % len(palette)] for i, n in enumerate(names)]
    rows = list(range(len(names)))[::-1]  # the first method on top
    for ax, key, label in (
        (axes[0], "detection_accuracy", "detection accuracy"),
        (axes[1], "robot_iou", "robot IoU in the ROI"),
    ):
        values = [methods[n][key] or 0.0 for n in names]
        bars = ax.barh(rows, values, color=colours)
        ax.bar_label(bars, labels=[f"{v:.1%}" for v in values], fontsize=8, padding=2)
        ax.set_xlim(0, 1.15)
        ax.set_title(label, fontsize=10)
    axes[0].set_yticks(rows, names, fontsize=8)
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)
