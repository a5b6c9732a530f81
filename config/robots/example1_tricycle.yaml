# Tanner 2001, Example 1: car-like tricycle (steered, driven front wheel; fixed free-rolling rear wheels).
# Modelling assumptions (seed gives only the numbers):
#  - I_z is the body's yaw inertia about its mass center, the origin of {v};
#  - wheels are uniform thin disks (spin m r^2/2, diametral m r^2/4), mass centers at the wheel
#    centers directly above the contacts;
#  - the front wheel is steered by phi on a massless fork; tau_d acts about its spin axis,
#    tau_s about the vertical axis between body and fork (reacting on the body);
#  - rear wheels fixed and free rolling; pure rolling, no lateral skid, no losses.
#  - com_height is not given by the seed and does not enter planar dynamics; 0.15 m (= r) is assumed.
description: Tanner 2001 Example 1 tricycle
platform:
  mass: 41.3                 # m_v [kg], body without wheels
  inertia: {izz: 4.37}       # I_z [kg m^2] about the mass center
  com_height: 0.15           # [m]
  mobility:                  # reduced platform speed xi = rolling speed of the front wheel [m/s]
    - {front: 1.0}
wheels:
  - {name: front, kind: steered, position: [0.16, 0.0], radius: 0.15, mass: 2.0,
     actuation: driven, steering: {group: phi, coupling: identity}}
  - {name: rear_right, kind: fixed, position: [-0.08, -0.139], radius: 0.15, mass: 2.0}
  - {name: rear_left, kind: fixed, position: [-0.08, 0.139], radius: 0.15, mass: 2.0}
