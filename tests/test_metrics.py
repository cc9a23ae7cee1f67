"""The quality measures of docs/metrics.md on hand-made numbers."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.evaluation.quality import MaskCounts, SceneScore, combine, detection_correct, false_alarm
from baxter_guard.result import LABEL_NONE, LABEL_OBSTACLE, LABEL_OTHER, LABEL_ROBOT

D_OBS = 0.3


@pytest.mark.parametrize(
    "reported, truth, correct",
    [
        (0.10, 0.10, True),
        (0.119, 0.10, True),  # within 2 cm
        (0.121, 0.10, False),
        (0.27, 0.25, True),  # 10 % of 0.25 = 2.5 cm
        (0.2249, 0.25, False),
        (None, 0.10, False),  # missed obstacle
        (None, None, True),  # nothing there, nothing reported
        (None, 0.40, True),
        (0.29, 0.40, True),  # reported beyond d_obs - 2 cm
        (0.27, 0.40, False),  # false alarm
        (0.15, None, False),
    ],
)
def test_detection_rule(reported, truth, correct):
    assert detection_correct(reported, truth, D_OBS) is correct


@pytest.mark.parametrize(
    "reported, truth, alarm",
    [
        (0.15, None, True),  # something reported where nothing is
        (0.27, 0.40, True),  # an obstacle beyond d_obs reported inside it
        (0.29, 0.40, False),  # within 2 cm of d_obs
        (None, None, False),
        (0.05, 0.10, False),  # a wrong distance of a real obstacle is not a false alarm
        (None, 0.10, False),  # nor is a missed one
    ],
)
def test_false_alarm_rule(reported, truth, alarm):
    assert false_alarm(reported, truth, D_OBS) is alarm


def test_mask_iou_counts_only_the_roi():
    labels = np.array([[LABEL_ROBOT, LABEL_ROBOT, LABEL_OBSTACLE, LABEL_NONE]])
    truth = np.array([[LABEL_ROBOT, LABEL_OTHER, LABEL_ROBOT, LABEL_ROBOT]])
    mask = MaskCounts()
    mask.add(labels, truth)
    # ROI = first three pixels: predicted robot {0, 1}, true robot {0, 2}: 1 / 3.
    assert (mask.intersection, mask.union) == (1, 3)
    assert mask.iou == pytest.approx(1 / 3)
    assert MaskCounts().iou is None


def test_scene_score_and_pooling():
    near = SceneScore(D_OBS, 0.25)
    for reported, truth in ((0.11, 0.10), (0.20, 0.10), (None, None)):
        near.add_arm(reported, truth)
    near.frame_ms += [10.0, 30.0]
    s = near.summary()
    assert s["detection_accuracy"] == pytest.approx(2 / 3)
    assert s["median_distance_error_m"] == pytest.approx(0.055)
    assert s["unnecessary_avoidance"] == 0 and not near.needs_no_avoidance
    assert s["false_alarms"] == 0
    assert s["fps"] == pytest.approx(50.0)

    passing = SceneScore(D_OBS, 0.25)
    passing.add_arm(0.20, 0.45)  # reported below d_o although the truth never is
    passing.frame_ms.append(20.0)
    assert passing.needs_no_avoidance and passing.unnecessary_avoidance

    pooled = combine([near, passing])
    assert pooled["pairs"] == 4
    assert pooled["detection_accuracy"] == pytest.approx(2 / 4)
    assert pooled["unnecessary_avoidance"] == 1 and pooled["scenes_needing_no_avoidance"] == 1
    assert pooled["false_alarms"] == 1 and passing.summary()["false_alarms"] == 1
    assert pooled["fps"] == pytest.approx(50.0)
