"""Typed façade over the C++ forward kinematics (KDL, eq. 2) and skeleton (eq. 3, 5)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _core
from .skeleton import SkeletonSpec

Arm = _core.Arm


class Kinematics:
    """A URDF robot as a KDL tree: link-frame poses in the base frame for joint positions."""

    def __init__(self, urdf_path: str | Path):
        self.urdf_path = Path(urdf_path)
        self._model = _core.RobotModel.from_urdf_file(str(self.urdf_path))

    @property
    def core(self) -> _core.RobotModel:
        return self._model

    @property
    def name(self) -> str:
        return self._model.name

    @property
    def base_frame(self) -> str:
        return self._model.base_frame

    @property
    def joint_names(self) -> list[str]:
        """Movable joints in the order of every joint vector this package takes."""
        return self._model.joint_names

    @property
    def frame_names(self) -> list[str]:
        return self._model.frame_names

    @property
    def joint_lower(self) -> np.ndarray:
        return self._model.joint_lower

    @property
    def joint_upper(self) -> np.ndarray:
        return self._model.joint_upper

    @property
    def joint_velocity_limit(self) -> np.ndarray:
        return self._model.joint_velocity_limit

    def joint_vector(self, positions: Mapping[str, float] | None = None, default: float = 0.0) -> np.ndarray:
        """Joint vector in joint_names order from a {name: position} mapping; unnamed joints get `default`."""
        q = np.full(len(self.joint_names), default, dtype=np.float64)
        if positions:
            names = list(positions)
            q[self._model.joint_indices(names)] = [positions[n] for n in names]
        return q

    def reorder(self, names: Sequence[str], positions: np.ndarray) -> np.ndarray:
        """Joint vector in joint_names order from positions given in the order of `names`, which
        must name every movable joint exactly once (extra names are an error too)."""
        positions = np.asarray(positions, dtype=np.float64)
        if positions.shape != (len(names),):
            raise ValueError(f"{len(names)} joint names but positions of shape {positions.shape}")
        indices = self._model.joint_indices(list(names))
        if len(indices) != len(self.joint_names):
            missing = sorted(set(self.joint_names) - set(names))
            raise ValueError(f"joint positions lack {missing}")
        q = np.empty(len(self.joint_names))
        q[indices] = positions
        return q

    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        """T_base_frame (F, 4, 4) for every frame in frame_names (eq. 2)."""
        return self._model.forward_kinematics(np.ascontiguousarray(q, dtype=np.float64))

    def frame_pose(self, frame: str, q: np.ndarray) -> np.ndarray:
        """T_base_frame (4, 4) of one link frame."""
        return self.forward_kinematics(q)[self._model.frame_index(frame)]


@dataclass(frozen=True)
class SkeletonFrame:
    """The skeleton at one configuration, camera frame: segments and interpolation points x_k."""

    segment_names: list[str]
    segment_start_camera: np.ndarray  # (S, 3)
    segment_end_camera: np.ndarray  # (S, 3)
    segment_arm: np.ndarray  # (S,) int64, Arm values: 0 body, 1 left, 2 right
    segment_movable: np.ndarray  # (S,) bool: movable links (eq. 12)
    points_camera: np.ndarray  # (K, 3) x_k (eq. 5)
    point_segment: np.ndarray  # (K,) int64
    end_effectors_camera: np.ndarray  # (2, 3): left, right (eq. 11)

    @property
    def point_arm(self) -> np.ndarray:
        return self.segment_arm[self.point_segment]

    @property
    def point_movable(self) -> np.ndarray:
        return self.segment_movable[self.point_segment]


def _core_point(point) -> _core.SkeletonPoint:
    return _core.SkeletonPoint(point.frame, np.asarray(point.offset, dtype=np.float64))


class SkeletonModel:
    """A skeleton definition resolved against a robot; computes the skeleton per configuration."""

    def __init__(self, kinematics: Kinematics, spec: SkeletonSpec, spacing_m: float = 0.05):
        self.kinematics = kinematics
        self.spec = spec
        chains = [
            _core.SkeletonChain(
                chain.name,
                getattr(Arm, chain.arm.upper()),
                [_core_point(p) for p in chain.points],
                -1 if chain.movable_from is None else chain.movable_from,
            )
            for chain in spec.chains
        ]
        approach = spec.end_effector_approach
        definition = _core.SkeletonDefinition(
            chains,
            _core_point(spec.end_effectors.left),
            _core_point(spec.end_effectors.right),
            np.zeros(3) if approach is None else np.asarray(approach.left, dtype=np.float64),
            np.zeros(3) if approach is None else np.asarray(approach.right, dtype=np.float64),
        )
        self._model = _core.SkeletonModel(kinematics.core, definition, float(spacing_m))
        self._segment_start_frames = [point.frame for chain in spec.chains for point in chain.points[:-1]]

    @property
    def core(self) -> _core.SkeletonModel:
        return self._model

    @property
    def spacing_m(self) -> float:
        return self._model.spacing

    @property
    def segment_names(self) -> list[str]:
        return self._model.segment_names

    @property
    def segment_start_frames(self) -> list[str]:
        """The link frame each segment starts in, segment order (chains in order, consecutive
        points of a chain): the segment's points move with that link."""
        return self._segment_start_frames

    def compute(self, q: np.ndarray, T_camera_base: np.ndarray) -> SkeletonFrame:
        """The skeleton for joint vector q (joint_names order) in the camera frame (eq. 3) of
        T_camera_base (an identity puts the camera frame on the base frame)."""
        T = np.ascontiguousarray(T_camera_base, dtype=np.float64)
        s = self._model.compute(self.kinematics.core, np.ascontiguousarray(q, dtype=np.float64), T)
        return SkeletonFrame(
            segment_names=self.segment_names,
            segment_start_camera=s.segment_start_camera,
            segment_end_camera=s.segment_end_camera,
            segment_arm=s.segment_arm,
            segment_movable=s.segment_movable,
            points_camera=s.points_camera,
            point_segment=s.point_segment,
            end_effectors_camera=s.end_effectors_camera,
        )
