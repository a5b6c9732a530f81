# Two field carriers hold the polymer beam: grasps 0.4 m from each end, symmetric about the
# middle, beam across the robots' heading at 0.9 m, start in static equilibrium (solved at start-up).
# Task: hold (two_mm_beam.yaml is the carry). Used by the team-physics tests (tests/test_team.py).
scenario: two_mm_beam_hold
description: two field carriers hold the 2 m polymer beam
duration: 5.0
rates:
  physics_dt: 0.005      # robot RK4 step [s] (the arm's own dynamics are slow; the stiff tie is the object side's)
  macro_step: 0.005      # robot-object exchange [s]
  control_hz: 200        # [Hz]
  publish_hz: 100        # [Hz]
object:
  file: ../objects/polymer_beam.yaml
  pose: {xyz: [0.8, 0.0, 0.9], rpy: [0.0, 0.0, 1.5707963267948966]}   # beam along world y
coupling: cosim
task: {type: hold}
robots:
  - name: mm1
    robot: ../robots/field_carrier.yaml
    initial: {x: 0.0, y: -0.6, yaw: 0.0}
    grasp: {region: left}
    control: {type: hold, kp: [2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0], kd: [60.0, 60.0, 60.0, 6.0, 6.0, 6.0]}
  - name: mm2
    robot: ../robots/field_carrier.yaml
    initial: {x: 0.0, y: 0.6, yaw: 0.0}
    grasp: {region: right}
    control: {type: hold, kp: [2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0], kd: [60.0, 60.0, 60.0, 6.0, 6.0, 6.0]}
