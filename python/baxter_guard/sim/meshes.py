"""Scene bodies (a mesh in its own frame placed in the robot base frame) and the robot's visual
meshes posed for a joint configuration.

The URDF's VISUAL geometry is read through Pinocchio (`buildGeomFromUrdf`): for every visual, its
parent joint, its placement in that joint's frame, and either a mesh file with a scale or a
primitive (box, sphere, cylinder, capsule). Each mesh file is loaded once with trimesh (Baxter's
are Collada .DAE in metres) and every visual becomes one trimesh object, stored once in its
parent joint's frame, that every pose reuses: posing is only the forward kinematics (eq. 2),
T_base_body = T_base_joint(q), so the renderer keeps each visual's BVH across frames.

Pinocchio reads every mesh file itself (assimp) and fails on one it cannot read; a file that
only trimesh cannot read is skipped with a warning naming it.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import trimesh

from ..result import LABEL_ROBOT
from ..robot import Robot, example_robot_data_share

ARM_NONE, ARM_LEFT, ARM_RIGHT = 0, 1, 2  # the values of kinematics.Arm

BAXTER_ARM_ROOTS = {"left_s0": ARM_LEFT, "right_s0": ARM_RIGHT}

_SPHERE_SUBDIVISIONS = 3  # 1280 faces, inside the sphere by at most ~0.3 % of its radius
_CYLINDER_SECTIONS = 48


def rigid_transform(T, what: str) -> np.ndarray:
    """T as a new read-only float64 4x4 array; a ValueError naming `what` unless it is a finite
    rigid transform."""
    T = np.array(T, dtype=np.float64)
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise ValueError(f"{what} must be a finite 4x4 transform, got shape {T.shape}")
    R = T[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0 or np.abs(T[3] - (0, 0, 0, 1)).max() > 1e-9:
        raise ValueError(f"{what} must be a rigid transform, got\n{T}")
    T.flags.writeable = False
    return T


@dataclass(frozen=True, eq=False)
class Body:
    """One rigid surface of a scene: `mesh` in the body's own frame, placed in the robot base
    frame by `T_base_body` (None: the identity); `kind` is the ground-truth label of its pixels
    (LABEL_*).

    The renderer builds a mesh's BVH once and keeps it while the mesh object lives (`key`): a
    surface that moves should keep one mesh object and change only T_base_body, and a mesh
    must not be edited in place once rendered (an edit is detected, at the cost of a rebuild)."""

    name: str
    kind: int
    mesh: trimesh.Trimesh  # vertices in the body frame
    T_base_body: np.ndarray | None = None
    link: str | None = None  # URDF link of a robot body
    arm: int = ARM_NONE  # 0 none (torso, head, pedestal, mounts), 1 left, 2 right

    def __post_init__(self) -> None:
        T = np.eye(4) if self.T_base_body is None else self.T_base_body
        object.__setattr__(self, "T_base_body", rigid_transform(T, f"body '{self.name}': T_base_body"))

    @property
    def key(self) -> int:
        """What the renderer caches this body's BVH under: the identity of its mesh object."""
        return id(self.mesh)

    @cached_property
    def mesh_base(self) -> trimesh.Trimesh:
        """The mesh in the base frame, built on first use (`mesh` itself at the identity pose)."""
        if (self.T_base_body == np.eye(4)).all():
            return self.mesh
        R_base_body, p_base_body = self.T_base_body[:3, :3], self.T_base_body[:3, 3]
        vertices_base = np.asarray(self.mesh.vertices) @ R_base_body.T + p_base_body
        return trimesh.Trimesh(vertices=vertices_base, faces=self.mesh.faces, process=False, validate=False)


@dataclass
class _Visual:
    """A visual's surface in its parent joint's frame, ready to be posed."""

    name: str
    link: str
    arm: int
    joint_id: int
    mesh_joint: trimesh.Trimesh  # vertices in the parent joint frame


def _primitive_mesh(geometry) -> trimesh.Trimesh | None:
    """A trimesh for a coal primitive (centred on its frame, cylinder/capsule axis z), None if
    the geometry is not a primitive."""
    import coal

    if isinstance(geometry, coal.Box):
        return trimesh.creation.box(extents=2.0 * np.asarray(geometry.halfSide))
    if isinstance(geometry, coal.Sphere):
        return trimesh.creation.icosphere(subdivisions=_SPHERE_SUBDIVISIONS, radius=geometry.radius)
    if isinstance(geometry, coal.Cylinder):
        return trimesh.creation.cylinder(
            radius=geometry.radius, height=2.0 * geometry.halfLength, sections=_CYLINDER_SECTIONS
        )
    if isinstance(geometry, coal.Capsule):
        return trimesh.creation.capsule(height=2.0 * geometry.halfLength, radius=geometry.radius)
    return None


