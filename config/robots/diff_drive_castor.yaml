# Two-wheel differential drive with a trailing castor (Moshayedi 2022 sec. 2.1).
# Wheel separation L = 0.5 m; driven wheels on the axle 0.1 m behind the mass center.
# Mobility speeds: the rolling speeds of the right and left wheels, v_r and v_l [m/s]
# (Moshayedi 2022 eqs. 2, 6: omega = (v_r - v_l)/L, V = (v_r + v_l)/2).
description: differential drive + castor
platform:
  mass: 30.0
  inertia: {ixx: 0.8, iyy: 1.0, izz: 1.4}
  com_height: 0.18
  mobility:
    - {right: 1.0}
    - {left: 1.0}
wheels:
  - {name: right, kind: fixed, position: [-0.1, -0.25], radius: 0.1, mass: 1.5, actuation: driven}
  - {name: left, kind: fixed, position: [-0.1, 0.25], radius: 0.1, mass: 1.5, actuation: driven}
  - {name: castor, kind: castor, position: [0.3, 0.0], trail: 0.04, radius: 0.05, mass: 0.3}
