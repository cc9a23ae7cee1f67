"""The other end of the ROS bridge tests, as its own process (rospy allows one node a process).

Reads one JSON command a line on stdin and answers each with one line `@@ <json>` on stdout
(other stdout lines are rospy's own logging):
  {"op": "advertise", "topic", "type"}             publisher; answers once a subscriber is connected
  {"op": "publish", "topic", "fields"}             publish a message built from fields (see build);
                                                   answers with `at`, the instant it was handed to rospy
  {"op": "subscribe", "topic", "type"}             answers once connected to a publisher
  {"op": "received", "topic", "count", "timeout"}  the first `count` messages on topic, as dicts, and
                                                   `arrivals`, the instant each reached its callback
Instants are time.monotonic() seconds, one clock for every process of the machine (CLOCK_MONOTONIC).
"""

from __future__ import annotations

import base64
import json
import sys
import threading
import time

import genpy
import rospy
from roslib.message import get_message_class

from baxter_guard.ros.joint_command import JOINT_COMMAND_TYPE, JointCommand


def message_class(type_name: str):
    return JointCommand if type_name == JOINT_COMMAND_TYPE else get_message_class(type_name)


def to_plain(value):
    """A JSON-able copy of a message: bytes as base64, times as float seconds."""
    if isinstance(value, genpy.TVal):
        return value.to_sec()
    if isinstance(value, genpy.Message):
        plain = {slot: to_plain(getattr(value, slot)) for slot in value.__slots__}
        if value._type == "sensor_msgs/PointCloud2":
            from sensor_msgs import point_cloud2

            plain["points"] = [list(p) for p in point_cloud2.read_points(value, field_names=("x", "y", "z"))]
        return plain
    if isinstance(value, bytes):
        return base64.b64encode(value).decode()
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    return value


def build(cls, fields: dict):
    """A message from plain fields: header.stamp as float seconds, Image data as base64."""
    msg = cls()
    for key, value in fields.items():
        if key == "stamp":
            msg.header.stamp = rospy.Time.from_sec(value)
        elif key == "data_b64":
            msg.data = base64.b64decode(value)
        else:
            setattr(msg, key, value)
    return msg


def wait_connected(endpoint, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while endpoint.get_num_connections() == 0:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def main() -> None:
    rospy.init_node("bridge_test_peer", disable_signals=True)
    publishers, subscribers, received = {}, {}, {}
    lock = threading.Condition()

    def record(topic):
        def callback(msg):
            arrived = time.monotonic()
            with lock:
                received[topic].append((arrived, to_plain(msg)))
                lock.notify_all()

        return callback

    for line in sys.stdin:
        command = json.loads(line)
        op, topic = command["op"], command["topic"]
        if op == "advertise":
            cls = message_class(command["type"])
            publishers[topic] = (cls, rospy.Publisher(topic, cls, queue_size=100))
            answer = {"ok": wait_connected(publishers[topic][1])}
        elif op == "publish":
            cls, publisher = publishers[topic]
            message = build(cls, command["fields"])
            at = time.monotonic()
            publisher.publish(message)
            answer = {"ok": True, "at": at}
        elif op == "subscribe":
            received[topic] = []
            subscribers[topic] = rospy.Subscriber(topic, message_class(command["type"]), record(topic), queue_size=100)
            answer = {"ok": wait_connected(subscribers[topic])}
        elif op == "received":
            with lock:
                lock.wait_for(lambda: len(received[topic]) >= command["count"], timeout=command["timeout"])
                taken = received[topic][: command["count"]]
                del received[topic][: command["count"]]
                answer = {
                    "ok": len(taken) >= command["count"],
                    "messages": [m for _, m in taken],
                    "arrivals": [t for t, _ in taken],
                }
        else:
            answer = {"ok": False, "error": f"unknown op {op!r}"}
        sys.stdout.write("@@ " + json.dumps(answer) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
