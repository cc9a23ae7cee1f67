"""One closed-loop run: every control period the simulated Kinect renders the scene (the robot at
its current joints, the background, every moving obstacle of the scenario at that time), the
perception core finds each arm's collision pair, each arm's avoidance law (eq. 18) gives joint
velocities, and the kinematic robot integrates them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from baxter_guard.camera import invert_transform
from baxter_guard.config import CameraConfig, GuardConfig
from baxter_guard.control.arms import arm_controllers, arm_obstacle
from baxter_guard.evaluation.methods import method_config
from baxter_guard.evaluation.quality import detection_correct
from baxter_guard.guard import Guard
from baxter_guard.result import ARMS, FrameResult
from baxter_guard.sim.kinect import KinectModel
from baxter_guard.sim.meshes import Body
from baxter_guard.sim.props import table, wall
from baxter_guard.sim.raycast import PreparedScene
from baxter_guard.sim.truth import frame_truth
from baxter_guard.sim.world import World

from .scenarios import Scenario

RESTORED_RAD = 0.01  # the pose counts as restored when every arm joint is this near its start


def obstacle_distances(world: World, bodies: list[Body], obstacles: list[Body]) -> dict[str, float | None]:
    """Per arm, the least distance from the vertices of all `obstacles` (whole, seen or not) to the
    arm's surface among `bodies` (coal); None without obstacles."""
    points = np.vstack([b.mesh_base.vertices for b in obstacles]) if obstacles else np.empty((0, 3))
    return {arm: world.surfaces.distance(bodies, i, points).distance for i, arm in enumerate(ARMS, start=1)}


@dataclass
class Step:
    """What one control period saw and did (base frame)."""

    t: float
    q: np.ndarray
    true_distance: dict[str, float | None]  # the nearest of all obstacle bodies (whole) to the arm's surface
    visible_truth: dict[str, float | None]  # visible obstacle points to the arm's surface
    reported: dict[str, float | None]  # the perception's filtered distance (eq. 13)
    avoiding: dict[str, bool]  # ẋ_o ≠ 0 (eq. 16)
    lead_m: dict[str, float]  # how much nearer eq. 16 saw the obstacle: lead_time_s · max(0, closing speed)
    ee_error: dict[str, float]  # |x_d − x| of the end-effector task
    perception_ms: float


@dataclass
class LoopRun:
    scenario: Scenario
    q_start: np.ndarray
    joint_names: list[str]
    gone_s: float | None  # when the last obstacle has left the scene; None when one stays to the end
    steps: list[Step] = field(default_factory=list)
    frames: list[tuple[np.ndarray, FrameResult]] = field(default_factory=list)  # (depth, result) kept for the animation


class ClosedLoop:
    def __init__(
        self,
        world: World,
        config: GuardConfig,
        scenario: Scenario,
        camera: CameraConfig,
        kinect: KinectModel | None = None,
        seed: int = 0,
        rate_hz: float = 30.0,
        keep_every: int = 3,
        with_wall: bool = True,
    ):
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
        self.arm_index = {
            arm: np.array([world.robot.joint_names.index(n) for n in c.joint_names])
            for arm, c in self.controllers.items()
        }
        self.obstacle_paths = [motion.path(world) for motion in scenario.obstacles]
        self.background = [table(), wall()] if with_wall else [table()]
        self.keep_every = keep_every

    def run(self, on_step: Callable[[Step], None] | None = None) -> LoopRun:
        q = self.world.ready()
        gone = [path.gone_s for path in self.obstacle_paths]
        run = LoopRun(self.scenario, q.copy(), list(self.world.robot.joint_names), None if None in gone else max(gone))
        for controller in self.controllers.values():
            controller.reset(q)
        self.guard.reset()
        for i in range(int(round(self.scenario.duration_s / self.dt))):
            t = i * self.dt
            obstacles = [body for path in self.obstacle_paths for body in path.bodies(t)]
            bodies = self.world.meshes.bodies(q) + self.background + obstacles
            depth, hits = self.kinect.render(PreparedScene(bodies, self.world.T_camera_base), self.camera, self.rng)
            result = self.guard.step(depth, q, t)
            _, visible = frame_truth(self.world.surfaces, hits, bodies, depth, self.world.T_camera_base)
            true_distance = obstacle_distances(self.world, bodies, obstacles)
            step = Step(t, q.copy(), {}, {}, {}, {}, {}, {}, result.timings_ms["total"])
            q_next = q.copy()
            for arm in ARMS:
                command = self.controllers[arm].step(q, arm_obstacle(self.world.robot, result, arm, self.T_base_camera))
                q_next[self.arm_index[arm]] += self.dt * command.joint_velocity
                step.true_distance[arm] = true_distance[arm]
                step.visible_truth[arm] = visible[arm].distance
                step.reported[arm] = result.arms[arm].distance
                step.avoiding[arm] = bool(np.any(command.xdot_o_base != 0))
                step.lead_m[arm] = command.lead_m
                step.ee_error[arm] = float(np.linalg.norm(command.e_x_base))
            run.steps.append(step)
            if i % self.keep_every == 0:
                run.frames.append((depth, result))
            if on_step:
                on_step(step)
            q = q_next
        return run


