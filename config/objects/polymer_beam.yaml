# Straight prismatic polymer beam carried by two robots.
# L = 2.0 m, section 0.10 m wide (horizontal) x 0.05 m high, E = 0.5 GPa, nu = 0.4, rho = 1100 kg/m^3
# -> mass 11.0 kg.  Frame elements along x, object frame at the beam's center.
object: polymer_beam
mesh:
  kind: beam
  length: 2.0
  elements: 40
  axis: x
  section: {shape: rectangle, width: 0.10, height: 0.05}
material:
  young: 0.5e9
  poisson: 0.4
  density: 1100.0
  damping: {alpha: 0.0, beta: 2.0e-4}   # deformation-rate damping: ~1.5 % of critical at the first bending mode
mass: consistent
limits:
  von_mises: 0.4e6     # Pa
  grasp_force: 150.0   # N per grasp
grasps:                # 0.4 m from each end, symmetric about the middle
  - {name: left, point: [-0.6, 0.0, 0.0], radius: 0.026}
  - {name: right, point: [0.6, 0.0, 0.0], radius: 0.026}
integration: {rho_inf: 0.8}
