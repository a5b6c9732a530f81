# Tanner 2001 Example 1, Fig. 6: sinusoidal steering reference from rest.
# tau_d = 0.1 N m, tau_s = -0.1 (phi - (pi/7) sin t) - 0.01 dphi/dt.
scenario: example1_sine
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
        phi: {kp: 0.1, kd: 0.01, reference: {type: sine, amplitude: 0.4487989505128276, omega: 1.0}}  # pi/7 sin t
