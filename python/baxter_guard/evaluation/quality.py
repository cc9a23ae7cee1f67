"""How quality is measured (docs/metrics.md): detection accuracy over (frame, arm) pairs, false
alarms, robot-mask IoU inside the ROI, unnecessary avoidance, distance error. Pure functions of the reported and
the true values, so that they can be tested on hand-made numbers."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from baxter_guard.result import LABEL_NONE, LABEL_ROBOT


def detection_correct(reported: float | None, truth: float | None, obstacle_radius_m: float) -> bool:
    """(docs/metrics.md) Where the true distance d* < d_obs: correct iff |d − d*| ≤ max(2 cm, 0.1·d*).
    Elsewhere (d* ≥ d_obs, or no obstacle visible): correct iff nothing nearer than d_obs − 2 cm
    is reported."""
    if truth is not None and truth < obstacle_radius_m:
        return reported is not None and abs(reported - truth) <= max(0.02, 0.1 * truth)
    return reported is None or reported >= obstacle_radius_m - 0.02


def false_alarm(reported: float | None, truth: float | None, obstacle_radius_m: float) -> bool:
    """(docs/metrics.md) No obstacle inside the detection range (d* is none or ≥ d_obs), yet a
    distance nearer than d_obs − 2 cm is reported: the wrong pairs of the second rule of
    `detection_correct`."""
    no_obstacle = truth is None or truth >= obstacle_radius_m
    return no_obstacle and not detection_correct(reported, truth, obstacle_radius_m)


@dataclass
class MaskCounts:
    """Robot-mask intersection and union inside the ROI (the pixels the method labelled)."""

    intersection: int = 0
    union: int = 0

    def add(self, labels: np.ndarray, truth_labels: np.ndarray) -> None:
        roi = labels != LABEL_NONE
        predicted, true = (labels == LABEL_ROBOT) & roi, (truth_labels == LABEL_ROBOT) & roi
        self.intersection += int(np.count_nonzero(predicted & true))
        self.union += int(np.count_nonzero(predicted | true))

    @property
    def iou(self) -> float | None:
        return self.intersection / self.union if self.union else None


@dataclass
class SceneScore:
    """Everything one method scored on one scene; `series` keeps the per-frame distances for the figures."""

    obstacle_radius_m: float
    start_distance_m: float
    pairs: int = 0
    correct: int = 0
    false_alarms: int = 0
    errors: list[float] = field(default_factory=list)
    mask: MaskCounts = field(default_factory=MaskCounts)
    min_true_distance: float = float("inf")
    min_reported_distance: float = float("inf")
    frame_ms: list[float] = field(default_factory=list)
    series: dict[str, dict[str, list]] = field(default_factory=lambda: {"t": [], "left": {}, "right": {}})

    def add_arm(self, reported: float | None, truth: float | None) -> None:
        self.pairs += 1
        self.correct += detection_correct(reported, truth, self.obstacle_radius_m)
        self.false_alarms += false_alarm(reported, truth, self.obstacle_radius_m)
        if truth is not None:
            self.min_true_distance = min(self.min_true_distance, truth)
            if truth < self.obstacle_radius_m and reported is not None:
                self.errors.append(abs(reported - truth))
        if reported is not None:
            self.min_reported_distance = min(self.min_reported_distance, reported)

    @property
    def needs_no_avoidance(self) -> bool:
        return self.min_true_distance >= self.start_distance_m

    @property
    def unnecessary_avoidance(self) -> bool:
        """A distance below d_o reported in a scene whose true distance never drops below d_o."""
        return self.needs_no_avoidance and self.min_reported_distance < self.start_distance_m

    def summary(self) -> dict:
        median_ms = float(np.median(self.frame_ms)) if self.frame_ms else None
        return {
            "detection_accuracy": self.correct / self.pairs if self.pairs else None,
            "false_alarms": self.false_alarms,
            "robot_iou": self.mask.iou,
            "unnecessary_avoidance": int(self.unnecessary_avoidance),
            "median_distance_error_m": float(np.median(self.errors)) if self.errors else None,
            "fps": 1000.0 / median_ms if median_ms else None,
            "pairs": self.pairs,
            "min_true_distance_m": self.min_true_distance if np.isfinite(self.min_true_distance) else None,
            "min_reported_distance_m": self.min_reported_distance if np.isfinite(self.min_reported_distance) else None,
        }


def combine(scores: list[SceneScore]) -> dict:
    """One method over all scenes: pooled pairs, pooled mask counts, pooled errors, scenes with
    unnecessary avoidance counted, fps from the median frame time over every frame."""
    pairs = sum(s.pairs for s in scores)
    errors = [e for s in scores for e in s.errors]
    mask = MaskCounts(sum(s.mask.intersection for s in scores), sum(s.mask.union for s in scores))
    frame_ms = [m for s in scores for m in s.frame_ms]
    return {
        "detection_accuracy": sum(s.correct for s in scores) / pairs if pairs else None,
        "false_alarms": sum(s.false_alarms for s in scores),
        "robot_iou": mask.iou,
        "unnecessary_avoidance": sum(s.unnecessary_avoidance for s in scores),
        "median_distance_error_m": float(np.median(errors)) if errors else None,
        "fps": 1000.0 / float(np.median(frame_ms)) if frame_ms else None,
        "pairs": pairs,
        "scenes_needing_no_avoidance": sum(s.needs_no_avoidance for s in scores),
    }
