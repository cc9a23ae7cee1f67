"""baxter_core_msgs/JointCommand, defined from its published fields. The message package is not
packaged for Debian; genpy generates the class at run time, with the same text, type name and
therefore md5sum as Rethink's, so Baxter's own nodes accept what the bridge publishes."""

from __future__ import annotations

import genpy.dynamic

JOINT_COMMAND_TYPE = "baxter_core_msgs/JointCommand"
# The .msg text of baxter_core_msgs (field order matters: it sets the wire format and md5sum).
JOINT_COMMAND_DEFINITION = """int32 mode
float64[] command
string[]  names

int32 POSITION_MODE=1
int32 VELOCITY_MODE=2
int32 TORQUE_MODE=3
int32 RAW_POSITION_MODE=4
"""
JOINT_COMMAND_MD5 = "19bfec8434dd568ab3c633d187c36f2e"  # `rosmsg md5 baxter_core_msgs/JointCommand`

JointCommand = genpy.dynamic.generate_dynamic(JOINT_COMMAND_TYPE, JOINT_COMMAND_DEFINITION)[JOINT_COMMAND_TYPE]
if JointCommand._md5sum != JOINT_COMMAND_MD5:
    raise ImportError(f"generated {JOINT_COMMAND_TYPE} has md5sum {JointCommand._md5sum}, expected {JOINT_COMMAND_MD5}")
