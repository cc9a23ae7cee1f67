"""Where the robot's files are, and the robot in Pinocchio (for the control law's Jacobians)."""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .config import RobotConfig

if TYPE_CHECKING:
    from .kinematics import Kinematics, SkeletonModel

_PACKAGE_DIR = Path(__file__).resolve().parent


class RobotFilesError(FileNotFoundError):
    """A robot file (URDF, skeleton) that cannot be found; the message says where it was looked for."""


def example_robot_data_share() -> Path:
    """The `share` folder of the installed example-robot-data distribution (it has no importable module)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise RobotFilesError(
            "the example-robot-data package is not installed (pip install example-robot-data)"
        ) from None
    share = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (share / "example-robot-data").is_dir():
        raise RobotFilesError(f"example-robot-data is installed but has no robots under {share}/example-robot-data")
    return share


def baxter_urdf_path() -> Path:
    """The real Baxter URDF shipped by example-robot-data."""
    path = example_robot_data_share() / "example-robot-data/robots/baxter_description/urdf/baxter.urdf"
    if not path.is_file():
        raise RobotFilesError(f"Baxter URDF not found at {path}")
    return path


def project_urdf_dir() -> Path:
    """The project's `urdf/` folder: inside an installed wheel, or at the root of a source checkout."""
    for candidate in (_PACKAGE_DIR / "urdf", _PACKAGE_DIR.parent.parent / "urdf"):
        if candidate.is_dir():
            return candidate
    raise RobotFilesError(f"the baxter_guard urdf/ folder is missing (looked in {_PACKAGE_DIR / 'urdf'})")


def robot_files(config: RobotConfig) -> tuple[Path, Path]:
    """(URDF path, skeleton YAML path) for a robot configuration, checked to exist."""
    if config.urdf is not None:
        urdf = config.urdf
    elif config.name == "baxter":
        urdf = baxter_urdf_path()
    else:
        urdf = project_urdf_dir() / f"{config.name}.urdf"
    skeleton = config.skeleton if config.skeleton is not None else project_urdf_dir() / f"{config.name}_skeleton.yaml"
    for what, path in (("URDF", urdf), ("skeleton definition", skeleton)):
        if not Path(path).is_file():
            raise RobotFilesError(f"robot '{config.name}': {what} file '{path}' does not exist")
    return Path(urdf), Path(skeleton)


@dataclass
class PinocchioRobot:
    """The URDF loaded into Pinocchio: frame poses and Jacobians in the base frame."""

    urdf_path: Path

    @cached_property
    def model(self):  # -> pinocchio.Model
        import pinocchio as pin

        return pin.buildModelFromUrdf(str(self.urdf_path))

    @cached_property
    def data(self):  # -> pinocchio.Data
        return self.model.createData()

    @cached_property
    def joint_names(self) -> list[str]:
        """Movable joints in Pinocchio's configuration order (every joint here has nq = 1)."""
        joints = list(zip(self.model.names, self.model.joints))[1:]  # [0] is the universe
        names = [name for name, joint in joints]
        if any(joint.nq != 1 for _, joint in joints):
            raise ValueError(f"{self.urdf_path}: joints with nq != 1 (continuous or free joints) are not supported")
        return names

    def q_from(self, joint_names: list[str], positions: np.ndarray) -> np.ndarray:
        """Pinocchio configuration from positions given in `joint_names` order."""
        index = {name: i for i, name in enumerate(joint_names)}
        missing = [name for name in self.joint_names if name not in index]
        if missing:
            raise ValueError(f"joint positions lack {missing}")
        return np.array([positions[index[name]] for name in self.joint_names], dtype=float)

    def frame_pose(self, frame: str, q: np.ndarray) -> np.ndarray:
        """T_base_frame (4, 4) of a link frame for Pinocchio configuration q."""
        import pinocchio as pin

        frame_id = self.model.getFrameId(frame, pin.FrameType.BODY)
        if frame_id >= self.model.nframes:
            raise ValueError(f"robot has no link frame '{frame}'")
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[frame_id].homogeneous.copy()


@dataclass
class Robot:
    """Everything about the robot the guard needs: KDL kinematics, the skeleton, Pinocchio."""

    name: str
    urdf_path: Path
    skeleton_path: Path
    kinematics: "Kinematics"
    skeleton: "SkeletonModel"
    pinocchio: PinocchioRobot

    @property
    def joint_names(self) -> list[str]:
        return self.kinematics.joint_names


def load_robot(config: RobotConfig, spacing_m: float = 0.05) -> Robot:
    """Load the configured robot's URDF (KDL and Pinocchio) and skeleton definition."""
    from .kinematics import Kinematics, SkeletonModel
    from .skeleton import load_skeleton_spec

    urdf, skeleton_path = robot_files(config)
    kinematics = Kinematics(urdf)
    spec = load_skeleton_spec(skeleton_path)
    return Robot(
        name=config.name,
        urdf_path=urdf,
        skeleton_path=skeleton_path,
        kinematics=kinematics,
        skeleton=SkeletonModel(kinematics, spec, spacing_m),
        pinocchio=PinocchioRobot(urdf),
    )
