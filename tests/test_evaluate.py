"""`baxter-guard simulate` and `baxter-guard evaluate` end to end through the installed script, on
a short scene set (the full set is for the note's Table 1, not for CI)."""

from __future__ import annotations

import json

from PIL import Image

from baxter_guard.replay import METHODS
from baxter_guard.sim.scenes import SCENES

from test_cli import run

KEYS = {"detection_accuracy", "robot_iou", "unnecessary_avoidance", "median_distance_error_m", "fps"}


def test_simulate_lists_its_scenes():
    result = run("simulate", "--list")
    assert result.returncode == 0, result.stderr
    for name in SCENES:
        assert name in result.stdout


def test_simulate_rejects_an_unknown_scene(tmp_path):
    result = run("simulate", "no_such_scene", "-o", str(tmp_path / "rec"))
    assert result.returncode == 2
    assert "no_such_scene" in result.stderr and "hand_passing" in result.stderr
    assert not (tmp_path / "rec").exists()


def test_evaluate_short_scene_set(tmp_path):
    out = tmp_path / "evaluation"
    frames = 6
    result = run("evaluate", "-o", str(out), "--scenes", "hand_approach_forearm", "--scenes", "hand_passing",
                 "--frames", str(frames))
    assert result.returncode == 0, result.stderr
    assert "Table 1" in result.stdout
    results = json.loads((out / "results.json").read_text())
    assert set(results["methods"]) == set(METHODS)
    for method in results["methods"].values():
        assert KEYS <= set(method)
        assert 0.0 <= method["detection_accuracy"] <= 1.0
        assert method["pairs"] == 2 * frames * 2  # scenes x frames x arms
        assert method["fps"] > 0
    assert set(results["scenes"]) == {"hand_approach_forearm", "hand_passing"}
    for scene in results["scenes"].values():
        assert set(scene) == set(results["methods"])
    for name in ("hand_approach_forearm_segmentation", "hand_approach_forearm_distance", "hand_passing_distance", "summary"):
        with Image.open(out / "figures" / f"{name}.png") as image:
            assert image.width > 300
    assert (out / "recordings" / "hand_passing" / "meta.json").is_file()
    assert (out / "config.toml").is_file()
