# A rectangular straw bale, 1.2 m x 0.8 m x 0.6 m, linear tetrahedra (12 x 8 x 6 hexes, 6 tets each).
# Material: compressed straw, E = 1.0 MPa, nu = 0.3, rho = 160 kg/m^3 (mass 92 kg).
# Handling limits: the binding twine and the straw tolerate ~12 kPa equivalent stress before the bale
# deforms permanently or loses flakes; a robot gripper pad may press with at most 450 N.
# Four grasps on the long sides, as four robots would hold it.
object: bale
mesh:
  kind: box
  size: [1.2, 0.8, 0.6]
  divisions: [12, 8, 6]
material:
  young: 1.0e+6
  poisson: 0.3
  density: 160.0
  damping: {alpha: 0.0, beta: 0.01}
mass: consistent
limits:
  von_mises: 12.0e+3   # Pa
  grasp_force: 450.0   # N per grasp
grasps:
  - {name: front_left, point: [0.35, 0.4, 0.0], radius: 0.12}
  - {name: rear_left, point: [-0.35, 0.4, 0.0], radius: 0.12}
  - {name: front_right, point: [0.35, -0.4, 0.0], radius: 0.12}
  - {name: rear_right, point: [-0.35, -0.4, 0.0], radius: 0.12}
integration: {rho_inf: 0.8}
