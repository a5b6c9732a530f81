# Field carrier, differential-drive variant (Moshayedi 2022 sec. 2.1): two driven wheels 0.7 m apart on an axle
# 0.25 m behind the mass center, a trailing castor 0.45 m ahead; same body, arm and heights as field_carrier.
description: field carrier, differential drive + castor, with mm_arm6
platform:
  mass: 120.0
  inertia: {ixx: 6.5, iyy: 9.0, izz: 12.0}
  com_height: 0.35
  friction: 0.6
  mobility:
    - {right: 1.0}
    - {left: 1.0}
wheels:
  - {name: right, kind: fixed, position: [-0.25, -0.35], radius: 0.2, mass: 4.0, actuation: driven}
  - {name: left, kind: fixed, position: [-0.25, 0.35], radius: 0.2, mass: 4.0, actuation: driven}
  - {name: castor, kind: castor, position: [0.45, 0.0], trail: 0.06, radius: 0.1, mass: 1.0}
arm:
  urdf: ../arms/mm_arm6.urdf
  mount: {xyz: [0.2, 0.0, 0.15]}
  ee_frame: tool0
  armature: [0.4, 0.4, 0.4, 0.1, 0.1, 0.1]   # reflected rotor inertia [kg m^2]: rotor ~4e-5 / 1e-5 kg m^2 x gear ratio 101^2
  initial: [3.1416, -1.0, 1.6, -2.17, 1.5708, 0.0]   # ready pose: arm forward, tool pointing down
