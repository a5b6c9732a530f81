# Four robots carry the straw bale: a field carrier, its Ackermann and differential-drive variants
# and a second field carrier stand beside the bale's long sides, arms reaching sideways to grasps near its
# ends; 2 s hold, lift 0.2 m, 6 m along a path with a 90 deg left turn of radius 3 m, set down.
# The front and rear robots stand 1.5 m apart along the heading: each base follows its own rear-axle
# point's path and the arms take up the heading difference in the turn.
scenario: four_mm_bale
description: four mixed mobile manipulators carry a 92 kg straw bale around a corner
duration: 29.0
rates: {physics_dt: 0.005, macro_step: 0.005, control_hz: 200, publish_hz: 100}
object:
  file: ../objects/bale_team.yaml
  pose: {xyz: [0.0, 0.0, 0.9], rpy: [0.0, 0.0, 0.0]}
task:
  type: carry
  hold: 2.0
  lift: 0.2
  lift_time: 2.0
  speed: 0.3
  ramp: 2.0
  transition: 0.6
  path: [{straight: 0.4}, {turn: 90.0, radius: 3.0}, {straight: 0.4}]
robots:
  - name: mm1
    robot: ../robots/field_carrier.yaml
    initial: {x: 0.55, y: 0.85, yaw: 0.0, arm: [1.5708, -1.0, 1.6, -2.17, 1.5708, 0.0]}   # IK seed: arm to the right
    grasp: {region: front_left}
  - name: mm2
    robot: ../robots/field_carrier_diff.yaml
    initial: {x: -0.95, y: 0.85, yaw: 0.0, arm: [1.5708, -1.0, 1.6, -2.17, 1.5708, 0.0]}
    grasp: {region: rear_left}
  - name: mm3
    robot: ../robots/field_carrier_ackermann.yaml
    initial: {x: 0.55, y: -0.85, yaw: 0.0, arm: [4.7124, -1.0, 1.6, -2.17, 1.5708, 0.0]}  # IK seed: arm to the left
    grasp: {region: front_right}
  - name: mm4
    robot: ../robots/field_carrier.yaml
    initial: {x: -0.95, y: -0.85, yaw: 0.0, arm: [4.7124, -1.0, 1.6, -2.17, 1.5708, 0.0]}
    grasp: {region: rear_right}
