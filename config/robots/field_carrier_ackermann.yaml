# Field carrier, Ackermann variant (Moshayedi 2022 sec. 2.6): four wheels, wheelbase 0.9 m, track 0.7 m,
# Ackermann-linked front steering, driven rear wheels; same body, arm and heights as field_carrier.
description: field carrier, 4-wheel Ackermann, with mm_arm6
platform:
  mass: 120.0
  inertia: {ixx: 6.5, iyy: 9.0, izz: 12.0}
  com_height: 0.35
  friction: 0.6
  mobility:
    - {rear_left: 0.5, rear_right: 0.5}
wheels:
  - {name: front_left, kind: steered, position: [0.45, 0.35], radius: 0.2, mass: 4.0,
     steering: {group: phi, coupling: ackermann, rear_axle_x: -0.45}}
  - {name: front_right, kind: steered, position: [0.45, -0.35], radius: 0.2, mass: 4.0,
     steering: {group: phi, coupling: ackermann, rear_axle_x: -0.45}}
  - {name: rear_left, kind: fixed, position: [-0.45, 0.35], radius: 0.2, mass: 4.0, actuation: driven}
  - {name: rear_right, kind: fixed, position: [-0.45, -0.35], radius: 0.2, mass: 4.0, actuation: driven}
arm:
  urdf: ../arms/mm_arm6.urdf
  mount: {xyz: [0.2, 0.0, 0.15]}
  ee_frame: tool0
  armature: [0.4, 0.4, 0.4, 0.1, 0.1, 0.1]   # reflected rotor inertia [kg m^2]: rotor ~4e-5 / 1e-5 kg m^2 x gear ratio 101^2
  initial: [3.1416, -1.0, 1.6, -2.17, 1.5708, 0.0]   # ready pose: arm forward, tool pointing down
