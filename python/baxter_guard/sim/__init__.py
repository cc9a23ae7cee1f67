"""The Baxter simulator: posed robot meshes, embree ray casting and a Kinect v1 sensor model."""

from .kinect import KinectModel
from .meshes import ARM_LEFT, ARM_NONE, ARM_RIGHT, BaxterMeshes, Body
from .raycast import DepthHits, PreparedScene, cast

__all__ = [
    "ARM_LEFT",
    "ARM_NONE",
    "ARM_RIGHT",
    "BaxterMeshes",
    "Body",
    "DepthHits",
    "KinectModel",
    "PreparedScene",
    "cast",
]
