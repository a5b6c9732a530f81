# Tipping: two field carriers carry a timber log grasped asymmetrically (0.2 m from one end,
# 0.6 m from the other) around a 90 deg turn while the task asks for 320 N of tension between the grasps
# (as when a line or hose is kept taut).  The tension pulls both end effectors inwards 1.1 m above the
# ground: without the margin constraints (normal-force floor and friction) each robot's outer wheel
# unloads (its predicted normal force drops below zero, an ERROR event); with them the distribution QP
# lowers the tension until every wheel keeps N_min (10 % of its static load) inside its friction cone,
# and the log still reaches its goal.
scenario: tipping
description: timber log, asymmetric grasps, turn, tension setpoint beyond what the platforms can take
duration: 28.0
rates: {physics_dt: 0.005, macro_step: 0.005, control_hz: 200, publish_hz: 100}
object:
  file: ../objects/log.yaml
  pose: {xyz: [0.8, 0.0, 0.9], rpy: [0.0, 0.0, 1.5707963267948966]}
task:
  type: carry
  hold: 2.0
  lift: 0.2
  lift_time: 2.0
  speed: 0.3
  ramp: 2.0
  transition: 0.5
  path: [{straight: 0.68}, {turn: 90.0, radius: 2.0}, {straight: 0.68}]
  internal_force: 320.0
robots:
  - name: mm1
    robot: ../robots/field_carrier.yaml
    initial: {x: 0.0, y: -0.8, yaw: 0.0}
    grasp: {region: left}
  - name: mm2
    robot: ../robots/field_carrier.yaml
    initial: {x: 0.0, y: 0.4, yaw: 0.0}
    grasp: {region: right}