def _first_time(steps: list[Step], flags) -> float | None:
    return next((st.t for st, flag in zip(steps, flags) if flag), None)


def arm_summary(run: LoopRun, arm: str, config: GuardConfig) -> dict:
    """One arm's figures: its min true distance, whether an obstacle came within d_o of it
    (threatened) and whether it avoided (eq. 16 velocity non-zero at some step), how long after
    the first threat it started avoiding, and its joints' largest deviation from the start."""
    steps, d_o = run.steps, config.avoidance.start_distance_m
    true = [st.true_distance[arm] for st in steps]
    t_threat = _first_time(steps, [d is not None and d < d_o for d in true])
    t_avoid = _first_time(steps, [st.avoiding[arm] for st in steps])
    joints = np.array([name.startswith(f"{arm}_") for name in run.joint_names])
    return {
        "min_true_distance_m": min((d for d in true if d is not None), default=None),
        "threatened": t_threat is not None,
        "avoided": t_avoid is not None,
        "avoid_reaction_s": None if t_threat is None or t_avoid is None else t_avoid - t_threat,
        "max_joint_deviation_rad": max(float(np.abs(st.q - run.q_start)[joints].max()) for st in steps),
    }


def summarise(run: LoopRun, config: GuardConfig) -> dict:
    """Per scenario (paper §5.3): per arm and over the arms, min true distance, avoidance and
    reaction time, joint deviation; end-effector error, restore time, detection accuracy,
    perception fps, and whether each of the scenario's expectations held."""
    s, steps = run.scenario, run.steps
    d_c, d_obs = config.avoidance.critical_distance_m, config.obstacles.obstacle_radius_m
    arms = {arm: arm_summary(run, arm, config) for arm in ARMS}
    min_true = min(
        (a["min_true_distance_m"] for a in arms.values() if a["min_true_distance_m"] is not None), default=None
    )
    reactions = [a["avoid_reaction_s"] for a in arms.values() if a["avoid_reaction_s"] is not None]
    deviation = [float(np.abs(st.q - run.q_start).max()) for st in steps]
    restore_time = None
    if run.gone_s is not None:
        # Restored from the first step after which every arm joint stays within RESTORED_RAD.
        last_away = max((i for i, dev in enumerate(deviation) if dev >= RESTORED_RAD), default=-1)
        if last_away + 1 < len(steps):
            restore_time = max(steps[last_away + 1].t - run.gone_s, 0.0)
    pairs = [(st.reported[a], st.visible_truth[a]) for st in steps for a in ARMS]
    accuracy = float(np.mean([detection_correct(r, v, d_obs) for r, v in pairs]))
    met = {
        "avoid": min_true is not None and min_true >= d_c,
        "react": all(a["avoided"] for a in arms.values() if a["threatened"]),
        "no_avoidance": max(deviation) < RESTORED_RAD,
        "restore": restore_time is not None,
    }
    return {
        "description": s.description,
        "method": s.method,
        "expect": " + ".join(s.expect),
        "expectation_met": all(met[e] for e in s.expect),
        "expectations": {e: bool(met[e]) for e in s.expect},
        "min_true_distance_m": min_true,
        "max_end_effector_error_m": max(max(st.ee_error.values()) for st in steps),
        "max_joint_deviation_rad": max(deviation),
        "avoid_reaction_s": max(reactions, default=None),
        "restore_time_s": restore_time,
        "detection_accuracy": accuracy,
        "perception_fps": 1000.0 / float(np.median([st.perception_ms for st in steps])),
        "steps": len(steps),
        "obstacle_arms": s.arms,
        "arms": arms,
    }
