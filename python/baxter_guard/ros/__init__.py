"""ROS 1 bridge to Baxter (Debian's rospy, docs/design.md): `RosBridge` and its message conversions."""

from .bridge import (
    DepthFrame,
    MasterUriError,
    RosBridge,
    command_topic,
    init_node,
    master_online,
    master_uri,
    shutdown_node,
)
from .history import JointHistory, JointStateError
from .joint_command import JointCommand
from .messages import DepthImageError, depth_from_image

__all__ = [
    "DepthFrame",
    "DepthImageError",
    "JointCommand",
    "JointHistory",
    "JointStateError",
    "MasterUriError",
    "RosBridge",
    "command_topic",
    "depth_from_image",
    "init_node",
    "master_online",
    "master_uri",
    "shutdown_node",
]
