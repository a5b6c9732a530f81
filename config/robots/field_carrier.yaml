# Field carrier: car-like platform sized to carry mm_arm6 and half of the polymer beam.
# Body 120 kg (without wheels), yaw inertia 12 kg m^2 about its mass center, wheelbase 0.9 m, track 0.7 m,
# wheel radius 0.2 m (solid 4 kg wheels), mass center 0.35 m above ground, friction 0.6.
# Car-like as in Tanner 2001 Example 1: one steered front wheel, two fixed rear wheels; the rear wheels drive
# (traction where the load sits), the front wheel is free-rolling and steered by phi.
# The arm is mounted 0.5 m above the ground (0.15 m above {v}), 0.2 m ahead of the mass center.
description: field carrier (car-like tricycle, rear drive) with mm_arm6
platform:
  mass: 120.0
  inertia: {ixx: 6.5, iyy: 9.0, izz: 12.0}
  com_height: 0.35
  friction: 0.6
  mobility:
    - {rear_left: 0.5, rear_right: 0.5}      # rear-axle midpoint speed [m/s]
wheels:
  - {name: front, kind: steered, position: [0.45, 0.0], radius: 0.2, mass: 4.0,
     steering: {group: phi, coupling: identity}}
  - {name: rear_left, kind: fixed, position: [-0.45, 0.35], radius: 0.2, mass: 4.0, actuation: driven}
  - {name: rear_right, kind: fixed, position: [-0.45, -0.35], radius: 0.2, mass: 4.0, actuation: driven}
arm:
  urdf: ../arms/mm_arm6.urdf
  mount: {xyz: [0.2, 0.0, 0.15]}
  ee_frame: tool0
  armature: [0.4, 0.4, 0.4, 0.1, 0.1, 0.1]   # reflected rotor inertia [kg m^2]: rotor ~4e-5 / 1e-5 kg m^2 x gear ratio 101^2
  initial: [3.1416, -1.0, 1.6, -2.17, 1.5708, 0.0]   # ready pose: arm forward, tool pointing down
