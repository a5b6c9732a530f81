# Four-wheel Ackermann platform with driven rear wheels (Moshayedi 2022 sec. 2.6).
# Wheelbase l = 0.9 m, track d = 0.7 m, mass center midway between the axles.
# Front wheels follow the Ackermann linkage cot(phi_w) = cot(phi) - y_w / l (Moshayedi 2022 eq. 142);
# phi is the steering angle of a virtual center wheel.  Mobility speed: the mean rolling
# speed of the rear wheels = speed of the rear-axle midpoint [m/s].
description: 4-wheel Ackermann, rear-wheel drive
platform:
  mass: 120.0
  inertia: {ixx: 6.0, iyy: 9.0, izz: 12.0}
  com_height: 0.35
  mobility:
    - {rear_left: 0.5, rear_right: 0.5}
wheels:
  - {name: front_left, kind: steered, position: [0.45, 0.35], radius: 0.2, mass: 4.0,
     steering: {group: phi, coupling: ackermann, rear_axle_x: -0.45}}
  - {name: front_right, kind: steered, position: [0.45, -0.35], radius: 0.2, mass: 4.0,
     steering: {group: phi, coupling: ackermann, rear_axle_x: -0.45}}
  - {name: rear_left, kind: fixed, position: [-0.45, 0.35], radius: 0.2, mass: 4.0, actuation: driven}
  - {name: rear_right, kind: fixed, position: [-0.45, -0.35], radius: 0.2, mass: 4.0, actuation: driven}