class BaxterMeshes:
    """The visual meshes of a robot (Baxter by default) posed for joint vectors.

    `arm_roots` maps the first joint of each arm to its arm code: every link downstream of it
    belongs to that arm, all others to none."""

    def __init__(self, robot: Robot, arm_roots: Mapping[str, int] = BAXTER_ARM_ROOTS):
        import pinocchio as pin

        self.robot = robot
        self._model = robot.pinocchio.model
        self._data = self._model.createData()
        missing = [name for name in arm_roots if not self._model.existJointName(name)]
        if missing:
            raise ValueError(f"{robot.urdf_path}: arm root joints {missing} do not exist")
        self._arm_of_root = {self._model.getJointId(name): int(arm) for name, arm in arm_roots.items()}
        urdf = Path(robot.pinocchio.urdf_path)
        try:
            # package:// paths resolve against example-robot-data, relative ones against the URDF's folder.
            geometry = pin.buildGeomFromUrdf(
                self._model,
                str(urdf),
                pin.GeometryType.VISUAL,
                package_dirs=[str(example_robot_data_share()), str(urdf.parent)],
            )
        except ValueError as e:
            raise ValueError(f"{urdf}: Pinocchio cannot load the visual geometry: {e}") from None
        self._mesh_cache: dict[str, tuple[np.ndarray, np.ndarray] | None] = {}
        self._visuals = [v for v in (self._visual(obj) for obj in geometry.geometryObjects) if v is not None]

    @property
    def triangle_count(self) -> int:
        return sum(len(v.mesh_joint.faces) for v in self._visuals)

    def _joint_arm(self, joint_id: int) -> int:
        while joint_id > 0:
            if joint_id in self._arm_of_root:
                return self._arm_of_root[joint_id]
            joint_id = self._model.parents[joint_id]
        return ARM_NONE

    def link_arm(self, link: str) -> int:
        """The arm (0 none, 1 left, 2 right) a link belongs to."""
        import pinocchio as pin

        frame_id = self._model.getFrameId(link, pin.FrameType.BODY)
        if frame_id >= self._model.nframes:
            raise ValueError(f"robot has no link '{link}'")
        return self._joint_arm(self._model.frames[frame_id].parentJoint)

    def _load_mesh(self, path: str) -> tuple[np.ndarray, np.ndarray] | None:
        """(vertices, faces) of a mesh file, loaded once; None (with a warning) if unusable."""
        if path not in self._mesh_cache:
            try:
                loaded = trimesh.load(path, force="mesh")
                if len(loaded.faces) == 0:
                    raise ValueError("no triangles")
                # Only the surface matters: rebuilding from positions merges the copies of a
                # vertex that the file keeps apart for texture or normal seams (Baxter's meshes
                # shrink from 541k to 223k vertices), which halves the BVHs' vertex memory.
                mesh = trimesh.Trimesh(vertices=loaded.vertices, faces=loaded.faces, process=True)
                self._mesh_cache[path] = (
                    np.asarray(mesh.vertices, dtype=np.float64),
                    np.asarray(mesh.faces, dtype=np.int64),
                )
            except Exception as e:  # noqa: BLE001 - any loader failure means the same: skip this visual
                warnings.warn(f"skipping visual mesh '{path}': it cannot be loaded ({e})", stacklevel=3)
                self._mesh_cache[path] = None
        return self._mesh_cache[path]

    def _visual(self, obj) -> _Visual | None:
        link = self._model.frames[obj.parentFrame].name
        primitive = _primitive_mesh(obj.geometry)
        if primitive is not None:
            vertices, faces = (
                np.asarray(primitive.vertices, dtype=np.float64),
                np.asarray(primitive.faces, dtype=np.int64),
            )
        else:
            if not obj.meshPath:
                raise ValueError(
                    f"visual '{obj.name}' of link '{link}': unsupported geometry {type(obj.geometry).__name__}"
                )
            loaded = self._load_mesh(str(Path(obj.meshPath)))
            if loaded is None:
                return None
            vertices, faces = loaded
            scale = np.asarray(obj.meshScale, dtype=np.float64)
            vertices = vertices * scale
            if np.prod(scale) < 0:  # a mirroring scale turns the faces inside out
                faces = faces[:, ::-1]
        placement = obj.placement.homogeneous  # T_joint_visual
        vertices_joint = vertices @ placement[:3, :3].T + placement[:3, 3]
        return _Visual(
            name=obj.name,
            link=link,
            arm=self._joint_arm(obj.parentJoint),
            joint_id=obj.parentJoint,
            mesh_joint=trimesh.Trimesh(vertices=vertices_joint, faces=faces, process=False, validate=False),
        )

    def bodies(self, q: np.ndarray) -> list[Body]:
        """Every visual posed for joint vector q (robot.joint_names order): its mesh object (the
        same at every q) in its parent joint's frame, placed by T_base_body = T_base_joint(q)."""
        import pinocchio as pin

        q = np.asarray(q, dtype=np.float64)
        names = self.robot.joint_names
        if q.shape != (len(names),) or not np.isfinite(q).all():
            raise ValueError(f"q must be {len(names)} finite joint positions in robot.joint_names order, got {q!r}")
        pin.forwardKinematics(self._model, self._data, self.robot.pinocchio.q_from(names, q))
        return [
            Body(
                v.name,
                LABEL_ROBOT,
                v.mesh_joint,
                T_base_body=self._data.oMi[v.joint_id].homogeneous,
                link=v.link,
                arm=v.arm,
            )
            for v in self._visuals
        ]
