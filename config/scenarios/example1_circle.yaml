# Tanner 2001 Example 1, Fig. 5: circular trajectory from rest.
# tau_d = 0.1 N m, tau_s = -0.1 (phi - pi/6) - 0.01 dphi/dt.
# Modelling assumptions: see ../robots/example1_tricycle.yaml and the README.
scenario: example1_circle
duration: 60.0
rates: {physics_dt: 0.002, substeps: 1, publish_hz: 100}
robots:
  - name: mm1
    robot: ../robots/example1_tricycle.yaml
    initial: {x: 0.0, y: 0.0, yaw: 0.0, steering: {phi: 0.0}}
    control:
      type: drive_steer_pd
      drive_torque: {front: 0.1}
      steer:
        phi: {kp: 0.1, kd: 0.01, reference: {type: constant, value: 0.5235987755982988}}  # pi/6
