# Kinematic skeleton of Baxter (paper §2.2, §3.1) for the example-robot-data URDF.
# Each chain is a polyline of points; a point is a link frame's origin, or {frame, offset} with
# the offset in metres in that frame. Consecutive points make one segment, interpolated every
# skeleton.spacing_m (eq. 5). Segments of an arm chain from `movable_from` on are its movable
# links (eq. 12); the fixed body needs chains too, or the torso beside the shoulders (0.15-0.4 m
# from every arm segment, measured on the meshes) would be taken for an obstacle.
# Body offsets are in the base/torso frame: torso mesh x -0.22..0.20, y +-0.34, z -0.06..0.88;
# pedestal z -0.92..-0.06 with feet out to +-0.41.
robot: baxter
chains:
  - name: pedestal
    arm: body
    points:
      - {frame: base, offset: [0.0, 0.0, -0.88]}
      - {frame: base, offset: [0.0, 0.0, -0.10]}
  - name: pedestal_feet_x
    arm: body
    points:
      - {frame: base, offset: [-0.42, 0.0, -0.86]}
      - {frame: base, offset: [0.36, 0.0, -0.86]}
  - name: pedestal_feet_y
    arm: body
    points:
      - {frame: base, offset: [0.0, -0.36, -0.86]}
      - {frame: base, offset: [0.0, 0.36, -0.86]}
  - name: pedestal_base_ring  # the base plate under the column, z -0.8..-0.65
    arm: body
    points:
      - {frame: base, offset: [0.22, 0.30, -0.75]}
      - {frame: base, offset: [-0.45, 0.30, -0.75]}
      - {frame: base, offset: [-0.45, -0.30, -0.75]}
      - {frame: base, offset: [0.22, -0.30, -0.75]}
      - {frame: base, offset: [0.22, 0.30, -0.75]}
  - name: torso_bottom_front  # below the torso joint, x 0..0.2, y +-0.18
    arm: body
    points:
      - {frame: base, offset: [0.10, -0.16, -0.20]}
      - {frame: base, offset: [0.10, 0.16, -0.20]}
  - name: torso_front
    arm: body
    points:
      - {frame: torso, offset: [0.13, 0.0, -0.02]}
      - {frame: torso, offset: [0.13, 0.0, 0.62]}
  - name: torso_front_sides
    arm: body
    points:
      - {frame: torso, offset: [0.10, 0.20, 0.0]}
      - {frame: torso, offset: [0.10, 0.20, 0.30]}
      - {frame: torso, offset: [0.10, -0.20, 0.30]}
      - {frame: torso, offset: [0.10, -0.20, 0.0]}
  - name: torso_back
    arm: body
    points:
      - {frame: torso, offset: [-0.16, 0.0, -0.02]}
      - {frame: torso, offset: [-0.16, 0.0, 0.80]}
  - name: torso_back_sides
    arm: body
    points:
      - {frame: torso, offset: [-0.14, 0.26, 0.02]}
      - {frame: torso, offset: [-0.14, 0.26, 0.40]}
      - {frame: torso, offset: [-0.14, -0.26, 0.40]}
      - {frame: torso, offset: [-0.14, -0.26, 0.02]}
  - name: neck_and_head
    arm: body
    points:
      - {frame: torso, offset: [0.0, 0.0, 0.55]}
      - head
      - screen
  - name: sonar_ring
    arm: body
    points:
      - head
      - sonar_ring
  - name: left_arm
    arm: left
    movable_from: 2   # torso -> mount -> upper_shoulder are fixed; s0 turns the next one
    points: [torso, left_arm_mount, left_upper_shoulder, left_lower_shoulder, left_upper_elbow,
             left_lower_elbow, left_upper_forearm, left_lower_forearm, left_wrist, left_hand_link, left_gripper]
  - name: right_arm
    arm: right
    movable_from: 2
    points: [torso, right_arm_mount, right_upper_shoulder, right_lower_shoulder, right_upper_elbow,
             right_lower_elbow, right_upper_forearm, right_lower_forearm, right_wrist, right_hand_link, right_gripper]
end_effectors:
  left: left_gripper
  right: right_gripper
# The grippers approach along their frames' z: beyond the gripper frame along it lies only what the
# gripper holds (no robot surface of the example-robot-data meshes does).
end_effector_approach:
  left: [0, 0, 1]
  right: [0, 0, 1]
