coupling: cosim
description: two field carriers hold the 2 m polymer beam
duration: 5.0
object:
  file: ../objects/polymer_beam.yaml
  pose:
    rpy:
    - 0.0
    - 0.0
    - 1.5707963267948966
    xyz:
    - 0.8
    - 0.0
    - 0.9
rates:
  control_hz: 100.0
  macro_step: 0.01
  physics_dt: 0.005
  publish_hz: 100
robots:
- control:
    kd:
    - 60.0
    - 60.0
    - 60.0
    - 0.2
    - 0.2
    - 0.2
    kp:
    - 2000.0
    - 2000.0
    - 2000.0
    - 20.0
    - 20.0
    - 20.0
    type: hold
  grasp:
    region: left
  initial:
    x: 0.0
    y: -0.6
    yaw: 0.0
  name: mm1
  robot: ../robots/field_carrier.yaml
- control:
    kd:
    - 60.0
    - 60.0
    - 60.0
    - 0.2
    - 0.2
    - 0.2
    kp:
    - 2000.0
    - 2000.0
    - 2000.0
    - 20.0
    - 20.0
    - 20.0
    type: hold
  grasp:
    region: right
  initial:
    x: 0.0
    y: 0.6
    yaw: 0.0
  name: mm2
  robot: ../robots/field_carrier.yaml
scenario: two_mm_beam
task:
  duration: 2.0
  height: 0.1
  start: 0.5
  type: lift
t
