# Skeleton of the unit-test robot urdf/test_dual_arm.urdf.
robot: test_dual_arm
chains:
  - name: body
    arm: body
    points: [base, torso]
  - name: left_arm
    arm: left
    movable_from: 1
    points: [torso, left_mount, left_link2, left_link3, left_tool]
  - name: right_arm
    arm: right
    movable_from: 0
    points: [right_mount, right_link2, right_link3, right_tool]
end_effectors:
  left: left_tool
  right: right_tool
