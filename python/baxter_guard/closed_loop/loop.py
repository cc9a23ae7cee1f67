"""One closed-loop run: every control period the simulated Kinect renders the scene at the
robot's current joints, the perception core finds each arm's collision pair, each arm's
avoidance law (eq. 18) gives joint velocities, and the kinematic robot integrates them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from baxter_guard.camera import invert_transform
from baxter_guard.config import CameraConfig, GuardConfig
from baxter_guard.control.arms import arm_controllers, arm_obstacle
from baxter_guard.guard import Guard
from baxter_guard.metrics import detection_correct
from baxter_guard.replay import method_config
from baxter_guard.result import ARMS, FrameResult
from baxter_guard.sim.kinect import KinectModel
from baxter_guard.sim.props import HumanHand, table, wall
from baxter_guard.sim.raycast import PreparedScene
from baxter_guard.sim.truth import frame_truth
from baxter_guard.sim.world import World

from .scenarios import HandPath, Scenario

RESTORED_RAD = 0.01  # the pose counts as restored when every arm joint is this near its start


@dataclass
class Step:
    """What one control period saw and did (base frame)."""

    t: float
    q: np.ndarray
    true_distance: dict[str, float | None]  # the whole hand to the arm's surface
    visible_truth: dict[str, float | None]  # visible hand points to the arm's surface (DESIGN §5 truth)
    reported: dict[str, float | None]  # the perception's filtered distance (eq. 13)
    avoiding: dict[str, bool]  # ẋ_o ≠ 0 (eq. 16)
    ee_error: dict[str, float]  # |x_d − x| of the end-effector task
    perception_ms: float


@dataclass
class LoopRun:
    scenario: Scenario
    q_start: np.ndarray
    joint_names: list[str]
    steps: list[Step] = field(default_factory=list)
    frames: list[tuple[np.ndarray, FrameResult]] = field(default_factory=list)  # (depth, result) kept for the animation


class ClosedLoop:
    def __init__(self, world: World, config: GuardConfig, scenario: Scenario, camera: CameraConfig,
                 kinect: KinectModel | None = None, seed: int = 0, rate_hz: float = 30.0, keep_every: int = 3,
                 with_wall: bool = True):
        """`with_wall` False leaves the room behind the robot open (no readings there, as in a big
        hall): the wall is outside the ROI, and its 300k pixels are most of the rendering time."""
        self.world, self.scenario, self.camera = world, scenario, camera
        self.dt = 1.0 / rate_hz
        self.kinect = kinect or KinectModel()
        self.rng = np.random.default_rng(seed)
        self.config = method_config(config, scenario.method)
        self.guard = Guard(self.config, world.robot, camera, world.T_camera_base)
        self.T_base_camera = invert_transform(world.T_camera_base)
        self.controllers = arm_controllers(world.robot, config.avoidance, self.dt)
        self.arm_index = {arm: np.array([world.robot.joint_names.index(n) for n in c.joint_names])
                          for arm, c in self.controllers.items()}
        self.hand_path = HandPath(scenario, world)
        self.hand = HumanHand()
        self.background = [table(), wall()] if with_wall else [table()]
        self.keep_every = keep_every

    def run(self, on_step: Callable[[Step], None] | None = None) -> LoopRun:
        q = self.world.ready()
        run = LoopRun(self.scenario, q.copy(), list(self.world.robot.joint_names))
        for controller in self.controllers.values():
            controller.reset(q)
        self.guard.reset()
        for i in range(int(round(self.scenario.duration_s / self.dt))):
            t = i * self.dt
            palm = self.hand_path.palm_base(t)
            hand = [] if palm is None else self.hand.bodies(palm, self.hand_path.forearm_direction)
            bodies = self.world.meshes.bodies(q) + self.background + hand
            depth, hits = self.kinect.render(PreparedScene(bodies, self.world.T_camera_base), self.camera, self.rng)
            result = self.guard.step(depth, q, t)
            _, visible = frame_truth(self.world.surfaces, hits, bodies, depth, self.world.T_camera_base)
            hand_points = np.vstack([b.mesh_base.vertices for b in hand]) if hand else np.empty((0, 3))
            step = Step(t, q.copy(), {}, {}, {}, {}, {}, result.timings_ms["total"])
            q_next = q.copy()
            for arm_id, arm in enumerate(ARMS, start=1):
                command = self.controllers[arm].step(q, arm_obstacle(self.world.robot, result, arm, q, self.T_base_camera))
                q_next[self.arm_index[arm]] += self.dt * command.joint_velocity
                step.true_distance[arm] = self.world.surfaces.distance(bodies, arm_id, hand_points).distance
                step.visible_truth[arm] = visible[arm].distance
                step.reported[arm] = result.arms[arm].distance
                step.avoiding[arm] = bool(np.any(command.xdot_o_base != 0))
                step.ee_error[arm] = float(np.linalg.norm(command.e_x_base))
            run.steps.append(step)
            if i % self.keep_every == 0:
                run.frames.append((depth, result))
            if on_step:
                on_step(step)
            q = q_next
        return run


def summarise(run: LoopRun, config: GuardConfig) -> dict:
    """Per scenario (paper §5.3): min true distance, end-effector error, avoid and restore times,
    detection accuracy, perception fps, and whether the scenario's expectation held."""
    s, steps = run.scenario, run.steps
    d_o, d_c, d_obs = config.avoidance.start_distance_m, config.avoidance.critical_distance_m, config.obstacles.obstacle_radius_m
    true_left = [st.true_distance["left"] for st in steps]
    min_true = min((d for d in true_left if d is not None), default=None)
    deviation = [float(np.abs(st.q - run.q_start).max()) for st in steps]
    first = lambda flags: next((st.t for st, f in zip(steps, flags) if f), None)  # noqa: E731
    t_threat = first([d is not None and d < d_o for d in true_left])
    t_avoid = first([st.avoiding["left"] for st in steps])
    restore_time = None
    if s.leave_at_s is not None:
        # Restored from the first step after which every arm joint stays within RESTORED_RAD.
        gone = s.leave_at_s + s.approach_duration_s
        last_away = max((i for i, dev in enumerate(deviation) if dev >= RESTORED_RAD), default=-1)
        if last_away + 1 < len(steps):
            restore_time = max(steps[last_away + 1].t - gone, 0.0)
    pairs = [(st.reported[a], st.visible_truth[a]) for st in steps for a in ARMS]
    accuracy = float(np.mean([detection_correct(r, v, d_obs) for r, v in pairs]))
    expectation = {
        "avoid": min_true is not None and min_true >= d_c,
        "no_avoidance": max(deviation) < RESTORED_RAD,
        "restore": restore_time is not None,
    }[s.expect]
    return {
        "description": s.description,
        "method": s.method,
        "expect": s.expect,
        "expectation_met": bool(expectation),
        "min_true_distance_m": min_true,
        "max_end_effector_error_m": max(max(st.ee_error.values()) for st in steps),
        "max_joint_deviation_rad": max(deviation),
        "avoid_reaction_s": None if t_threat is None or t_avoid is None else t_avoid - t_threat,
        "restore_time_s": restore_time,
        "detection_accuracy": accuracy,
        "perception_fps": 1000.0 / float(np.median([st.perception_ms for st in steps])),
        "steps": len(steps),
    }
