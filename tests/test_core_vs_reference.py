"""The C++ core against the independent numpy reference (docs/pipeline.md) on the same frames."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.config import GuardConfig, config_from_dict
from baxter_guard.guard import Guard
from baxter_guard.reference import ReferencePipeline

from scenes import T_CAMERA_BASE, joints, rendered


@pytest.mark.parametrize("method", ["proposed", "previous"])
def test_core_matches_reference_over_frames(test_robot, method):
    config = config_from_dict({"method": {"name": method}})
    frames = [rendered(test_robot, config.camera, gap_m=gap)[2].depth for gap in (0.20, 0.12, 0.08, 0.05)]
    core = Guard(config, test_robot, T_camera_base=T_CAMERA_BASE)
    reference = ReferencePipeline(config, test_robot, T_CAMERA_BASE)
    q = joints(test_robot)
    for i, depth in enumerate(frames):
        a = core.step(depth, q, i / 30)
        b = reference.step(depth, q, i / 30)
        assert a.valid_points == b.valid_points
        assert abs(a.roi_points - b.roi_points) <= 3  # float32 vs float64 at r_ROI
        roi = (a.labels > 0) | (b.labels > 0)
        assert (a.labels[roi] == b.labels[roi]).mean() > 0.995
        np.testing.assert_allclose(a.sphere_radii, b.sphere_radii, atol=2e-4)
        if method == "proposed":
            np.testing.assert_allclose(a.superpixel_means_camera, b.superpixel_means_camera, atol=2e-4)
        for arm in ("left", "right"):
            ca, cb = a.arms[arm], b.arms[arm]
            assert (ca.distance is None) == (cb.distance is None)
            if ca.distance is not None:
                assert abs(ca.distance_raw - cb.distance_raw) < 1e-3
                assert abs(ca.distance - cb.distance) < 1e-3
                np.testing.assert_allclose(ca.p_obstacle_camera, cb.p_obstacle_camera, atol=1e-3)
