# Example 1 tricycle carrying the 6-DOF arm mm_arm6 (benchmark and operational-space tests).
# Same platform numbers as example1_tricycle.yaml; the arm is mounted 0.1 m above {v}.
description: Example 1 tricycle with mm_arm6
platform:
  mass: 41.3
  inertia: {ixx: 1.5, iyy: 2.5, izz: 4.37}
  com_height: 0.15
  mobility:
    - {front: 1.0}
wheels:
  - {name: front, kind: steered, position: [0.16, 0.0], radius: 0.15, mass: 2.0,
     actuation: driven, steering: {group: phi, coupling: identity}}
  - {name: rear_right, kind: fixed, position: [-0.08, -0.139], radius: 0.15, mass: 2.0}
  - {name: rear_left, kind: fixed, position: [-0.08, 0.139], radius: 0.15, mass: 2.0}
arm:
  urdf: ../arms/mm_arm6.urdf
  mount: {xyz: [0.0, 0.0, 0.1]}      # point mm in {v} [m]
  ee_frame: tool0
  initial: [0.0, -1.2, 1.8, -0.6, 1.5708, 0.0]
