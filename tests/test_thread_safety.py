"""Guard.step from several threads on one Guard: the calls are serialised, and each result is the
one the same calls give when made one after another in the order the guard ran them."""

from __future__ import annotations

import threading

import numpy as np

from baxter_guard.config import CameraConfig, GuardConfig, SelfIdentificationConfig
from baxter_guard.guard import Guard
from scenes import T_CAMERA_BASE, TEST_ROBOT_THRESHOLD_M, joints, rendered

CAMERA = CameraConfig(width=160, height=120, fx=131.25, fy=131.25, cx=79.5, cy=59.5)
CONFIG = GuardConfig(
    camera=CAMERA, self_identification=SelfIdentificationConfig(robot_threshold_m=TEST_ROBOT_THRESHOLD_M)
)
THREADS = 4
CALLS_PER_THREAD = 30


def _frames(robot) -> list[np.ndarray]:
    """Depth images of the obstacle at several gaps, so that consecutive frames differ."""
    return [rendered(robot, CAMERA, gap_m=gap)[2].depth for gap in (0.05, 0.10, 0.20, 0.40)]


def _same(a, b) -> bool:
    arrays = (
        "labels",
        "superpixel_means_camera",
        "superpixel_labels",
        "superpixel_sizes",
        "sphere_centres_camera",
        "sphere_radii",
        "sphere_counts",
    )
    return (
        all(np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True) for name in arrays)
        and (a.index, a.t, a.valid_points, a.roi_points, a.robot_points)
        == (b.index, b.t, b.valid_points, b.roi_points, b.robot_points)
        and all(a.arms[arm].distance == b.arms[arm].distance for arm in a.arms)
    )


def test_threads_hammering_one_guard_get_the_sequential_results(test_robot):
    frames, q = _frames(test_robot), joints(test_robot)
    guard = Guard(CONFIG, test_robot, T_camera_base=T_CAMERA_BASE)
    start = threading.Barrier(THREADS)
    results: list[tuple[int, object]] = []  # (frame number, result), appended by every thread
    errors: list[BaseException] = []

    def hammer(thread: int) -> None:
        start.wait()
        try:
            for call in range(CALLS_PER_THREAD):
                number = thread * CALLS_PER_THREAD + call
                results.append((number % len(frames), guard.step(frames[number % len(frames)], q, 0.0)))
        except BaseException as e:  # noqa: BLE001 (reported by the main thread)
            errors.append(e)

    workers = [threading.Thread(target=hammer, args=(i,)) for i in range(THREADS)]
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join()
    assert not errors, errors
    assert sorted(r.index for _, r in results) == list(range(THREADS * CALLS_PER_THREAD))

    sequential = Guard(CONFIG, test_robot, T_camera_base=T_CAMERA_BASE)
    for frame, threaded in sorted(results, key=lambda item: item[1].index):
        assert _same(threaded, sequential.step(frames[frame], q, 0.0)), f"call {threaded.index} differs"


def test_reset_waits_for_a_running_step(test_robot):
    frames, q = _frames(test_robot), joints(test_robot)
    guard = Guard(CONFIG, test_robot, T_camera_base=T_CAMERA_BASE)
    stop = threading.Event()

    def reset_repeatedly() -> None:
        while not stop.is_set():
            guard.reset()

    resetter = threading.Thread(target=reset_repeatedly)
    resetter.start()
    try:
        for i in range(60):
            assert guard.step(frames[i % len(frames)], q, 0.0).index == i
    finally:
        stop.set()
        resetter.join()
